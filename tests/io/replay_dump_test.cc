#include "io/replay_dump.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "io/h5_file.h"

namespace bsac::io {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("bsac_replay_" + std::to_string(getpid()) + "_" + name))
      .string();
}

ReplayDumpHeader Header() {
  ReplayDumpHeader h;
  h.obs_size = 5;
  h.action_size = 2;
  h.num_envs = 2;
  h.capacity = 3000;  // more than one chunk of rows
  h.final_capacity = 10;
  h.added = 2500;
  h.final_added = 14;
  return h;
}

// Writes every column in blocks of `block` rows, values derived from (column, row, col).
void WriteDump(const std::string& path, const ReplayDumpHeader& h, int64_t block) {
  ReplayDumpWriter w(path, h);
  for (int64_t first = 0; first < h.size(); first += block) {
    const int64_t rows = std::min(block, h.size() - first);
    std::vector<float> obs(rows * h.obs_size), act(rows * h.action_size), rew(rows);
    std::vector<uint8_t> term(rows), trunc(rows);
    std::vector<int64_t> index(rows);
    for (int64_t r = 0; r < rows; ++r) {
      for (int j = 0; j < h.obs_size; ++j) obs[r * h.obs_size + j] = (first + r) * 10.0f + j;
      for (int j = 0; j < h.action_size; ++j) act[r * h.action_size + j] = -(first + r) - 0.5f * j;
      rew[r] = 0.25f * (first + r);
      term[r] = (first + r) % 7 == 0;
      trunc[r] = (first + r) % 11 == 0;
      index[r] = term[r] || trunc[r] ? (first + r) % 14 : -1;
    }
    w.Write(ReplayColumn::kObs, first, rows, obs.data());
    w.Write(ReplayColumn::kAction, first, rows, act.data());
    w.Write(ReplayColumn::kReward, first, rows, rew.data());
    w.Write(ReplayColumn::kTerminated, first, rows, term.data());
    w.Write(ReplayColumn::kTruncated, first, rows, trunc.data());
    w.Write(ReplayColumn::kFinalIndex, first, rows, index.data());
  }
  std::vector<float> final_obs(h.final_rows() * h.obs_size, 3.0f), head(h.num_envs * h.obs_size, 4.0f);
  std::vector<int64_t> owner(h.final_rows(), 5);
  w.Write(ReplayColumn::kFinalObs, 0, h.final_rows(), final_obs.data());
  w.Write(ReplayColumn::kFinalOwner, 0, h.final_rows(), owner.data());
  w.Write(ReplayColumn::kHeadNextObs, 0, h.num_envs, head.data());
  w.Commit();
}

TEST(ReplayDump, BlockWritesReadBackInAnyBlocks) {
  const std::string path = TempPath("a.h5");
  const ReplayDumpHeader h = Header();
  WriteDump(path, h, 700);  // blocks not aligned with the chunks
  const ReplayDumpReader reader(path);
  EXPECT_EQ(reader.header().added, h.added);
  EXPECT_EQ(reader.header().size(), 2500);
  EXPECT_EQ(reader.header().final_rows(), 10);
  std::vector<float> obs(3 * h.obs_size);
  reader.Read(ReplayColumn::kObs, 1998, 3, obs.data());
  for (int64_t r = 0; r < 3; ++r) {
    for (int j = 0; j < h.obs_size; ++j) EXPECT_EQ(obs[r * h.obs_size + j], (1998 + r) * 10.0f + j);
  }
  std::vector<uint8_t> term(h.size());
  reader.Read(ReplayColumn::kTerminated, 0, h.size(), term.data());
  for (int64_t r = 0; r < h.size(); ++r) ASSERT_EQ(term[r], r % 7 == 0);
  // Self-describing for other readers.
  const H5File f = H5File::Open(path);
  EXPECT_EQ(f.GetString("/", "format"), "bsac-replay");
  EXPECT_EQ(f.GetInt("/", "position"), 2500 % 3000);
  EXPECT_EQ(f.DatasetShape("action"), (Shape{2500, 2}));
  fs::remove(path);
}

TEST(ReplayDump, IncompleteWriterLeavesNoFile) {
  const std::string path = TempPath("b.h5");
  {
    ReplayDumpWriter w(path, Header());
    std::vector<float> obs(10 * 5);
    w.Write(ReplayColumn::kObs, 0, 10, obs.data());
    EXPECT_THROW(w.Commit(), H5Error);  // most rows missing
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(TemporaryPath(path)));
}

TEST(ReplayDump, RejectsOtherFilesAndVersions) {
  const std::string path = TempPath("c.h5");
  WriteDump(path, Header(), 1024);
  {
    H5File f = H5File::Open(path, true);
    f.SetInt("/", "version", 9);
  }
  EXPECT_THROW({ ReplayDumpReader r(path); }, H5Error);
  {
    H5File f = H5File::Open(path, true);
    f.SetInt("/", "version", 1);
    f.SetInt("/", "obs_size", 6);  // header no longer matches the datasets
  }
  try {
    ReplayDumpReader r(path);
    ADD_FAILURE() << "no error";
  } catch (const H5Error& e) {
    EXPECT_NE(std::string(e.what()).find("/obs"), std::string::npos) << e.what();
  }
  {
    H5File f = H5File::Create(path);
    f.SetString("/", "format", "bsac-checkpoint");
  }
  EXPECT_THROW({ ReplayDumpReader r(path); }, H5Error);
  fs::remove(path);
}

}  // namespace
}  // namespace bsac::io
