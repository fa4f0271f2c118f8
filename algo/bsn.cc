#include "algo/bsn.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace bsac::algo {
namespace {

// Names become HDF5 group names (/actor/<node>/...), metrics columns (entropy_<node>), TOML
// strings and Graphviz ids, so they keep to characters that need no escaping in any of them.
constexpr const char* kPlainNameRule =
    "may hold only letters, digits, '_', '-' and '.' (at most 64 characters)";
bool IsPlainName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return name != "." && name != "..";
}

std::string Join(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s;
}

std::vector<int> Range(int begin, int end) {
  std::vector<int> v;
  for (int i = begin; i < end; ++i) v.push_back(i);
  return v;
}

struct Preset {
  const char* name;
  int action_size;
  std::vector<BsnNode> nodes;
};

// The paper's presets (action indices in actuator order; see docs/design.md).
std::vector<Preset> PaperPresets() {
  return {
      {"hopper-3p", 3, {{"hip", {0}, {}}, {"knee", {1}, {"hip"}}, {"ankle", {2}, {"knee"}}}},
      {"walker2d-5p",
       6,
       {{"hips", {0, 3}, {}},
        {"right_knee", {1}, {"hips"}},
        {"left_knee", {4}, {"hips"}},
        {"right_ankle", {2}, {"right_knee"}},
        {"left_ankle", {5}, {"left_knee"}}}},
      {"humanoid-3p",
       17,
       {{"abdomen", {0, 1, 2}, {}},
        {"arms", Range(11, 17), {"abdomen"}},
        {"legs", Range(3, 11), {"abdomen"}}}},
      {"humanoid-5p",
       17,
       {{"abdomen", {0, 1, 2}, {}},
        {"right_leg", Range(3, 7), {"abdomen"}},
        {"left_leg", Range(7, 11), {"abdomen"}},
        {"right_arm", Range(11, 14), {"abdomen"}},
        {"left_arm", Range(14, 17), {"abdomen"}}}},
      {"humanoid-9p",
       17,
       {{"abdomen", {0, 1, 2}, {}},
        {"right_hip", {3, 4, 5}, {"abdomen"}},
        {"right_knee", {6}, {"right_hip"}},
        {"left_hip", {7, 8, 9}, {"abdomen"}},
        {"left_knee", {10}, {"left_hip"}},
        {"right_shoulder", {11, 12}, {"abdomen"}},
        {"right_elbow", {13}, {"right_shoulder"}},
        {"left_shoulder", {14, 15}, {"abdomen"}},
        {"left_elbow", {16}, {"left_shoulder"}}}},
  };
}

}  // namespace

