#include "engine/checkpoint.h"

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>

#include "engine/version.h"
#include "kernels/gemm.h"
#include "kernels/isa.h"
#include "io/h5_file.h"

namespace bsac::engine {
namespace {

using io::H5File;
using io::Shape;

// Checkpoints written before the attribute existed hold BSAC.
constexpr const char* kAlgorithmOfOldFiles = "bsac";

void CheckCoverage(const algo::NetworkRow& row) {
  int64_t n = 0;
  for (const auto& t : row.tensors) {
    for (const auto& p : t.pieces) n += p.count;
  }
  if (n != row.covered) {
    throw std::logic_error("checkpoint: the " + row.name + " tensors cover " + std::to_string(n) +
                           " of " + std::to_string(row.covered) + " parameters");
  }
}

void WriteTensors(H5File& f, const std::string& group, const std::vector<algo::NamedTensor>& ts,
                  const float* flat) {
  for (const auto& t : ts) {
    std::vector<float> buf(static_cast<size_t>(H5File::Count(t.shape)));
    for (const auto& p : t.pieces) std::copy_n(flat + p.src, p.count, buf.data() + p.dst);
    f.Write(group.empty() ? t.path : group + "/" + t.path, buf, t.shape);
  }
}

// Reads tensors into `flat` (zero-initialised, the row's flat layout).
void ReadTensors(const H5File& f, const std::string& group,
                 const std::vector<algo::NamedTensor>& ts, float* flat) {
  for (const auto& t : ts) {
    const std::vector<float> buf = f.Read<float>(group.empty() ? t.path : group + "/" + t.path,
                                                 t.shape);
    for (const auto& p : t.pieces) std::copy_n(buf.data() + p.dst, p.count, flat + p.src);
  }
}

void SetAttributes(H5File& f, const std::string& base, const std::vector<algo::FileAttribute>& as) {
  for (const auto& a : as) {
    std::string g = base;
    if (!a.group.empty()) g = base.empty() ? a.group : base + "/" + a.group;
    if (g.empty()) g = "/";
    if (g != "/" && !f.Exists(g)) f.CreateGroup(g);
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, int64_t>) f.SetInt(g, a.name, v);
          else if constexpr (std::is_same_v<T, double>) f.SetDouble(g, a.name, v);
          else if constexpr (std::is_same_v<T, std::string>) f.SetString(g, a.name, v);
          else if constexpr (std::is_same_v<T, std::vector<int64_t>>) f.SetInts(g, a.name, v);
          else f.SetStrings(g, a.name, v);
        },
        a.value);
  }
}

std::string OptimizerGroup(const algo::NetworkRow& row) {
  return "optimizer/" + (row.optimizer_name.empty() ? row.name : row.optimizer_name);
}

