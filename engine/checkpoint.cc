#include "engine/checkpoint.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>

#include "engine/version.h"
#include "io/h5_file.h"
#include "io/replay_dump.h"

namespace bsac::engine {
namespace {

using io::H5File;
using io::Shape;

// One readable tensor of the file, gathered from runs of a flat (arena-layout) array.
struct Piece {
  int64_t src = 0, dst = 0, count = 0;  // floats: arena offset, tensor offset, run length
};
struct Tensor {
  std::string path;  // relative to the network group, e.g. "hip/layer0/weight"
  Shape shape;
  std::vector<Piece> pieces;
};

// The readable tensors of one network over its arena, and the attributes of its groups.
struct NetworkMap {
  std::vector<Tensor> tensors;
  int64_t arena_size = 0;
  int64_t covered = 0;  // floats of real (non-padding) parameters in the arena
  void Add(Tensor t) { tensors.push_back(std::move(t)); }
};

int64_t Offset(const kernels::ParamArena& arena, const std::string& name) {
  return arena.views()[arena.Find(name)].offset;
}

Tensor Direct(const kernels::ParamArena& arena, const std::string& view, std::string path) {
  const auto& v = arena.views()[arena.Find(view)];
  return Tensor{std::move(path), Shape(v.shape.begin(), v.shape.end()), {{v.offset, 0, v.size}}};
}

void CheckName(const std::string& name) {
  if (name.empty() || name.find_first_of("/.") != std::string::npos) {
    throw std::invalid_argument("BSN node name '" + name +
                                "' cannot name an HDF5 group (it is empty or has '/' or '.')");
  }
}

// Actor: per node (k = evaluation position, P = parent actions, O = obs, H = hidden):
//   layer0/weight [H, O + P]: row r = state_projection row k*H + r, then layer0_parents row r.
NetworkMap ActorMap(const algo::DagActor& actor, const kernels::ParamArena& arena) {
  NetworkMap map;
  map.arena_size = arena.size();
  for (const auto& v : arena.views()) map.covered += v.size;
  const algo::BsnSpec& spec = actor.spec();
  const int h = actor.hidden(), o = actor.obs_size();
  const int64_t w_state = Offset(arena, "actor/state_projection/weight");
  const int64_t b_state = Offset(arena, "actor/state_projection/bias");
  for (int i = 0; i < spec.num_nodes(); ++i) {
    const std::string& name = spec.node(i).name;
    CheckName(name);
    const int k = actor.eval_position(i), p = spec.parent_action_size(i);
    Tensor w0{name + "/layer0/weight", {h, o + p}, {}};
    const int64_t w_parent = p > 0 ? Offset(arena, "actor/" + name + "/layer0_parents/weight") : 0;
    for (int r = 0; r < h; ++r) {
      w0.pieces.push_back({w_state + (int64_t{k} * h + r) * o, int64_t{r} * (o + p), o});
      if (p > 0) w0.pieces.push_back({w_parent + int64_t{r} * p, int64_t{r} * (o + p) + o, p});
    }
    map.Add(std::move(w0));
    map.Add(Tensor{name + "/layer0/bias", {h}, {{b_state + int64_t{k} * h, 0, h}}});
    for (const char* t : {"layer1/weight", "layer1/bias", "head/weight", "head/bias"}) {
      map.Add(Direct(arena, "actor/" + name + "/" + t, name + "/" + t));
    }
  }
  return map;
}

// Twin critic: q<g>/layer0/weight [H, O + A] from the fused state and action weights' rows
// [g*H, (g+1)*H); biases are slices of the fused ones. The state value (one head, no action):
// layer0/weight [H, O] and the rest directly under the group.
NetworkMap CriticMap(const kernels::ParamArena& arena, const std::string& prefix, int obs_size,
                     int action_size, int hidden, int heads) {
  NetworkMap map;
  map.arena_size = arena.size();
  for (const auto& v : arena.views()) map.covered += v.size;
  const int h = hidden, o = obs_size, a = action_size;
  const int64_t ws = Offset(arena, prefix + "layer0/state_weight");
  const int64_t wa = a > 0 ? Offset(arena, prefix + "layer0/action_weight") : 0;
  const int64_t b0 = Offset(arena, prefix + "layer0/bias");
  const int64_t b1 = Offset(arena, prefix + "layer1/bias");
  const int64_t bo = Offset(arena, prefix + "out/bias");
  for (int g = 0; g < heads; ++g) {
    const std::string q = heads == 1 ? "" : (g == 0 ? "q1/" : "q2/");
    Tensor w0{q + "layer0/weight", {h, o + a}, {}};
    for (int r = 0; r < h; ++r) {
      const int64_t row = int64_t{g} * h + r;
      w0.pieces.push_back({ws + row * o, int64_t{r} * (o + a), o});
      if (a > 0) w0.pieces.push_back({wa + row * a, int64_t{r} * (o + a) + o, a});
    }
    map.Add(std::move(w0));
    map.Add(Tensor{q + "layer0/bias", {h}, {{b0 + int64_t{g} * h, 0, h}}});
    map.Add(Direct(arena, prefix + q + "layer1/weight", q + "layer1/weight"));
    map.Add(Tensor{q + "layer1/bias", {h}, {{b1 + int64_t{g} * h, 0, h}}});
    map.Add(Direct(arena, prefix + q + "out/weight", q + "out/weight"));
    map.Add(Tensor{q + "out/bias", {1}, {{bo + g, 0, 1}}});
  }
  return map;
}

void CheckCoverage(const NetworkMap& map, const std::string& what) {
  int64_t n = 0;
  for (const auto& t : map.tensors) {
    for (const auto& p : t.pieces) n += p.count;
  }
  if (n != map.covered) {
    throw std::logic_error("checkpoint: the " + what + " map covers " + std::to_string(n) +
                           " of " + std::to_string(map.covered) + " parameters");
  }
}

void WriteNetwork(H5File& f, const std::string& group, const NetworkMap& map, const float* flat) {
  for (const auto& t : map.tensors) {
    std::vector<float> buf(static_cast<size_t>(H5File::Count(t.shape)));
    for (const auto& p : t.pieces) std::copy_n(flat + p.src, p.count, buf.data() + p.dst);
    f.Write(group + "/" + t.path, buf, t.shape);
  }
}

// Reads a network into `flat` (zero-initialised, arena layout).
void ReadNetwork(const H5File& f, const std::string& group, const NetworkMap& map, float* flat) {
  for (const auto& t : map.tensors) {
    const std::vector<float> buf = f.Read<float>(group + "/" + t.path, t.shape);
    for (const auto& p : t.pieces) std::copy_n(buf.data() + p.dst, p.count, flat + p.src);
  }
}

std::string Range(const std::string& what, int begin, int end) {
  return what + "[" + std::to_string(begin) + ":" + std::to_string(end) + "]";
}

// Attributes that make the actor readable without our code.
void DescribeActor(H5File& f, const algo::DagActor& actor) {
  const algo::BsnSpec& spec = actor.spec();
  const int o = actor.obs_size();
  f.CreateGroup("actor");
  f.SetInt("actor", "hidden", actor.hidden());
  f.SetInt("actor", "obs_size", o);
  f.SetInt("actor", "action_size", actor.action_size());
  f.SetDouble("actor", "log_std_min", actor.config().log_std.min);
  f.SetDouble("actor", "log_std_max", actor.config().log_std.max);
  std::vector<std::string> order;
  for (int i : spec.order()) order.push_back(spec.node(i).name);
  f.SetStrings("actor", "evaluation_order", order);
  f.SetString("actor", "policy",
              "per node: x = concat(obs, parent actions); h0 = relu(layer0 x); h1 = relu(layer1 "
              "h0); head h1 = (mean, raw log_std); action = tanh(mean + exp(clamp(log_std, "
              "log_std_min, log_std_max)) noise), deterministic: tanh(mean); env action = low + "
              "(action + 1) / 2 (high - low)");
  for (int i = 0; i < spec.num_nodes(); ++i) {
    const algo::BsnNode& node = spec.node(i);
    const std::string g = "actor/" + node.name;
    std::vector<int64_t> actions(node.actions.begin(), node.actions.end());
    std::vector<int64_t> parent_actions;
    std::vector<std::string> inputs = {Range("obs", 0, o)};
    for (int p : spec.parent_ids(i)) {
      for (int a : spec.node(p).actions) {
        parent_actions.push_back(a);
        inputs.push_back("action[" + std::to_string(a) + "] of " + spec.node(p).name);
      }
    }
    f.SetInts(g, "actions", actions);
    f.SetStrings(g, "parents", node.parents);
    f.SetInt(g, "depth", spec.depth(i));
    f.SetInt(g, "evaluation_position", actor.eval_position(i));
    f.SetString(g + "/layer0", "activation", "relu");
    f.SetStrings(g + "/layer0", "inputs", inputs);
    f.SetInts(g + "/layer0", "input_action_indices", parent_actions);
    f.SetString(g + "/layer1", "activation", "relu");
    f.SetString(g + "/head", "activation", "none");
    const int an = static_cast<int>(node.actions.size());
    f.SetStrings(g + "/head", "rows",
                 {Range("mean", 0, an) + " = rows " + std::to_string(0) + ".." +
                      std::to_string(an - 1),
                  Range("log_std", 0, an) + " = rows " + std::to_string(an) + ".." +
                      std::to_string(2 * an - 1) + " (raw, before clamping)"});
    f.SetInts(g + "/head", "action_indices", actions);
  }
}

void DescribeValue(H5File& f, const std::string& group, int obs_size) {
  f.SetString(group, "network", "state value: v = out(relu(layer1(relu(layer0(obs)))))");
  f.SetString(group + "/layer0", "activation", "relu");
  f.SetStrings(group + "/layer0", "inputs", {Range("obs", 0, obs_size)});
  f.SetString(group + "/layer1", "activation", "relu");
  f.SetString(group + "/out", "activation", "none");
}

void DescribeCritic(H5File& f, const std::string& group, int obs_size, int action_size) {
  f.SetString(group, "network", "twin Q: q = out(relu(layer1(relu(layer0(concat(obs, action))))))"
                                ", action in tanh space [-1, 1]");
  for (const char* q : {"q1", "q2"}) {
    const std::string g = group + "/" + q;
    f.SetString(g + "/layer0", "activation", "relu");
    f.SetStrings(g + "/layer0", "inputs",
                 {Range("obs", 0, obs_size), Range("action", 0, action_size)});
    f.SetString(g + "/layer1", "activation", "relu");
    f.SetString(g + "/out", "activation", "none");
  }
}

// FNV-1a 64 of the text attributes, which HDF5 keeps outside the checksummed object headers.
int64_t TextChecksum(const std::vector<std::string>& texts) {
  uint64_t h = 1469598103934665603ull;
  for (const auto& t : texts) {
    for (unsigned char c : t) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xffu) * 1099511628211ull;
  }
  return static_cast<int64_t>(h);
}

std::vector<std::string> Texts(const CheckpointInfo& info) {
  return {info.task_id, info.bsn_toml, info.config_toml, info.engine_version,
          info.mujoco_version};
}

// Every dataset a checkpoint of this learner holds, with its shape.
// value: the V-network variant's map, null for target-q (which has critic_target instead).
std::map<std::string, Shape> ExpectedDatasets(const NetworkMap& actor, const NetworkMap& critic,
                                              const NetworkMap* value, int temperatures,
                                              int action_size, int64_t state_bytes) {
  std::map<std::string, Shape> out;
  const auto network = [&](const NetworkMap& map, const std::string& name, const char* target) {
    for (const auto& t : map.tensors) {
      out[name + "/" + t.path] = t.shape;
      if (target != nullptr) out[std::string(target) + "/" + t.path] = t.shape;
      out["optimizer/" + name + "/m/" + t.path] = t.shape;
      out["optimizer/" + name + "/v/" + t.path] = t.shape;
    }
    out["optimizer/" + name + "/step"] = Shape{};
  };
  network(actor, "actor", nullptr);
  network(critic, "critic", value == nullptr ? "critic_target" : nullptr);
  if (value != nullptr) network(*value, "value", "value_target");
  out["optimizer/alpha/step"] = Shape{};
  out["optimizer/alpha/m"] = Shape{temperatures};
  out["optimizer/alpha/v"] = Shape{temperatures};
  out["temperature/log_alpha"] = Shape{temperatures};
  out["task/action_low"] = Shape{action_size};
  out["task/action_high"] = Shape{action_size};
  out["trainer/state"] = Shape{state_bytes};
  return out;
}

// Format and version of an open file, with a hint for foreign files.
void CheckFormat(const H5File& f) {
  if (!f.HasAttribute("/", "format")) {
    throw std::runtime_error(f.path() + " is not a bsac checkpoint: it has no root attribute "
                             "'format' (an HDF5 file from another program?)");
  }
  const std::string format = f.GetString("/", "format");
  if (format != kCheckpointFormat) {
    throw std::runtime_error(f.path() + " is a '" + format + "' file, not a '" +
                             kCheckpointFormat + "'");
  }
  const int64_t version = f.GetInt("/", "version");
  if (version != kCheckpointVersion) {
    throw std::runtime_error(f.path() + " is a checkpoint of format version " +
                             std::to_string(version) + "; this build reads version " +
                             std::to_string(kCheckpointVersion) +
                             " (use the engine that wrote it, or convert it)");
  }
}

CheckpointInfo ReadInfo(const H5File& f) {
  CheckFormat(f);
  CheckpointInfo info;
  info.engine_version = f.GetString("/", "engine_version");
  info.mujoco_version = f.GetString("/", "mujoco_version");
  info.task_id = f.GetString("task", "id");
  info.obs_size = static_cast<int>(f.GetInt("task", "obs_size"));
  info.action_size = static_cast<int>(f.GetInt("task", "action_size"));
  if (info.obs_size <= 0 || info.action_size <= 0) {
    throw std::runtime_error(f.path() + ": /task has non-positive sizes (damaged file?)");
  }
  info.action_low = f.Read<double>("task/action_low", {info.action_size});
  info.action_high = f.Read<double>("task/action_high", {info.action_size});
  info.bsn_toml = f.GetString("bsn", "toml");
  info.config_toml = f.GetString("config", "toml");
  info.step = f.GetInt("counters", "step");
  info.episode = f.GetInt("counters", "episode");
  info.updates = f.GetInt("counters", "updates");
  info.eval_return = f.GetDouble("counters", "eval_return");
  Shape state_shape;
  const std::vector<uint8_t> state = f.ReadAny<uint8_t>("trainer/state", &state_shape);
  if (state_shape.size() != 1) {
    throw std::runtime_error(f.path() + ": dataset '/trainer/state' has shape " +
                             io::ToString(state_shape) + ", expected [n]");
  }
  info.trainer_state.assign(state.begin(), state.end());
  if (f.GetInt("/", "text_checksum") != TextChecksum(Texts(info))) {
    throw std::runtime_error(f.path() + ": the text attributes (task id, BSN, configuration, "
                             "versions) do not match their checksum: the file is damaged");
  }
  return info;
}

// Opens a checkpoint; every HDF5 failure arrives as io::H5Error (a std::runtime_error).
H5File OpenCheckpoint(const std::string& path) { return H5File::Open(path); }

}  // namespace

