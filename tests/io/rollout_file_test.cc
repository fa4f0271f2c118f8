#include "io/rollout_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "io/h5_file.h"
#include "tests/support/process.h"

namespace bsac::io {
namespace {

namespace fs = std::filesystem;

RolloutHeader Header() {
  RolloutHeader h;
  h.env = "Hopper-v2";
  h.seed = 42;
  h.frame_skip = 4;
  h.nq = 6;
  h.nv = 6;
  h.obs_size = 11;
  h.action_size = 3;
  return h;
}

// Writes T rows in appends of `block`, values derived from the row index.
Rollout Write(const std::string& path, int64_t steps, int64_t block) {
  const RolloutHeader h = Header();
  Rollout want;
  want.header = h;
  want.steps = steps;
  RolloutWriter w(path, h);
  for (int64_t t0 = 0; t0 < steps; t0 += block) {
    const int64_t rows = std::min(block, steps - t0);
    std::vector<double> qpos(rows * h.nq), qvel(rows * h.nv), reward(rows);
    std::vector<float> obs(rows * h.obs_size), action(rows * h.action_size), next(rows * h.obs_size);
    std::vector<uint8_t> term(rows), trunc(rows);
    std::vector<int64_t> ep(rows);
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t t = t0 + r;
      for (int j = 0; j < h.nq; ++j) qpos[r * h.nq + j] = t + 0.1 * j;
      for (int j = 0; j < h.nv; ++j) qvel[r * h.nv + j] = -t - 0.1 * j;
      for (int j = 0; j < h.obs_size; ++j) obs[r * h.obs_size + j] = t * 0.5f + j;
      for (int j = 0; j < h.obs_size; ++j) next[r * h.obs_size + j] = t * 0.5f + j + 0.5f;
      for (int j = 0; j < h.action_size; ++j) action[r * h.action_size + j] = 0.01f * j - 0.002f * t;
      reward[r] = 1.0 / (1 + t);
      term[r] = t % 50 == 49;
      trunc[r] = t % 77 == 76 && !term[r];
      ep[r] = t % 50;
    }
    w.Append(rows, {qpos.data(), qvel.data(), obs.data(), action.data(), reward.data(),
                    term.data(), trunc.data(), next.data(), ep.data()});
    want.qpos.insert(want.qpos.end(), qpos.begin(), qpos.end());
    want.qvel.insert(want.qvel.end(), qvel.begin(), qvel.end());
    want.obs.insert(want.obs.end(), obs.begin(), obs.end());
    want.action.insert(want.action.end(), action.begin(), action.end());
    want.reward.insert(want.reward.end(), reward.begin(), reward.end());
    want.terminated.insert(want.terminated.end(), term.begin(), term.end());
    want.truncated.insert(want.truncated.end(), trunc.begin(), trunc.end());
    want.next_obs.insert(want.next_obs.end(), next.begin(), next.end());
    want.episode_step.insert(want.episode_step.end(), ep.begin(), ep.end());
  }
  w.Close();
  return want;
}

std::string TempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("bsac_rollout_" + std::to_string(getpid()) + "_" + name))
      .string();
}

TEST(RolloutFile, WrittenInBlocksAndReadBack) {
  const std::string path = TempPath("a.h5");
  const Rollout want = Write(path, 2500, 333);
  const Rollout got = ReadRollout(path);
  EXPECT_EQ(got.steps, 2500);
  EXPECT_EQ(got.header.env, "Hopper-v2");
  EXPECT_EQ(got.header.seed, 42u);
  EXPECT_EQ(got.header.frame_skip, 4);
  EXPECT_EQ(got.header.nq, 6);
  EXPECT_EQ(got.header.obs_size, 11);
  EXPECT_EQ(got.qpos, want.qpos);
  EXPECT_EQ(got.qvel, want.qvel);
  EXPECT_EQ(got.obs, want.obs);
  EXPECT_EQ(got.action, want.action);
  EXPECT_EQ(got.reward, want.reward);
  EXPECT_EQ(got.terminated, want.terminated);
  EXPECT_EQ(got.truncated, want.truncated);
  EXPECT_EQ(got.next_obs, want.next_obs);
  EXPECT_EQ(got.episode_step, want.episode_step);
  // Issue 3's attributes and dtypes.
  const H5File f = H5File::Open(path);
  EXPECT_EQ(f.GetString("/", "format"), "bsac-rollout");
  EXPECT_EQ(f.GetInt("/", "version"), 1);
  EXPECT_EQ(f.DatasetType("qpos"), DType::kFloat64);
  EXPECT_EQ(f.DatasetType("reward"), DType::kFloat64);
  EXPECT_EQ(f.DatasetType("obs"), DType::kFloat32);
  EXPECT_EQ(f.DatasetType("terminated"), DType::kUint8);
  fs::remove(path);
}

TEST(RolloutFile, UnfinishedWriterLeavesNoFile) {
  const std::string path = TempPath("b.h5");
  {
    RolloutWriter w(path, Header());
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_THROW(ReadRollout(path), H5Error);
}

TEST(RolloutFile, ReadableByH5py) {
  const char* python = "/usr/bin/python3";
  if (access(python, X_OK) != 0 ||
      bsac::testing::RunProcess({python, "-c", "import h5py"}).exit_code != 0) {
    GTEST_SKIP() << "needs /usr/bin/python3 with h5py (apt-get install python3-h5py)";
  }
  const std::string path = TempPath("c.h5");
  Write(path, 100, 64);
  const auto r = bsac::testing::RunProcess(
      {python, "-c",
       "import sys, h5py\n"
       "f = h5py.File(sys.argv[1], 'r')\n"
       "# strings are fixed-length UTF-8: h5py gives bytes\n"
       "print(f.attrs['format'].decode(), f.attrs['version'], f.attrs['env'].decode(),"
       " f.attrs['seed'],"
       " f.attrs['frame_skip'], f['qpos'].shape, f['next_obs'].dtype, f['episode_step'][:3].tolist())\n",
       path});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "bsac-rollout 1 Hopper-v2 42 4 (100, 6) float32 [0, 1, 2]\n");
  fs::remove(path);
}

}  // namespace
}  // namespace bsac::io