// The dataset of a moment (m or v) of tensor t of a row.
std::string MomentPath(const algo::NetworkRow& row, const char* moment, const algo::NamedTensor& t) {
  const std::string base = OptimizerGroup(row) + "/" + moment;
  return row.flat_moments ? base : base + "/" + t.path;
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

// A state array without data (an acting-only learner's) is required but not read: its shape is
// not checked (kAnyShape).
const Shape kAnyShape = {-1};

// Every dataset a checkpoint of these rows and state arrays holds, with its shape.
std::map<std::string, Shape> ExpectedDatasets(const std::vector<algo::NetworkRow>& rows,
                                              const std::vector<algo::StateArray>& arrays,
                                              int action_size, int64_t state_bytes) {
  std::map<std::string, Shape> out;
  for (const auto& s : arrays) {
    const bool read = s.f64 != nullptr || s.f32 != nullptr || s.i64 != nullptr;
    out[s.path] = read ? Shape(s.shape.begin(), s.shape.end()) : kAnyShape;
  }
  for (const auto& row : rows) {
    for (const auto& t : row.tensors) {
      const Shape shape(t.shape.begin(), t.shape.end());
      out[row.name + "/" + t.path] = shape;
      if (row.target != nullptr) out[row.target_name + "/" + t.path] = shape;
      if (row.optimizer != nullptr) {
        out[MomentPath(row, "m", t)] = shape;
        out[MomentPath(row, "v", t)] = shape;
      }
    }
    if (row.optimizer != nullptr) out[OptimizerGroup(row) + "/step"] = Shape{};
  }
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
  info.algorithm = f.HasAttribute("/", "algorithm") ? f.GetString("/", "algorithm")
                                                    : kAlgorithmOfOldFiles;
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
  info.bsn_toml = f.Exists("bsn") ? f.GetString("bsn", "toml") : "";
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
  info.trainer_state.assign(reinterpret_cast<const char*>(state.data()), state.size());
  if (f.GetInt("/", "text_checksum") != TextChecksum(Texts(info))) {
    throw std::runtime_error(f.path() + ": the text attributes (task id, BSN, configuration, "
                             "versions) do not match their checksum: the file is damaged");
  }
  return info;
}

std::string Replace(std::string text, const std::string& value) {
  const size_t at = text.find("{}");
  if (at != std::string::npos) text.replace(at, 2, value);
  return text;
}

}  // namespace

void SaveCheckpoint(const std::string& path, algo::Learner& learner,
                    const CheckpointInfo& info_in) {
  const int o = learner.obs_size(), a = learner.action_size();
  CheckpointInfo info = info_in;
  info.algorithm = learner.algorithm();
  info.obs_size = o;
  info.action_size = a;
  info.bsn_toml = learner.StructureToml();
  info.updates = learner.updates();
  if (info.engine_version.empty()) info.engine_version = kEngineVersion;
  if (static_cast<int>(info.action_low.size()) != a ||
      static_cast<int>(info.action_high.size()) != a) {
    throw std::invalid_argument("checkpoint " + path + ": action bounds have " +
                                std::to_string(info.action_low.size()) + " and " +
                                std::to_string(info.action_high.size()) + " entries for " +
                                std::to_string(a) + " actions");
  }
  const std::vector<algo::NetworkRow> rows = learner.Networks();
  for (const auto& row : rows) CheckCoverage(row);
  const std::vector<algo::StateArray> arrays = learner.StateArrays();

  io::AtomicWrite(path, [&](H5File& f) {
    f.SetString("/", "format", kCheckpointFormat);
    f.SetInt("/", "version", kCheckpointVersion);
    f.SetString("/", "algorithm", info.algorithm);
    f.SetString("/", "engine_version", info.engine_version);
    f.SetString("/", "mujoco_version", info.mujoco_version);
    // Of the program writing this file (sessions.toml keeps every session's).
    f.SetString("/", "engine_commit", GitCommit());
    f.SetString("/", "kernels", kernels::IsaName(kernels::ActiveIsa()));
    f.SetString("/", "blas_core", kernels::BlasCoreName());
    f.SetInt("/", "text_checksum", TextChecksum(Texts(info)));

    f.CreateGroup("task");
    f.SetString("task", "id", info.task_id);
    f.SetInt("task", "obs_size", o);
    f.SetInt("task", "action_size", a);
    f.Write("task/action_low", info.action_low, {a});
    f.Write("task/action_high", info.action_high, {a});

    if (!info.bsn_toml.empty()) {
      f.CreateGroup("bsn");
      f.SetString("bsn", "toml", info.bsn_toml);
      SetAttributes(f, "", learner.StructureAttributes());
    }
    f.CreateGroup("config");
    f.SetString("config", "toml", info.config_toml);

    f.CreateGroup("counters");
    f.SetInt("counters", "step", info.step);
    f.SetInt("counters", "episode", info.episode);
    f.SetInt("counters", "updates", info.updates);
    f.SetDouble("counters", "eval_return", info.eval_return);
    // Mostly each env's whole mjData buffer (megabytes, largely zeros): deflated.
    const int64_t state_bytes = static_cast<int64_t>(info.trainer_state.size());
    io::DatasetOptions deflated;
    deflated.chunk_rows = std::clamp<int64_t>(state_bytes, 1, int64_t{1} << 20);
    deflated.deflate = 1;
    f.Write("trainer/state", std::vector<uint8_t>(info.trainer_state.begin(),
                                                  info.trainer_state.end()),
            {state_bytes}, deflated);

    for (const auto& row : rows) {
      WriteTensors(f, row.name, row.tensors, row.params);
      SetAttributes(f, row.name, row.attributes);
      if (row.target != nullptr) {
        WriteTensors(f, row.target_name, row.tensors, row.target);
        SetAttributes(f, row.target_name, row.target_attributes);
      }
    }
    for (const auto& row : rows) {
      if (row.optimizer == nullptr) continue;
      for (const auto& t : row.tensors) {
        for (const char* moment : {"m", "v"}) {
          const std::vector<float>& flat = moment[0] == 'm' ? row.optimizer->first_moment()
                                                            : row.optimizer->second_moment();
          WriteTensors(f, "", {{MomentPath(row, moment, t), t.shape, t.pieces}}, flat.data());
        }
      }
      f.Write(OptimizerGroup(row) + "/step", std::vector<int64_t>{row.optimizer->step_count()},
              {});
    }
    for (const auto& st : arrays) {
      const Shape shape(st.shape.begin(), st.shape.end());
      const size_t n = static_cast<size_t>(H5File::Count(shape));
      if (st.f64 != nullptr) f.Write(st.path, std::vector<double>(st.f64, st.f64 + n), shape);
      else if (st.f32 != nullptr) f.Write(st.path, std::vector<float>(st.f32, st.f32 + n), shape);
      else if (st.i64 != nullptr) f.Write(st.path, std::vector<int64_t>(st.i64, st.i64 + n), shape);
      else throw std::logic_error("checkpoint: state array " + st.path + " has no data");
    }
    SetAttributes(f, "", learner.Attributes());
  });
}

