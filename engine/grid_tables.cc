#include "engine/grid_tables.h"

#include <fmt/format.h>

namespace bsac::engine {
namespace {

// The array of tables `key`; null (and, when `key` is something else, a message) when there is
// none.
const toml::array* TablesOf(const toml::table& grid, const std::string& key,
                            const std::string& where, std::vector<std::string>& errors) {
  const toml::node* node = grid.get(key);
  if (node == nullptr) return nullptr;
  const toml::array* list = node->as_array();
  if (list == nullptr) errors.push_back(where + "'" + key + "' must be [[" + key + "]] tables");
  return list;
}

}  // namespace

std::vector<GridComparison> ReadComparisons(const toml::table& grid, const std::string& where,
                                            std::vector<std::string>& errors) {
  std::vector<GridComparison> out;
  const toml::array* list = TablesOf(grid, "comparison", where, errors);
  for (size_t i = 0; list != nullptr && i < list->size(); ++i) {
    const toml::table* t = (*list)[i].as_table();
    const auto a = t ? (*t)["a"].value<std::string>() : std::nullopt;
    const auto b = t ? (*t)["b"].value<std::string>() : std::nullopt;
    if (!a || !b || a->empty() || b->empty()) {
      errors.push_back(where + "[[comparison]] " + std::to_string(i + 1) +
                       " needs a = \"GROUP\" and b = \"GROUP\" (group names are the run names "
                       "without the seed, e.g. \"paper_bsn=sac\") and may have label");
      continue;
    }
    out.push_back({*a, *b, (*t)["label"].value_or(*a + " against " + *b)});
  }
  return out;
}

std::vector<GridReference> ReadReferences(const toml::table& grid, const std::string& where,
                                          std::vector<std::string>& errors) {
  std::vector<GridReference> out;
  const toml::array* list = TablesOf(grid, "reference", where, errors);
  for (size_t i = 0; list != nullptr && i < list->size(); ++i) {
    const toml::table* t = (*list)[i].as_table();
    // as_integer: toml++'s value<int64_t> converts a float out of range with undefined behaviour.
    const toml::value<int64_t>* steps = t ? (*t)["steps"].as_integer() : nullptr;
    const toml::value<int64_t>* episodes = t ? (*t)["episodes"].as_integer() : nullptr;
    const auto env = t ? (*t)["env"].value<std::string>() : std::nullopt;
    const auto value = t ? (*t)["return"].value<double>() : std::nullopt;
    const std::string which = fmt::format("{}[[reference]] {}", where, i + 1);
    if (!env || !value || (steps == nullptr) == (episodes == nullptr) ||
        (steps ? steps->get() : episodes->get()) <= 0) {
      errors.push_back(which + " needs env (string), return (number) and one of steps or episodes "
                               "(an integer > 0), and may have label and metric");
      continue;
    }
    GridReference ref;
    ref.env = *env;
    ref.value = *value;
    ref.steps = steps ? steps->get() : 0;
    ref.episodes = episodes ? episodes->get() : 0;
    ref.label = (*t)["label"].value_or(std::string("published"));
    ref.metric = (*t)["metric"].value_or(std::string(episodes ? "train" : "eval"));
    if (ref.metric != "eval" && ref.metric != "train" && ref.metric != "max-eval") {
      errors.push_back(which + ": metric '" + ref.metric + "' is unknown (known: eval, train, max-eval)");
      continue;
    }
    if (episodes != nullptr && ref.metric != "train") {
      errors.push_back(which + ": at an episode count the metric is train (the training-episode "
                               "average), not " + ref.metric);
      continue;
    }
    out.push_back(ref);
  }
  return out;
}

}  // namespace bsac::engine
