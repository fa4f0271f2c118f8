// The DAG actor: one tanh-Gaussian MLP per BSN node, evaluated depth by depth.
//
// Data flow (B = batch, O = obs size, H = hidden width, m = nodes, A = actions):
//   obs[B x O] -> fused state projection Z0[m*H x B] (first layer, state part, all nodes)
//   for each depth: Z0_n += W_parents,n * parent actions; ReLU; grouped H x H layer; ReLU;
//                   head_n -> (mean, log_std)[2 A_n x B] -> tanh-Gaussian -> a_n, log p_n
//   node actions -> joint action[A x B] (tanh space, env index order)
// Backward runs the depths in reverse; a child's gradient with respect to its parents' actions
// flows into the parents through their reparameterised samples.
//
// Per-node arrays ("segments") are stacked in evaluation order: node n's rows start at
// seg_row(n). Layout is feature-major as in kernels/dense.h.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "algo/bsn.h"
#include "algo/learner.h"
#include "kernels/aligned.h"
#include "kernels/param_arena.h"
#include "kernels/tanh_gaussian.h"

namespace bsac::algo {

struct ActorConfig {
  int hidden = 256;                   // width of both hidden layers, a multiple of 16
  kernels::LogStdBounds log_std{};    // clamp of the raw log-std
};

class DagActor {
 public:
  // Per-batch buffers; one per shard, reused across updates (no allocation per update).
  struct Workspace {
    int batch = 0;
    // False: forwards leave node_log_prob as it is (acting needs the actions alone).
    bool log_probs = true;
    // Hidden layers 0 and 1, [m*H x B] each, activated in place (h = ReLU(z) over z); their
    // gradients below likewise (dh becomes dz).
    kernels::AlignedFloats h0, h1;
    kernels::AlignedFloats head;                   // [2A x B], node segments of 2 A_n rows
    kernels::AlignedFloats pre_tanh, seg_action;   // [A x B], node segments
    kernels::AlignedFloats node_log_prob;          // [m x B], evaluation order
    // Per-task scratch of ForwardSplit, each task's part on its own cache lines.
    kernels::AlignedFloats parent_in;              // [max P x B] per ForwardSplit task
    kernels::AlignedFloats split_h0;               // [H x B] per ForwardSplit task
    kernels::AlignedFloats split_out;              // head outputs of ForwardSplit tasks 1, 2, ...
    kernels::AlignedFloats action;                 // [A x B], joint, env index order
    // Gradients.
    kernels::AlignedFloats dh0, dh1;               // [m*H x B]
    kernels::AlignedFloats dhead;                  // [2A x B]
    kernels::AlignedFloats dseg_action;            // [A x B], node segments
    kernels::AlignedFloats dparent_in;             // [max P x B]
  };

  DagActor() = default;
  // action_scale[A]: half the range of each action (the env action is center + scale * a).
  DagActor(BsnSpec spec, int obs_size, std::vector<float> action_scale, ActorConfig config);

  // Declares this actor's tensors in `arena` under `prefix` ("actor/...").
  void Declare(kernels::ParamArena& arena, const std::string& prefix) const;
  // Resolves the tensors after arena.Allocate(); checks the grouped layers are contiguous.
  void Bind(const kernels::ParamArena& arena, const std::string& prefix);
  // PyTorch's nn.Linear initialisation, U(-1/sqrt(fan_in), 1/sqrt(fan_in)), from (seed, tensor).
  void Initialize(kernels::ParamArena& arena, uint64_t seed) const;

  // `tasks`: how many ForwardSplit tasks may share the workspace (each has its own parents'
  // input buffer).
  void PrepareWorkspace(Workspace& ws, int batch, int tasks = 1) const;