CheckpointInfo ReadCheckpointInfo(const std::string& path) {
  const H5File f = H5File::Open(path);
  return ReadInfo(f);
}

void LoadCheckpoint(const std::string& path, algo::Learner& learner, CheckpointInfo* info_out,
                    const std::string& expected_task) {
  const H5File f = H5File::Open(path);
  CheckpointInfo info = ReadInfo(f);
  const int o = learner.obs_size(), a = learner.action_size();
  if (info.algorithm != learner.algorithm()) {
    throw std::runtime_error(path + " holds a learner of algorithm '" + info.algorithm +
                             "'; this one is '" + learner.algorithm() + "' (set algo = \"" +
                             info.algorithm + "\" to load it)");
  }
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
  const std::string structure = learner.StructureToml();
  if (info.bsn_toml != structure) {
    throw std::runtime_error(path + " was written for another BSN (its /bsn toml differs from "
                             "this learner's); file's BSN:\n" + info.bsn_toml);
  }
  for (const auto& id : learner.Identities()) {
    const std::string& want = std::get<std::string>(id.attribute.value);
    const std::string got = f.HasAttribute(id.attribute.group, id.attribute.name)
                                ? f.GetString(id.attribute.group, id.attribute.name)
                                : id.absent;
    if (got != want) {
      throw std::runtime_error(path + " holds a '" + got + "' learner (/" + id.attribute.group +
                               "@" + id.attribute.name + "); this run is configured for '" +
                               want + "' (" + Replace(id.hint, got) + ")");
    }
  }

  const std::vector<algo::NetworkRow> rows = learner.Networks();
  const std::vector<algo::StateArray> arrays = learner.StateArrays();
  const auto expected =
      ExpectedDatasets(rows, arrays, a, static_cast<int64_t>(info.trainer_state.size()));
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
  struct Loaded {
    std::vector<float> params, target, m, v;
    int64_t step = 0;
  };
  std::vector<Loaded> loaded(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    const algo::NetworkRow& row = rows[i];
    Loaded& l = loaded[i];
    l.params.assign(static_cast<size_t>(row.size), 0.0f);
    ReadTensors(f, row.name, row.tensors, l.params.data());
    if (row.target != nullptr) {
      l.target.assign(static_cast<size_t>(row.size), 0.0f);
      ReadTensors(f, row.target_name, row.tensors, l.target.data());
    }
    if (row.optimizer == nullptr) continue;
    l.m.assign(row.optimizer->first_moment().size(), 0.0f);
    l.v.assign(row.optimizer->second_moment().size(), 0.0f);
    for (const auto& t : row.tensors) {
      ReadTensors(f, "", {{MomentPath(row, "m", t), t.shape, t.pieces}}, l.m.data());
      ReadTensors(f, "", {{MomentPath(row, "v", t), t.shape, t.pieces}}, l.v.data());
    }
    for (float x : l.v) {
      if (!(x >= 0.0f)) {
        throw std::runtime_error(path + ": an Adam second moment is negative or NaN (damaged?)");
      }
    }
    l.step = f.Read<int64_t>(OptimizerGroup(row) + "/step", {})[0];
    if (l.step < 0) {
      throw std::runtime_error(path + ": negative /" + OptimizerGroup(row) + "/step");
    }
  }

  // The learner's other state, as doubles for its checks (every float and counter fits).
  std::vector<std::vector<double>> states(arrays.size());
  for (size_t i = 0; i < arrays.size(); ++i) {
    const algo::StateArray& st = arrays[i];
    if (st.f64 == nullptr && st.f32 == nullptr && st.i64 == nullptr) continue;
    const Shape shape(st.shape.begin(), st.shape.end());
    if (st.f64 != nullptr) {
      states[i] = f.Read<double>(st.path, shape);
    } else if (st.f32 != nullptr) {
      const std::vector<float> v = f.Read<float>(st.path, shape);
      states[i].assign(v.begin(), v.end());
    } else {
      const std::vector<int64_t> v = f.Read<int64_t>(st.path, shape);
      states[i].assign(v.begin(), v.end());
    }
    if (st.check) {
      if (const std::string bad = st.check(states[i]); !bad.empty()) {
        throw std::runtime_error(path + ": /" + st.path + " " + bad + " (damaged file?)");
      }
    }
  }

  // Commit.
  for (size_t i = 0; i < arrays.size(); ++i) {
    const algo::StateArray& st = arrays[i];
    const std::vector<double>& v = states[i];
    if (st.f64 != nullptr) std::copy(v.begin(), v.end(), st.f64);
    if (st.f32 != nullptr) {
      for (size_t k = 0; k < v.size(); ++k) st.f32[k] = static_cast<float>(v[k]);
    }
    if (st.i64 != nullptr) {
      for (size_t k = 0; k < v.size(); ++k) st.i64[k] = static_cast<int64_t>(v[k]);
    }
  }
  // The rows again, for pointers taken now: taking them is what tells the learner's caches
  // (the actor's batch-1 column copies, kernels::ParamArena::generation) that the values change.
  const std::vector<algo::NetworkRow> targets = learner.Networks();
  for (size_t i = 0; i < rows.size(); ++i) {
    const algo::NetworkRow& row = targets[i];
    Loaded& l = loaded[i];
    std::copy(l.params.begin(), l.params.end(), row.params);
    if (row.target != nullptr) std::copy(l.target.begin(), l.target.end(), row.target);
    if (row.optimizer != nullptr) {
      row.optimizer->first_moment() = std::move(l.m);
      row.optimizer->second_moment() = std::move(l.v);
      row.optimizer->set_step_count(l.step);
    }
  }
  learner.set_updates(info.updates);
  if (info_out != nullptr) *info_out = std::move(info);
}

}  // namespace bsac::engine