void SaveCheckpoint(const std::string& path, algo::BsacLearner& learner,
                    const CheckpointInfo& info_in) {
  const algo::DagActor& actor = learner.actor();
  const int o = actor.obs_size(), a = actor.action_size();
  CheckpointInfo info = info_in;
  info.obs_size = o;
  info.action_size = a;
  info.bsn_toml = actor.spec().ToToml();
  info.updates = learner.updates();
  if (info.engine_version.empty()) info.engine_version = kEngineVersion;
  if (static_cast<int>(info.action_low.size()) != a ||
      static_cast<int>(info.action_high.size()) != a) {
    throw std::invalid_argument("checkpoint " + path + ": action bounds have " +
                                std::to_string(info.action_low.size()) + " and " +
                                std::to_string(info.action_high.size()) + " entries for " +
                                std::to_string(a) + " actions");
  }
  const NetworkMap actor_map = ActorMap(actor, learner.actor_params());
  const NetworkMap critic_map =
      CriticMap(learner.critic_params(), "critic/", o, a, actor.hidden(), 2);
  const bool v_net = learner.config().variant == algo::Variant::kValueNetwork;
  const NetworkMap value_map =
      v_net ? CriticMap(learner.value_params(), "value/", o, 0, actor.hidden(), 1) : NetworkMap{};
  CheckCoverage(actor_map, "actor");
  CheckCoverage(critic_map, "critic");
  if (v_net) CheckCoverage(value_map, "value");

  io::AtomicWrite(path, [&](H5File& f) {
    f.SetString("/", "format", kCheckpointFormat);
    f.SetInt("/", "version", kCheckpointVersion);
    f.SetString("/", "engine_version", info.engine_version);
    f.SetString("/", "mujoco_version", info.mujoco_version);
    f.SetInt("/", "text_checksum", TextChecksum(Texts(info)));

    f.CreateGroup("task");
    f.SetString("task", "id", info.task_id);
    f.SetInt("task", "obs_size", o);
    f.SetInt("task", "action_size", a);
    f.Write("task/action_low", info.action_low, {a});
    f.Write("task/action_high", info.action_high, {a});

    const algo::BsnSpec& spec = actor.spec();
    f.CreateGroup("bsn");
    f.SetString("bsn", "name", spec.name());
    f.SetString("bsn", "toml", info.bsn_toml);
    for (int i = 0; i < spec.num_nodes(); ++i) {
      const std::string g = "bsn/nodes/" + spec.node(i).name;
      CheckName(spec.node(i).name);
      f.CreateGroup(g);
      f.SetInts(g, "actions", std::vector<int64_t>(spec.node(i).actions.begin(),
                                                   spec.node(i).actions.end()));
      f.SetStrings(g, "parents", spec.node(i).parents);
    }
    f.CreateGroup("config");
    f.SetString("config", "toml", info.config_toml);

    f.CreateGroup("counters");
    f.SetInt("counters", "step", info.step);
    f.SetInt("counters", "episode", info.episode);
    f.SetInt("counters", "updates", info.updates);
    f.SetDouble("counters", "eval_return", info.eval_return);
    f.Write("trainer/state", std::vector<uint8_t>(info.trainer_state.begin(),
                                                  info.trainer_state.end()),
            {static_cast<int64_t>(info.trainer_state.size())});

    WriteNetwork(f, "actor", actor_map, learner.actor_params().data());
    DescribeActor(f, actor);
    WriteNetwork(f, "critic", critic_map, learner.critic_params().data());
    DescribeCritic(f, "critic", o, a);
    f.SetString("critic", "variant", algo::ToString(learner.config().variant));
    if (v_net) {
      WriteNetwork(f, "value", value_map, learner.value_params().data());
      WriteNetwork(f, "value_target", value_map, learner.value_target_params().data());
      DescribeValue(f, "value", o);
      DescribeValue(f, "value_target", o);
    } else {
      WriteNetwork(f, "critic_target", critic_map, learner.critic_target_params().data());
      DescribeCritic(f, "critic_target", o, a);
    }

    const auto optimizer = [&](const std::string& net, const NetworkMap& map,
                               kernels::Adam& adam) {
      WriteNetwork(f, "optimizer/" + net + "/m", map, adam.first_moment().data());
      WriteNetwork(f, "optimizer/" + net + "/v", map, adam.second_moment().data());
      f.Write("optimizer/" + net + "/step", std::vector<int64_t>{adam.step_count()}, {});
    };
    optimizer("actor", actor_map, learner.actor_optimizer());
    optimizer("critic", critic_map, learner.critic_optimizer());
    if (v_net) optimizer("value", value_map, learner.value_optimizer());
    kernels::Adam& alpha = learner.alpha_optimizer();
    const int64_t t = static_cast<int64_t>(learner.log_alpha().size());
    f.Write("optimizer/alpha/m", alpha.first_moment(), {t});
    f.Write("optimizer/alpha/v", alpha.second_moment(), {t});
    f.Write("optimizer/alpha/step", std::vector<int64_t>{alpha.step_count()}, {});
    f.SetString("optimizer", "algorithm",
                "Adam (PyTorch's formula); m, v per tensor in the weights' layout");
    f.Write("temperature/log_alpha", learner.log_alpha(), {t});
    f.SetString("temperature", "weighting", algo::ToString(learner.config().weighting));
  });
}