  // Batch-1 copies of the weights with few inputs, column-major (kernels::DenseForwardColumns):
  // the state projection when the observation has fewer than kernels::kColumnsLeadBelow floats
  // (Hopper, Walker2d; not Humanoid's 376), and every node's parents' part. Row-major, a batch-1
  // product spends more on summing each short row than on reading it (hopper-3p: a fifth of its
  // action for 4% of its weights). A forward given them must be given the parameters they were
  // made from (ActColumns below keeps them current).
  struct Columns {
    kernels::AlignedFloats state;    // [O x m*H], or empty
    kernels::AlignedFloats parents;  // node at evaluation position k: [P x H] from parent_at[k]
    std::vector<int64_t> parent_at;
  };
  void PrepareColumns(const float* params, Columns& columns) const;

  // Samples actions for obs[B x O] (batch-major) with noise[A x B] in node-segment layout, or
  // the deterministic action tanh(mean) when noise is null. Leaves ws.action, per-node log-probs
  // (log-Jacobian of the action scale included; not with ws.log_probs false) and all
  // intermediates in `ws`. At batch 1,
  // `columns` (may be null) made from `params` serve the products with few inputs.
  void Forward(const float* params, const float* obs, const float* noise, Workspace& ws,
               const Columns* columns = nullptr) const;

  // A split of one forward into `tasks` concurrent tasks per phase: phase 0 runs the state
  // projection (rows in multiples of 16) and the depth-0 nodes, each node on the task that
  // computes its projection rows; phase d runs the nodes of depth d. Tasks are balanced by the
  // bytes of weights they read: at batch 1 a forward streams every weight once, from L3 when
  // they exceed a core's L2 (humanoid-5p: 3.2 MB), and two cores stream twice as fast.
  struct SplitPlan {
    int tasks = 1;
    std::vector<std::vector<std::pair<int, int>>> rows;  // [task]: projection rows [begin, end)
    std::vector<std::vector<std::vector<int>>> nodes;    // [phase][task]: evaluation positions
  };
  SplitPlan PlanSplit(int tasks) const;
  // Runs fn(t) once for every t in [0, tasks), possibly concurrently, and returns when all are
  // done.
  using TaskRunner = std::function<void(int tasks, const std::function<void(int)>& fn)>;
  // Forward with the work of each phase spread over plan.tasks tasks, all phases in one call of
  // `run` (tasks wait for each other between phases, and run any list no task has started, so a
  // runner that runs the tasks one after the other still finishes); the workspace must be
  // prepared for that many tasks. At batch 1 a depth with one node (a chain such as hopper-3p)
  // splits that node's hidden layer by rows instead: each task forms the layer's input itself
  // and computes its rows (multiples of 16), then every task runs the node's head for itself,
  // so the chain waits once per node. With an observation of at most H / 4 floats each node
  // projects its own rows (phase 0 has no projection step, and a single root splits too). The
  // result equals Forward's (with the same `columns`) bit for bit: every output row is computed
  // by the same kernel on the same inputs, only maybe by another thread.
  void ForwardSplit(const float* params, const float* obs, const float* noise, Workspace& ws,
                    const SplitPlan& plan, const TaskRunner& run,
                    const Columns* columns = nullptr) const;

  // Accumulates parameter gradients into grads (same layout as params) from
  // d_action[A x B] (joint, env order; may be null) and d_log_prob[m x B] (evaluation order;
  // may be null), after Forward with the same obs and noise. ws.dseg_action is overwritten.
  void Backward(const float* params, float* grads, const float* obs, const float* noise,
                const float* d_action, const float* d_log_prob, Workspace& ws) const;

  const BsnSpec& spec() const { return spec_; }
  int obs_size() const { return obs_size_; }
  int action_size() const { return spec_.action_size(); }
  int hidden() const { return config_.hidden; }
  const ActorConfig& config() const { return config_; }
  // Row of node i's segment in node-segment arrays, and the node at evaluation position k.
  int seg_row(int node) const { return nodes_[node].seg_row; }
  int eval_position(int node) const { return nodes_[node].position; }
  // sum over node i's actions of log(action scale): what its log-probabilities include for the
  // scaling from tanh space to the env's action units.
  float NodeLogScale(int node) const { return seg_log_scale_[node]; }
  // Copies a [A x B] node-segment array into joint env index order.
  void SegmentsToJoint(float* joint, const float* seg, int batch) const;
  // Multiply-adds of one forward at batch 1 (for GFLOP/s figures).
  double ForwardFlopsPerSample() const;

