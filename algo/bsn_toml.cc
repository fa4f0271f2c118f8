// TOML parsing of BSN specs, kept in its own file so only it includes toml++.
#include <toml++/toml.h>

#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "algo/bsn.h"

namespace bsac::algo {

BsnSpec ParseBsnToml(const std::string& text, int action_size, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "BSN spec " << source << ": TOML error at line " << e.source().begin.line << ": "
      << e.description();
    throw std::invalid_argument(s.str());
  }
  for (const auto& [key, value] : root) {
    if (key != "name" && key != "node") {
      throw std::invalid_argument("BSN spec " + source + ": unknown top-level key '" +
                                  std::string(key.str()) + "' (known: name, [[node]])");
    }
  }
  const toml::array* nodes = root["node"].as_array();
  if (nodes == nullptr) {
    throw std::invalid_argument("BSN spec " + source +
                                ": no [[node]] tables (each needs name, actions, parents)");
  }
  std::vector<BsnNode> out;
  for (size_t i = 0; i < nodes->size(); ++i) {
    const toml::table* t = (*nodes)[i].as_table();
    const std::string where = "BSN spec " + source + ": node " + std::to_string(i + 1);
    if (t == nullptr) throw std::invalid_argument(where + " is not a table");
    for (const auto& [key, value] : *t) {
      if (key != "name" && key != "actions" && key != "parents") {
        throw std::invalid_argument(where + " has unknown key '" + std::string(key.str()) +
                                    "' (known: name, actions, parents)");
      }
    }
    BsnNode node;
    const auto name = (*t)["name"].value<std::string>();
    if (!name) throw std::invalid_argument(where + " needs a string 'name'");
    node.name = *name;
    const toml::array* actions = (*t)["actions"].as_array();
    if (actions == nullptr) {
      throw std::invalid_argument(where + " ('" + node.name + "') needs 'actions', a list of indices");
    }
    for (const auto& a : *actions) {
      // as_integer, not value<int64_t>: toml++ converts a float such as 1e32 with undefined
      // behaviour (found by fuzz_bsn_spec).
      const auto* v = a.as_integer();
      if (v == nullptr) {
        throw std::invalid_argument(where + " ('" + node.name + "'): actions must be integers");
      }
      if (v->get() < std::numeric_limits<int>::min() || v->get() > std::numeric_limits<int>::max()) {
        throw std::invalid_argument(where + " ('" + node.name + "'): action index " +
                                    std::to_string(v->get()) + " is out of range");
      }
      node.actions.push_back(static_cast<int>(v->get()));
    }
    if (const auto* parents = (*t)["parents"].as_array()) {
      for (const auto& p : *parents) {
        const auto v = p.value<std::string>();
        if (!v) throw std::invalid_argument(where + " ('" + node.name + "'): parents must be names");
        node.parents.push_back(*v);
      }
    } else if ((*t).contains("parents")) {
      throw std::invalid_argument(where + " ('" + node.name + "'): parents must be a list of names");
    }
    out.push_back(std::move(node));
  }
  // The spec's name: its `name` key, else the file's stem.
  const auto name = root["name"].value<std::string>();
  return BsnSpec(name ? *name : std::filesystem::path(source).stem().string(), std::move(out),
                 action_size);
}

}  // namespace bsac::algo