CheckpointInfo ReadCheckpointInfo(const std::string& path) {
  const H5File f = OpenCheckpoint(path);
  return ReadInfo(f);
}

void LoadCheckpoint(const std::string& path, algo::BsacLearner& learner, CheckpointInfo* info_out,
                    const std::string& expected_task) {
  const H5File f = OpenCheckpoint(path);
  CheckpointInfo info = ReadInfo(f);
  const algo::DagActor& actor = learner.actor();
  const int o = actor.obs_size(), a = actor.action_size();
  if (!expected_task.empty() && info.task_id != expected_task) {
    throw std::runtime_error(path + " is a checkpoint for task '" + info.task_id +
                             "', not for '" + expected_task + "'");
  }
  if (info.obs_size != o || info.action_size != a) {
    throw std::runtime_error(path + " is for observations of " + std::to_string(info.obs_size) +
                             " and " + std::to_string(info.action_size) +
                             " actions; this learner has " + std::to_string(o) + " and " +
                             std::to_string(a) + " (another task?)");
  }
  const std::string bsn = actor.spec().ToToml();
  if (info.bsn_toml != bsn) {
    throw std::runtime_error(path + " was written for another BSN (its /bsn toml differs from "
                             "this learner's '" + actor.spec().name() + "'); file's BSN:\n" +
                             info.bsn_toml);
  }

  // Files without the attribute predate the V-network variant: target-q.
  const std::string variant =
      f.HasAttribute("critic", "variant") ? f.GetString("critic", "variant") : "target-q";
  const std::string want = algo::ToString(learner.config().variant);
  if (variant != want) {
    throw std::runtime_error(path + " holds a '" + variant + "' learner (/critic@variant); this "
                             "run is configured for '" + want + "' (set variant = \"" + variant +
                             "\" to load it)");
  }
  const bool v_net = learner.config().variant == algo::Variant::kValueNetwork;
  const NetworkMap actor_map = ActorMap(actor, learner.actor_params());
  const NetworkMap critic_map =
      CriticMap(learner.critic_params(), "critic/", o, a, actor.hidden(), 2);
  const NetworkMap value_map =
      v_net ? CriticMap(learner.value_params(), "value/", o, 0, actor.hidden(), 1) : NetworkMap{};
  const int temperatures = static_cast<int>(learner.log_alpha().size());
  const auto expected = ExpectedDatasets(actor_map, critic_map, v_net ? &value_map : nullptr,
                                         temperatures, a,
                                         static_cast<int64_t>(info.trainer_state.size()));
  const std::vector<std::string> present = f.ListDatasets();
  const std::set<std::string> present_set(present.begin(), present.end());
  std::vector<std::string> unknown, missing;
  for (const auto& p : present) {
    if (!expected.count(p)) unknown.push_back("/" + p);
  }
  for (const auto& [p, shape] : expected) {
    if (!present_set.count(p)) missing.push_back("/" + p);
  }
  const auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (size_t i = 0; i < v.size() && i < 5; ++i) s += (i ? ", " : "") + v[i];
    if (v.size() > 5) s += ", ... (" + std::to_string(v.size()) + " in all)";
    return s;
  };
  if (!missing.empty()) {
    throw std::runtime_error(path + " lacks tensors this learner needs: " + list(missing) +
                             " (damaged file, or another network layout)");
  }
  if (!unknown.empty()) {
    throw std::runtime_error(path + " has tensors this learner does not know: " + list(unknown) +
                             " (written by another engine version or network layout?)");
  }

  // Everything into temporaries first: a failure leaves the learner as it was.
  std::vector<float> actor_p(learner.actor_params().size(), 0.0f);
  std::vector<float> critic_p(learner.critic_params().size(), 0.0f);
  std::vector<float> target_p(learner.critic_target_params().size(), 0.0f);
  std::vector<float> actor_m(actor_p.size(), 0.0f), actor_v(actor_p.size(), 0.0f);
  std::vector<float> critic_m(critic_p.size(), 0.0f), critic_v(critic_p.size(), 0.0f);
  ReadNetwork(f, "actor", actor_map, actor_p.data());
  ReadNetwork(f, "critic", critic_map, critic_p.data());
  std::vector<float> value_p(learner.value_params().size(), 0.0f);
  std::vector<float> value_target_p(value_p.size(), 0.0f);
  std::vector<float> value_m(value_p.size(), 0.0f), value_v(value_p.size(), 0.0f);
  if (v_net) {
    ReadNetwork(f, "value", value_map, value_p.data());
    ReadNetwork(f, "value_target", value_map, value_target_p.data());
    ReadNetwork(f, "optimizer/value/m", value_map, value_m.data());
    ReadNetwork(f, "optimizer/value/v", value_map, value_v.data());
  } else {
    ReadNetwork(f, "critic_target", critic_map, target_p.data());
  }
  ReadNetwork(f, "optimizer/actor/m", actor_map, actor_m.data());
  ReadNetwork(f, "optimizer/actor/v", actor_map, actor_v.data());
  ReadNetwork(f, "optimizer/critic/m", critic_map, critic_m.data());
  ReadNetwork(f, "optimizer/critic/v", critic_map, critic_v.data());
  const auto step = [&](const std::string& net) {
    const int64_t s = f.Read<int64_t>("optimizer/" + net + "/step", {})[0];
    if (s < 0) throw std::runtime_error(path + ": negative /optimizer/" + net + "/step");
    return s;
  };
  const int64_t actor_step = step("actor"), critic_step = step("critic"),
                alpha_step = step("alpha"), value_step = v_net ? step("value") : 0;
  const std::vector<float> alpha_m = f.Read<float>("optimizer/alpha/m", {temperatures});
  const std::vector<float> alpha_v = f.Read<float>("optimizer/alpha/v", {temperatures});
  const std::vector<float> log_alpha = f.Read<float>("temperature/log_alpha", {temperatures});
  for (const std::vector<float>* v : std::initializer_list<const std::vector<float>*>{
           &actor_v, &critic_v, &alpha_v, &value_v}) {
    for (float x : *v) {
      if (!(x >= 0.0f)) {
        throw std::runtime_error(path + ": an Adam second moment is negative or NaN (damaged?)");
      }
    }
  }

  // Commit.
  std::copy(actor_p.begin(), actor_p.end(), learner.actor_params().data());
  std::copy(critic_p.begin(), critic_p.end(), learner.critic_params().data());
  std::copy(target_p.begin(), target_p.end(), learner.critic_target_params().data());
  learner.actor_optimizer().first_moment() = std::move(actor_m);
  learner.actor_optimizer().second_moment() = std::move(actor_v);
  learner.actor_optimizer().set_step_count(actor_step);
  learner.critic_optimizer().first_moment() = std::move(critic_m);
  learner.critic_optimizer().second_moment() = std::move(critic_v);
  learner.critic_optimizer().set_step_count(critic_step);
  learner.alpha_optimizer().first_moment() = alpha_m;
  learner.alpha_optimizer().second_moment() = alpha_v;
  learner.alpha_optimizer().set_step_count(alpha_step);
  if (v_net) {
    std::copy(value_p.begin(), value_p.end(), learner.value_params().data());
    std::copy(value_target_p.begin(), value_target_p.end(), learner.value_target_params().data());
    learner.value_optimizer().first_moment() = std::move(value_m);
    learner.value_optimizer().second_moment() = std::move(value_v);
    learner.value_optimizer().set_step_count(value_step);
  }
  learner.log_alpha() = log_alpha;
  learner.set_updates(info.updates);
  if (info_out != nullptr) *info_out = std::move(info);
}

