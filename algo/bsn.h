// Bayesian Strategy Network (BSN) specifications: which sub-policy (node) owns which action
// indices and which nodes' actions it conditions on.
//
// A node sees concat(obs, actions of its parents in the order listed). Together the nodes own
// every action index exactly once and the parent graph is acyclic; one node owning everything is
// plain SAC. Specs come from presets (BsnPresetNames()) or TOML:
//   name = "my-spec"       # optional; default: the file's stem
//   [[node]]
//   name = "knee"
//   actions = [1]
//   parents = ["hip"]      # optional
#pragma once

#include <string>
#include <vector>

namespace bsac::algo {

struct BsnNode {
  std::string name;
  std::vector<int> actions;           // indices into the task's action vector
  std::vector<std::string> parents;   // names of nodes whose actions this node sees
};

class BsnSpec {
 public:
  BsnSpec() = default;
  // Validates against the task's action size; throws std::invalid_argument naming the offending
  // node (duplicate or missing action index, index out of range, unknown parent, duplicate name,
  // cycle with its members, wrong action size).
  BsnSpec(std::string name, std::vector<BsnNode> nodes, int action_size);

  const std::string& name() const { return name_; }
  int action_size() const { return action_size_; }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  const std::vector<BsnNode>& nodes() const { return nodes_; }
  const BsnNode& node(int i) const { return nodes_[i]; }
  // Index of each node's parents, in the order listed.
  const std::vector<int>& parent_ids(int i) const { return parent_ids_[i]; }
  // Topological depth: 0 for roots, else 1 + the deepest parent.
  int depth(int i) const { return depth_[i]; }
  int num_depths() const { return num_depths_; }
  // Node indices ordered by depth, then by position in the spec: the evaluation order.
  const std::vector<int>& order() const { return order_; }
  // Total number of parent-action inputs of node i.
  int parent_action_size(int i) const;

  // Human-readable listing, one line per node.
  std::string ToText() const;
  // Graphviz dot of the DAG (nodes labelled with their action indices).
  std::string ToDot() const;
  // The spec as TOML text (round-trips through ParseBsnToml).
  std::string ToToml() const;

 private:
  std::string name_;
  int action_size_ = 0;
  std::vector<BsnNode> nodes_;
  std::vector<std::vector<int>> parent_ids_;
  std::vector<int> depth_;
  std::vector<int> order_;
  int num_depths_ = 0;
};

// Names accepted by MakeBsnPreset: the paper's presets, "sac", and "independent-K".
std::vector<std::string> BsnPresetNames();

// The action size a paper preset is written for (hopper-3p: 3, ...); 0 for "sac" and
// "independent-K", which fit any task, and for unknown names.
int BsnPresetActionSize(const std::string& name);

// A preset for a task with `action_size` actions. The paper's presets need their task's action
// size (hopper-3p: 3, walker2d-5p: 6, humanoid-*: 17); "sac" and "independent-K" fit any.
// Throws std::invalid_argument for an unknown name (listing the known ones) or a misfit.
BsnSpec MakeBsnPreset(const std::string& name, int action_size);

// Parses TOML text (see the header comment); `source` names it in error messages.
BsnSpec ParseBsnToml(const std::string& text, int action_size, const std::string& source);

// A preset name, or else a path to a TOML file.
BsnSpec LoadBsn(const std::string& preset_or_path, int action_size);

}  // namespace bsac::algo