BsnSpec::BsnSpec(std::string name, std::vector<BsnNode> nodes, int action_size)
    : name_(std::move(name)), action_size_(action_size), nodes_(std::move(nodes)) {
  const std::string where = "BSN spec '" + name_ + "': ";
  if (!name_.empty() && !IsPlainName(name_)) {
    throw std::invalid_argument(where + "the name " + kPlainNameRule);
  }
  if (nodes_.empty()) throw std::invalid_argument(where + "has no nodes");
  if (action_size_ <= 0) throw std::invalid_argument(where + "action size must be positive");
  std::map<std::string, int> index;
  for (int i = 0; i < num_nodes(); ++i) {
    const auto& n = nodes_[i];
    if (n.name.empty()) throw std::invalid_argument(where + "node " + std::to_string(i) + " has no name");
    if (!IsPlainName(n.name)) {
      throw std::invalid_argument(where + "node name '" + n.name + "' " + kPlainNameRule);
    }
    if (!index.emplace(n.name, i).second) {
      throw std::invalid_argument(where + "node name '" + n.name + "' is used twice");
    }
    if (n.actions.empty()) throw std::invalid_argument(where + "node '" + n.name + "' owns no action");
  }
  std::vector<int> owner(action_size_, -1);
  int max_index = -1;
  for (int i = 0; i < num_nodes(); ++i) {
    for (int a : nodes_[i].actions) max_index = std::max(max_index, a);
  }
  if (max_index >= action_size_) {
    // Name the first node with an index out of range, and say which action size would fit.
    for (const auto& n : nodes_) {
      for (int a : n.actions) {
        if (a >= action_size_) {
          throw std::invalid_argument(
              where + "node '" + n.name + "' owns action " + std::to_string(a) +
              ", but the task has " + std::to_string(action_size_) + " actions (0.." +
              std::to_string(action_size_ - 1) + "); is this spec meant for a task with " +
              std::to_string(max_index + 1) + " or more actions?");
        }
      }
    }
  }
  for (int i = 0; i < num_nodes(); ++i) {
    for (int a : nodes_[i].actions) {
      if (a < 0) {
        throw std::invalid_argument(where + "node '" + nodes_[i].name + "' owns negative action " +
                                    std::to_string(a));
      }
      if (owner[a] != -1) {
        throw std::invalid_argument(where + "action " + std::to_string(a) + " is owned by both '" +
                                    nodes_[owner[a]].name + "' and '" + nodes_[i].name + "'");
      }
      owner[a] = i;
    }
  }
  for (int a = 0; a < action_size_; ++a) {
    if (owner[a] == -1) {
      throw std::invalid_argument(where + "action " + std::to_string(a) +
                                  " is owned by no node; every action index 0.." +
                                  std::to_string(action_size_ - 1) + " needs exactly one owner");
    }
  }
  parent_ids_.resize(nodes_.size());
  for (int i = 0; i < num_nodes(); ++i) {
    for (const auto& p : nodes_[i].parents) {
      const auto it = index.find(p);
      if (it == index.end()) {
        throw std::invalid_argument(where + "node '" + nodes_[i].name + "' names unknown parent '" +
                                    p + "'");
      }
      if (std::find(parent_ids_[i].begin(), parent_ids_[i].end(), it->second) !=
          parent_ids_[i].end()) {
        throw std::invalid_argument(where + "node '" + nodes_[i].name + "' lists parent '" + p +
                                    "' twice");
      }
      parent_ids_[i].push_back(it->second);
    }
  }
  // Depths by depth-first search; a node met again while on the stack closes a cycle.
  depth_.assign(nodes_.size(), -1);
  std::vector<int> state(nodes_.size(), 0);  // 0 new, 1 on stack, 2 done
  std::vector<int> stack;
  auto visit = [&](auto&& self, int i) -> void {
    if (state[i] == 2) return;
    if (state[i] == 1) {
      const auto start = std::find(stack.begin(), stack.end(), i);
      std::string cycle;
      for (auto it = start; it != stack.end(); ++it) cycle += nodes_[*it].name + " -> ";
      throw std::invalid_argument(where + "the parents form a cycle: " + cycle + nodes_[i].name);
    }
    state[i] = 1;
    stack.push_back(i);
    int d = 0;
    for (int p : parent_ids_[i]) {
      self(self, p);
      d = std::max(d, depth_[p] + 1);
    }
    stack.pop_back();
    depth_[i] = d;
    state[i] = 2;
  };
  for (int i = 0; i < num_nodes(); ++i) visit(visit, i);
  num_depths_ = 1 + *std::max_element(depth_.begin(), depth_.end());
  for (int d = 0; d < num_depths_; ++d) {
    for (int i = 0; i < num_nodes(); ++i) {
      if (depth_[i] == d) order_.push_back(i);
    }
  }
}

int BsnSpec::parent_action_size(int i) const {
  int n = 0;
  for (int p : parent_ids_[i]) n += static_cast<int>(nodes_[p].actions.size());
  return n;
}

std::string BsnSpec::ToText() const {
  std::ostringstream s;
  s << "BSN '" << name_ << "': " << num_nodes() << " nodes, " << action_size_ << " actions, "
    << num_depths_ << " depths\n";
  for (int i : order_) {
    const auto& n = nodes_[i];
    s << "  [depth " << depth_[i] << "] " << n.name << ": actions {" << Join(n.actions) << "}";
    if (!n.parents.empty()) {
      s << " <- ";
      for (size_t p = 0; p < n.parents.size(); ++p) s << (p ? ", " : "") << n.parents[p];
    }
    s << "\n";
  }
  return s.str();
}

std::string BsnSpec::ToDot() const {
  std::ostringstream s;
  s << "digraph \"" << name_ << "\" {\n  rankdir=TB;\n";
  for (const auto& n : nodes_) {
    s << "  \"" << n.name << "\" [label=\"" << n.name << "\\n{" << Join(n.actions) << "}\"];\n";
  }
  for (const auto& n : nodes_) {
    for (const auto& p : n.parents) s << "  \"" << p << "\" -> \"" << n.name << "\";\n";
  }
  s << "}\n";
  return s.str();
}