// ---- run folders ----

namespace {

namespace fs = std::filesystem;

// The step of "checkpoint-<step>.h5", or -1.
int64_t StepOf(const std::string& name) {
  const std::string prefix = "checkpoint-", suffix = ".h5";
  if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return -1;
  }
  const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 18) return -1;
  return std::stoll(digits);
}

}  // namespace

CheckpointKeeper::CheckpointKeeper(std::string folder, int keep_last)
    : folder_(std::move(folder)), keep_last_(std::max(1, keep_last)) {
  fs::create_directories(folder_);
  io::RemoveStaleTemporaries(folder_);
  if (fs::exists(BestPath())) {
    try {
      const double r = ReadCheckpointInfo(BestPath()).eval_return;
      if (!std::isnan(r)) best_return_ = r;
    } catch (const std::exception&) {
      // An unreadable best.h5 is replaced by the next evaluated checkpoint.
    }
  }
}

std::vector<std::string> CheckpointKeeper::List(const std::string& folder) {
  std::vector<std::pair<int64_t, std::string>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const int64_t step = StepOf(e.path().filename().string());
    if (step >= 0) found.emplace_back(step, e.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [s, p] : found) out.push_back(std::move(p));
  return out;
}

std::optional<std::string> CheckpointKeeper::Latest(const std::string& folder) {
  const std::vector<std::string> all = List(folder);
  if (all.empty()) return std::nullopt;
  return all.back();
}