  // The parameters of `arena` (declared under "actor/") as readable tensors per node:
  // <node>/layer0/weight [H, O + P] (state rows, then the parent-action columns), layer0/bias,
  // layer1/{weight,bias}, head/{weight,bias}. Throws std::invalid_argument for a node name that
  // cannot name a group (empty, or with '/' or '.').
  std::vector<NamedTensor> ReadableTensors(const kernels::ParamArena& arena) const;
  // Attributes that make those tensors a policy for readers without our code (relative to the
  // actor's group).
  std::vector<FileAttribute> Describe() const;

 private:
  struct Node {
    int position = 0;   // in evaluation order
    int seg_row = 0;    // first row of its action segment
    int actions = 0;    // A_n
    int parent_size = 0;
    std::vector<int> parent_rows;  // segment rows of its parent actions, in input order
    // Offsets into the arena (floats).
    int64_t w_parent = -1, w1 = 0, b1 = 0, w_head = 0, b_head = 0;
  };
  // Where a node's head writes, in node-segment layout: [2A x B] mean and log-std, [A x B]
  // pre-tanh and action, [m x B] log-probs by evaluation position. WorkspaceOut: ws's own.
  struct HeadOut {
    float* head;
    float* pre_tanh;
    float* seg_action;
    float* log_prob;
  };
  static HeadOut WorkspaceOut(Workspace& ws);
  // Everything of the node at evaluation position k after its state projection: parents' part
  // of the first layer, hidden layers, head, tanh-Gaussian. parent_in: [max P x B] scratch.
  void ForwardNode(const float* params, const Columns* columns, int k, const float* noise,
                   float* parent_in, Workspace& ws) const;
  // Its parts: z[H x B] = the node's rows of the state projection; z += the parents' part (their
  // actions read from seg_action), then ReLU; rows [r0, r1) of the hidden layer from z into
  // ws.h1; the head and tanh-Gaussian from h1 into `out`.
  // (`columns` serve batch 1 where given; ProjectRows: rows [r0, r1) of the state projection.)
  void ProjectRows(const float* params, const Columns* columns, const float* obs, float* y, int r0,
                   int r1, int b) const;
  void NodeProject(const float* params, const Columns* columns, int k, const float* obs, float* z,
                   int b) const;
  void NodeInput(const float* params, const Columns* columns, int k, const float* seg_action,
                 float* parent_in, float* z, int b) const;
  void NodeHidden(const float* params, int k, const float* z, int r0, int r1, Workspace& ws) const;
  void NodeHead(const float* params, int k, const float* noise, const float* h1,
                const HeadOut& out, int b) const;
  // Floats of weights ForwardNode(k) reads.
  double NodeWeights(int k) const;

  struct Depth {
    int first = 0, count = 0;  // evaluation positions [first, first + count)
  };

  BsnSpec spec_;
  int obs_size_ = 0;
  ActorConfig config_;
  std::vector<float> log_scale_;      // [A] in env index order
  std::vector<float> seg_log_scale_;  // sum of log scale per node
  std::vector<Node> nodes_;           // by node index
  std::vector<int> order_;            // node index at each evaluation position
  std::vector<Depth> depths_;
  int64_t w_state_ = 0, b_state_ = 0;
  int max_parent_ = 0;
};

// The batch-1 column copies (DagActor::Columns) of one actor's parameters, made again whenever
// the arena's generation says its values may have changed: an update, a checkpoint load or any
// other write through a non-const accessor.
class ActColumns {
 public:
  const DagActor::Columns* Get(const DagActor& actor, const kernels::ParamArena& params);

 private:
  DagActor::Columns columns_;
  uint64_t generation_ = 0;  // of the arena they were made from (unique to it); 0: none
};

// A BSN as attributes of the group /bsn (name) and /bsn/nodes/<node> (actions, parents), for
// the checkpoints of every learner with a DAG actor.
std::vector<FileAttribute> BsnAttributes(const BsnSpec& spec);

}  // namespace bsac::algo