std::string BsnSpec::ToToml() const {
  std::ostringstream s;
  s << "# BSN '" << name_ << "' for " << action_size_ << " actions\n";
  s << "name = \"" << name_ << "\"\n";
  for (const auto& n : nodes_) {
    s << "\n[[node]]\nname = \"" << n.name << "\"\nactions = [" << Join(n.actions) << "]\n";
    if (!n.parents.empty()) {
      s << "parents = [";
      for (size_t p = 0; p < n.parents.size(); ++p) s << (p ? ", " : "") << '"' << n.parents[p] << '"';
      s << "]\n";
    }
  }
  return s.str();
}

std::vector<std::string> BsnPresetNames() {
  std::vector<std::string> names;
  for (const auto& p : PaperPresets()) names.push_back(p.name);
  names.push_back("sac");
  names.push_back("independent-K");
  return names;
}

int BsnPresetActionSize(const std::string& name) {
  for (const auto& p : PaperPresets()) {
    if (name == p.name) return p.action_size;
  }
  return 0;
}

BsnSpec MakeBsnPreset(const std::string& name, int action_size) {
  if (name == "sac") return BsnSpec("sac", {{"policy", Range(0, action_size), {}}}, action_size);
  if (name.rfind("independent-", 0) == 0) {
    const std::string k_text = name.substr(12);
    int k = 0;
    try {
      size_t used = 0;
      k = std::stoi(k_text, &used);
      if (used != k_text.size()) k = 0;
    } catch (const std::exception&) {
      k = 0;
    }
    if (k <= 0 || k > action_size) {
      throw std::invalid_argument("BSN preset '" + name + "': K must be an integer in 1.." +
                                  std::to_string(action_size) + " for a task with " +
                                  std::to_string(action_size) + " actions");
    }
    // Split as evenly as possible: the first (action_size % k) nodes get one more.
    std::vector<BsnNode> nodes;
    int next = 0;
    for (int i = 0; i < k; ++i) {
      const int count = action_size / k + (i < action_size % k ? 1 : 0);
      nodes.push_back({"part" + std::to_string(i), Range(next, next + count), {}});
      next += count;
    }
    return BsnSpec(name, std::move(nodes), action_size);
  }
  for (auto& p : PaperPresets()) {
    if (name == p.name) {
      if (p.action_size != action_size) {
        throw std::invalid_argument("BSN preset '" + name + "' is for a task with " +
                                    std::to_string(p.action_size) + " actions; this task has " +
                                    std::to_string(action_size));
      }
      return BsnSpec(p.name, std::move(p.nodes), action_size);
    }
  }
  std::string known;
  for (const auto& n : BsnPresetNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown BSN preset '" + name + "'; known presets: " + known +
                              " (or give the path of a TOML spec file)");
}

BsnSpec LoadBsn(const std::string& preset_or_path, int action_size) {
  const auto names = BsnPresetNames();
  const bool is_preset = std::find(names.begin(), names.end(), preset_or_path) != names.end() ||
                         preset_or_path.rfind("independent-", 0) == 0;
  if (is_preset) return MakeBsnPreset(preset_or_path, action_size);
  std::ifstream file(preset_or_path);
  if (!file) {
    if (preset_or_path.find('/') == std::string::npos &&
        preset_or_path.find(".toml") == std::string::npos) {
      return MakeBsnPreset(preset_or_path, action_size);  // throws: unknown preset
    }
    std::string where;
    std::error_code ec;
    if (!preset_or_path.empty() && preset_or_path[0] != '/' &&
        !std::filesystem::exists(preset_or_path, ec)) {
      // A relative path is read from the working directory (a grid's or config's own folder
      // does not count), which is the usual surprise when a sweep is started elsewhere.
      const std::filesystem::path cwd = std::filesystem::current_path(ec);
      where = " (a relative path is read from the working directory" +
              (ec ? std::string() : ", " + cwd.string()) + ")";
    }
    throw std::invalid_argument("cannot read BSN spec file '" + preset_or_path + "'" + where);
  }
  std::stringstream text;
  text << file.rdbuf();
  return ParseBsnToml(text.str(), action_size, preset_or_path);
}

}  // namespace bsac::algo