std::string CheckpointKeeper::Save(algo::BsacLearner& learner, const CheckpointInfo& info) {
  const std::string path = folder_ + "/checkpoint-" + std::to_string(info.step) + ".h5";
  SaveCheckpoint(path, learner, info);
  if (!std::isnan(info.eval_return) && info.eval_return > best_return_) {
    // A hard link is atomic and free; where links are refused, write a second copy.
    const std::string tmp = io::TemporaryPath(BestPath());
    std::remove(tmp.c_str());
    if (link(path.c_str(), tmp.c_str()) == 0) {
      io::CommitRename(tmp, BestPath());
    } else {
      SaveCheckpoint(BestPath(), learner, info);
    }
    best_return_ = info.eval_return;
  }
  std::vector<std::string> all = List(folder_);
  for (size_t i = 0; i + keep_last_ < all.size(); ++i) std::remove(all[i].c_str());
  return path;
}

// ---- replay dumps ----

void SaveReplayDump(const std::string& path, const algo::ReplayBuffer& buffer) {
  io::ReplayDumpHeader h;
  h.obs_size = buffer.obs_size();
  h.action_size = buffer.action_size();
  h.num_envs = buffer.num_envs();
  h.capacity = buffer.capacity();
  h.final_capacity = buffer.final_capacity();
  h.added = buffer.added();
  h.final_added = buffer.final_added();
  io::ReplayDumpWriter writer(path, h);
  const algo::ReplayBuffer::ConstStorage s = buffer.storage();
  const int64_t block = io::ReplayDumpWriter::kChunkRows;
  std::vector<uint8_t> term(block), trunc(block);
  using C = io::ReplayColumn;
  for (int64_t first = 0; first < h.size(); first += block) {
    const int64_t rows = std::min(block, h.size() - first);
    writer.Write(C::kObs, first, rows, s.obs + first * h.obs_size);
    writer.Write(C::kAction, first, rows, s.action + first * h.action_size);
    writer.Write(C::kReward, first, rows, s.reward + first);
    for (int64_t r = 0; r < rows; ++r) {
      term[r] = (s.flags[first + r] & algo::ReplayBuffer::kTerminatedFlag) ? 1 : 0;
      trunc[r] = (s.flags[first + r] & algo::ReplayBuffer::kTruncatedFlag) ? 1 : 0;
    }
    writer.Write(C::kTerminated, first, rows, term.data());
    writer.Write(C::kTruncated, first, rows, trunc.data());
    writer.Write(C::kFinalIndex, first, rows, s.final_index + first);
  }
  for (int64_t first = 0; first < h.final_rows(); first += block) {
    const int64_t rows = std::min(block, h.final_rows() - first);
    writer.Write(C::kFinalObs, first, rows, s.final_obs + first * h.obs_size);
    writer.Write(C::kFinalOwner, first, rows, s.final_owner + first);
  }
  writer.Write(C::kHeadNextObs, 0, h.num_envs, s.head_next);
  writer.Commit();
}

