#include "engine/trainer_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace bsac::engine {
namespace {

TrainerState Sample() {
  TrainerState s;
  s.step = 3000;
  s.episodes = 17;
  s.updates = 2000;
  s.evals = 3;
  s.wall_seconds = 12.5;
  s.cpu_seconds = 11.75;
  s.last_train_return = 310.25;
  s.last_eval_return = 402.5;
  s.metrics = {0.5, -1.25};
  s.obs = {1.0f, 2.0f, 3.0f};
  s.snapshots = {std::string("env\0zero", 8), "env one"};
  return s;
}

// Bytes laid out by hand, as an engine of version 3 wrote them (no CPU seconds).
std::string Version3(const TrainerState& s) {
  std::string out;
  auto put = [&out](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
  auto scalar = [&put](auto v) { put(&v, sizeof v); };
  scalar(uint32_t{3});
  scalar(s.step);
  scalar(s.episodes);
  scalar(s.updates);
  scalar(s.evals);
  scalar(s.wall_seconds);
  scalar(s.last_train_return);
  scalar(s.last_eval_return);
  scalar(static_cast<uint64_t>(s.metrics.size()));
  put(s.metrics.data(), s.metrics.size() * sizeof(double));
  scalar(static_cast<uint64_t>(s.obs.size()));
  put(s.obs.data(), s.obs.size() * sizeof(float));
  scalar(static_cast<uint64_t>(s.snapshots.size()));
  for (const auto& snap : s.snapshots) {
    scalar(static_cast<uint64_t>(snap.size()));
    out += snap;
  }
  return out;
}

void ExpectSameButCpu(const TrainerState& a, const TrainerState& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.episodes, b.episodes);
  EXPECT_EQ(a.updates, b.updates);
  EXPECT_EQ(a.evals, b.evals);
  EXPECT_EQ(a.wall_seconds, b.wall_seconds);
  EXPECT_EQ(a.last_train_return, b.last_train_return);
  EXPECT_EQ(a.last_eval_return, b.last_eval_return);
  EXPECT_EQ(a.metrics, b.metrics);
  EXPECT_EQ(a.obs, b.obs);
  EXPECT_EQ(a.snapshots, b.snapshots);
}

TEST(TrainerState, RoundTripsWithItsCpuSeconds) {
  const TrainerState s = Sample();
  const std::string bytes = EncodeTrainerState(s);
  const TrainerState back = DecodeTrainerState(bytes, {"a", "b"}, "test");
  ExpectSameButCpu(back, s);
  EXPECT_EQ(back.cpu_seconds, 11.75);
  // The layout of docs/checkpoint-format.md: version 3's fields under version 4, then the CPU
  // seconds.
  std::string want = Version3(s);
  const uint32_t version = 4;
  std::memcpy(want.data(), &version, sizeof version);
  want.append(reinterpret_cast<const char*>(&s.cpu_seconds), sizeof s.cpu_seconds);
  EXPECT_EQ(bytes, want);
}

// A checkpoint of an engine before the CPU count reads as before, its CPU seconds unknown.
TEST(TrainerState, Version3ReadsWithUnknownCpuSeconds) {
  const TrainerState s = Sample();
  const TrainerState back = DecodeTrainerState(Version3(s), {"a", "b"}, "old.h5");
  ExpectSameButCpu(back, s);
  EXPECT_TRUE(std::isnan(back.cpu_seconds));
}

TEST(TrainerState, TruncatedOrNewerStatesAreRefused) {
  const std::string bytes = EncodeTrainerState(Sample());
  try {
    DecodeTrainerState(bytes.substr(0, bytes.size() - 4), {"a", "b"}, "cut.h5");
    FAIL() << "a truncated state was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.h5: the trainer state is truncated"),
              std::string::npos)
        << e.what();
  }
  std::string newer = bytes;
  const uint32_t version = kTrainerStateVersion + 1;
  std::memcpy(newer.data(), &version, sizeof version);
  EXPECT_THROW(DecodeTrainerState(newer, {"a", "b"}, "new.h5"), std::runtime_error);
}

}  // namespace
}  // namespace bsac::engine
