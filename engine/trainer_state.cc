#include "engine/trainer_state.h"

#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace bsac::engine {
namespace {

// The fields of version 3, in file order; version 4 appends cpu_seconds.
template <typename State, typename F>
void FieldsV3(State& s, F&& f) {
  f(s.step);
  f(s.episodes);
  f(s.updates);
  f(s.evals);
  f(s.wall_seconds);
  f(s.last_train_return);
  f(s.last_eval_return);
  f(s.metrics);
  f(s.obs);
  f(s.snapshots);
}

template <typename State, typename F>
void Fields(State& s, F&& f) {
  FieldsV3(s, f);
  f(s.cpu_seconds);
}

class Writer {
 public:
  template <typename T>
  void operator()(const T& v) {
    if constexpr (std::is_arithmetic_v<T>) {
      out_.append(reinterpret_cast<const char*>(&v), sizeof v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      (*this)(static_cast<uint64_t>(v.size()));
      out_ += v;
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      (*this)(static_cast<uint64_t>(v.size()));
      for (const auto& s : v) (*this)(s);
    } else {
      (*this)(static_cast<uint64_t>(v.size()));
      out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]));
    }
  }
  const std::string& str() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& in, std::string source) : in_(in), source_(std::move(source)) {}
  template <typename T>
  void operator()(T& v) {
    if constexpr (std::is_arithmetic_v<T>) {
      Need(sizeof v);
      std::memcpy(&v, in_.data() + pos_, sizeof v);
      pos_ += sizeof v;
    } else if constexpr (std::is_same_v<T, std::string>) {
      const uint64_t n = Count(1);
      v = in_.substr(pos_, n);
      pos_ += n;
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      v.assign(Count(sizeof(uint64_t)), std::string());
      for (auto& s : v) (*this)(s);
    } else {
      using E = typename T::value_type;
      const uint64_t n = Count(sizeof(E));
      v.resize(n);
      std::memcpy(v.data(), in_.data() + pos_, n * sizeof(E));
      pos_ += n * sizeof(E);
    }
  }
  template <typename T>
  T Get() {
    T v{};
    (*this)(v);
    return v;
  }
  bool done() const { return pos_ == in_.size(); }

 private:
  // A count of elements of `size` bytes each that must fit in what is left.
  uint64_t Count(uint64_t size) {
    uint64_t n = 0;
    (*this)(n);
    if (size > 0 && n > (in_.size() - pos_) / size) Truncated();
    return n;
  }
  void Need(uint64_t n) const {
    if (pos_ + n > in_.size()) Truncated();
  }
  [[noreturn]] void Truncated() const {
    throw std::runtime_error(source_ + ": the trainer state is truncated");
  }
  const std::string& in_;
  std::string source_;
  size_t pos_ = 0;
};

// Versions 1 and 2 held BSAC's statistics by name: critic, actor and alpha losses, mean Q, the
// temperatures, the node entropies (and since 2, after the snapshots, the value loss).
void ReadLegacy(Reader& r, uint32_t version, const std::vector<std::string>& columns,
                TrainerState& s, const std::string& source) {
  r(s.step);
  r(s.episodes);
  r(s.updates);
  r(s.evals);
  r(s.wall_seconds);
  r(s.last_train_return);
  r(s.last_eval_return);
  const double critic = r.Get<double>(), actor = r.Get<double>(), alpha_loss = r.Get<double>(),
               mean_q = r.Get<double>();
  const auto alpha = r.Get<std::vector<double>>();
  const auto entropy = r.Get<std::vector<double>>();
  r(s.obs);
  s.snapshots.assign(static_cast<size_t>(r.Get<int32_t>()), std::string());
  for (auto& snap : s.snapshots) r(snap);
  const double value_loss = version >= 2 ? r.Get<double>() : 0.0;
  size_t next_alpha = 0, next_entropy = 0;
  for (const auto& c : columns) {
    double v = 0;
    if (c == "critic_loss") v = critic;
    else if (c == "actor_loss") v = actor;
    else if (c == "alpha_loss") v = alpha_loss;
    else if (c == "mean_q") v = mean_q;
    else if (c == "value_loss") v = value_loss;
    else if (c.rfind("alpha", 0) == 0 && next_alpha < alpha.size()) v = alpha[next_alpha++];
    else if (c.rfind("entropy_", 0) == 0 && next_entropy < entropy.size()) v = entropy[next_entropy++];
    else throw std::runtime_error(source + ": a trainer state of version " +
                                  std::to_string(version) + " has no metric '" + c + "'");
    s.metrics.push_back(v);
  }
}

}  // namespace

std::string EncodeTrainerState(const TrainerState& state) {
  Writer w;
  w(kTrainerStateVersion);
  Fields(state, w);
  return w.str();
}

TrainerState DecodeTrainerState(const std::string& bytes, const std::vector<std::string>& columns,
                                const std::string& source) {
  Reader r(bytes, source);
  const uint32_t version = r.Get<uint32_t>();
  TrainerState s;
  if (version == 1 || version == 2) {
    ReadLegacy(r, version, columns, s, source);
    s.cpu_seconds = std::numeric_limits<double>::quiet_NaN();
  } else if (version == 3) {
    FieldsV3(s, r);
    s.cpu_seconds = std::numeric_limits<double>::quiet_NaN();
  } else if (version == kTrainerStateVersion) {
    Fields(s, r);
  } else {
    throw std::runtime_error(source + ": trainer state of version " + std::to_string(version) +
                             ", this engine reads 1 to " + std::to_string(kTrainerStateVersion) +
                             " (a newer engine wrote it?)");
  }
  if (!r.done()) throw std::runtime_error(source + ": trailing bytes in the trainer state");
  if (s.metrics.size() != columns.size()) {
    throw std::runtime_error(source + ": the trainer state has " +
                             std::to_string(s.metrics.size()) + " metrics for " +
                             std::to_string(columns.size()) + " columns of this learner");
  }
  return s;
}

}  // namespace bsac::engine