algo::ReplayBuffer LoadReplayDump(const std::string& path) {
  const io::ReplayDumpReader reader(path);
  const io::ReplayDumpHeader& h = reader.header();
  if (h.capacity % h.num_envs != 0) {
    throw std::runtime_error(path + ": replay capacity " + std::to_string(h.capacity) +
                             " is not a multiple of " + std::to_string(h.num_envs) + " envs");
  }
  algo::ReplayBuffer buffer(h.capacity, h.obs_size, h.action_size, h.num_envs, h.final_capacity);
  const algo::ReplayBuffer::Storage s = buffer.mutable_storage();
  const int64_t block = io::ReplayDumpWriter::kChunkRows;
  std::vector<uint8_t> term(block), trunc(block);
  using C = io::ReplayColumn;
  for (int64_t first = 0; first < h.size(); first += block) {
    const int64_t rows = std::min(block, h.size() - first);
    reader.Read(C::kObs, first, rows, s.obs + first * h.obs_size);
    reader.Read(C::kAction, first, rows, s.action + first * h.action_size);
    reader.Read(C::kReward, first, rows, s.reward + first);
    reader.Read(C::kTerminated, first, rows, term.data());
    reader.Read(C::kTruncated, first, rows, trunc.data());
    for (int64_t r = 0; r < rows; ++r) {
      s.flags[first + r] = (term[r] ? algo::ReplayBuffer::kTerminatedFlag : 0) |
                           (trunc[r] ? algo::ReplayBuffer::kTruncatedFlag : 0);
    }
    reader.Read(C::kFinalIndex, first, rows, s.final_index + first);
  }
  for (int64_t first = 0; first < h.final_rows(); first += block) {
    const int64_t rows = std::min(block, h.final_rows() - first);
    reader.Read(C::kFinalObs, first, rows, s.final_obs + first * h.obs_size);
    reader.Read(C::kFinalOwner, first, rows, s.final_owner + first);
  }
  reader.Read(C::kHeadNextObs, 0, h.num_envs, s.head_next);
  try {
    buffer.Restore(h.added, h.final_added);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what() + " (damaged replay dump?)");
  }
  return buffer;
}

}  // namespace bsac::engine
