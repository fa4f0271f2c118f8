#include "engine/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include "engine/progress.h"

namespace bsac::engine {
namespace {

TEST(MetricsFile, RowsAreOnDiskAsSoonAsWritten) {
  const std::string path = ::testing::TempDir() + "/metrics_test.csv";
  std::filesystem::remove(path);
  MetricsFile file(path, {"critic_loss", "alpha", "entropy_hip", "entropy_knee"});
  MetricsRow row;
  row.kind = "train";
  row.step = 120;
  row.value = 55.5;
  row.learner = {1.5, 0.2, 0.5, -0.25};
  row.cpu_seconds = 1.25;
  file.Write(row);
  row.kind = "eval";
  row.step = 5000;
  row.value = 321.0;
  file.Write(row);
  // Read back while the writer is still open: nothing waits in a buffer.
  Curve eval, train;
  ReadMetrics(path, &eval, &train);
  ASSERT_EQ(train.step.size(), 1u);
  ASSERT_EQ(eval.step.size(), 1u);
  EXPECT_EQ(train.step[0], 120);
  EXPECT_EQ(train.value[0], 55.5);
  EXPECT_EQ(eval.value[0], 321.0);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max,critic_loss,"
            "alpha,entropy_hip,entropy_knee,updates_per_s,env_steps_per_s,cpu_seconds");
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "train,120,0.000,0,55.5,0,0,0,0,1.5,0.2,0.5,-0.25,0,0,1.250");
  const std::vector<MetricRow> rows = ReadMetricRows(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].cpu, 1.25);
}

// A run begun by an engine before cpu_seconds keeps its columns when a newer one resumes it, and
// so does a new file of a run whose CPU time is unknown. In a file with the column, a row short
// of it and a last line without its newline were cut by a crash.
TEST(MetricsFile, CpuSecondsOnlyWhereTheHeaderHasThem) {
  const std::string old_path = ::testing::TempDir() + "/metrics_old_header.csv";
  const std::string old_header =
      "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max,critic_loss,"
      "updates_per_s,env_steps_per_s";
  std::ofstream(old_path) << old_header << "\ntrain,100,1.5,1,10,50,0,0,0,0.5,2,3\n";
  {
    MetricsFile file(old_path, {"critic_loss"});
    MetricsRow row;
    row.kind = "eval";
    row.step = 200;
    row.cpu_seconds = 9.0;
    file.Write(row);
  }
  std::ifstream in(old_path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, old_header);
  std::getline(in, line);
  std::getline(in, line);
  EXPECT_EQ(line, "eval,200,0.000,0,0,0,0,0,0,0,0,0");
  const std::vector<MetricRow> old_rows = ReadMetricRows(old_path);
  ASSERT_EQ(old_rows.size(), 2u);
  for (const MetricRow& r : old_rows) EXPECT_TRUE(std::isnan(r.cpu)) << r.step;

  const std::string unknown = ::testing::TempDir() + "/metrics_cpu_unknown.csv";
  std::filesystem::remove(unknown);
  {
    MetricsFile file(unknown, {"critic_loss"}, false);
  }
  std::ifstream unknown_in(unknown);
  std::getline(unknown_in, line);
  EXPECT_EQ(line, old_header);

  const std::string torn = ::testing::TempDir() + "/metrics_torn.csv";
  std::ofstream(torn) << old_header << ",cpu_seconds\n"
                      << "train,100,1.5,1,10,50,0,0,0,0.5,2,3,1.25\n"
                      << "train,200,2.5,2,11,50,0,0,0,0.5,2,3\n"
                      << "eval,300,3.5,2,12,50,0,0,0,0.5,2,3,nan\n"
                      << "train,400,4.5,3,13,50,0,0,0,0.5,2,3,51";  // 5123.456 cut short
  const std::vector<MetricRow> rows = ReadMetricRows(torn);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].cpu, 1.25);
  EXPECT_EQ(rows[1].value, 12);
  EXPECT_TRUE(std::isnan(rows[1].cpu));
}

TEST(MetricsFile, ForeignFileIsRejected) {
  const std::string path = ::testing::TempDir() + "/not_metrics.csv";
  std::ofstream(path) << "a,b,c\n1,2,3\n";
  Curve eval, train;
  EXPECT_THROW(ReadMetrics(path, &eval, &train), std::runtime_error);
}

// A file from a binary before resumes truncated metrics.csv: a session wrote past its last
// checkpoint (step 50), was killed, and the resumed one wrote again from step 100. Rows sharing
// a step (two envs' episodes and an evaluation) are all kept; the old session's are not.
TEST(MetricsFile, ReadingKeepsTheResumedSessionsRowsOnly) {
  const std::string path = ::testing::TempDir() + "/metrics_resumed.csv";
  std::ofstream(path) << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n"
                         "train,50,0.1,1,10,50\n"
                         "train,100,0.2,2,20,50\n"
                         "train,100,0.2,3,21,50\n"
                         "eval,100,0.3,3,99,1000\n"
                         "train,150,0.4,4,30,50\n"
                         "train,190,0.5,5,31,40\n"
                         "train,100,0.6,2,22,50\n"  // the resumed session from here
                         "train,100,0.6,3,23,50\n"
                         "eval,100,0.7,3,98,1000\n"
                         "train,160,0.8,4,33,60\n"
                         "train,17\n";  // cut by a crash
  const std::vector<MetricRow> rows = ReadMetricRows(path);
  const std::vector<std::pair<std::string, double>> expected = {
      {"train", 10}, {"train", 22}, {"train", 23}, {"eval", 98}, {"train", 33}};
  ASSERT_EQ(rows.size(), expected.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].kind, expected[i].first) << i;
    EXPECT_EQ(rows[i].value, expected[i].second) << i;
  }
  Curve eval, train;
  ReadMetrics(path, &eval, &train);
  EXPECT_EQ(train.value, (std::vector<double>{10, 22, 23, 33}));
  EXPECT_EQ(eval.value, (std::vector<double>{98}));
}

// The recent pace: from the first row at or before the window's start to the last. Rows at
// steps 0, 1000, ..., 5000 with wall seconds 0, 10, 20, 30, 60, 80: over the last 2000 steps
// (3000 to 5000) 2000 / 50 = 40 steps/s; a window of 2500 starts at step 2000 (3000 / 60); one
// wider than the rows takes them all (5000 / 80).
TEST(RecentStepRate, StepsPerWallSecondOverTheNewestWindow) {
  std::vector<MetricRow> rows;
  const double wall[] = {0, 10, 20, 30, 60, 80};
  for (int i = 0; i < 6; ++i) rows.push_back({"train", 1000.0 * i, wall[i], 0, 0});
  EXPECT_DOUBLE_EQ(RecentStepRate(rows, 2000), 40.0);
  EXPECT_DOUBLE_EQ(RecentStepRate(rows, 2500), 50.0);
  EXPECT_DOUBLE_EQ(RecentStepRate(rows, 1e9), 62.5);
  // One row, or rows that cover no wall time, give no pace.
  EXPECT_TRUE(std::isnan(RecentStepRate({rows[0]}, 2000)));
  EXPECT_TRUE(std::isnan(RecentStepRate({rows[2], {"eval", 2000, 20, 0, 0}}, 2000)));
}

// A fresh folder of its own under the test temporary directory.
std::filesystem::path FreshFolder(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

constexpr const char* kHeader =
    "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max,"
    "updates_per_s,env_steps_per_s\n";

TEST(TruncateMetricsAfter, DropsLaterRowsAndATornLineLeavingNoTemporary) {
  const auto dir = FreshFolder("truncate_metrics");
  const auto path = dir / "metrics.csv";
  const std::string kept = std::string(kHeader) + "train,100,1,1,5,10,0,0,0,1,1\n" +
                           "eval,200,2,1,6,10,0,6,6,1,1\n";
  std::ofstream(path) << kept << "train,300,3,2,7,10,0,0,0,1,1\n" << "eval,30";
  TruncateMetricsAfter(path.string(), 200);
  EXPECT_EQ(ReadAll(path), kept);
  // A torn last line goes even when its step, cut short, is not after the checkpoint's.
  std::ofstream(path) << kept << "eval,200,2,1,6";
  TruncateMetricsAfter(path.string(), 200);
  EXPECT_EQ(ReadAll(path), kept);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "metrics.csv") << "left behind: " << entry.path();
  }
  EXPECT_EQ(files, 1);
}

TEST(TruncateMetricsAfter, LeavesAFileWithNothingToDropAndAMissingFileAlone) {
  const auto dir = FreshFolder("truncate_metrics_alone");
  const auto path = dir / "metrics.csv";
  const std::string text = std::string(kHeader) + "train,100,1,1,5,10,0,0,0,1,1\n";
  std::ofstream(path) << text;
  struct stat before {}, after {};
  ASSERT_EQ(stat(path.c_str(), &before), 0);
  TruncateMetricsAfter(path.string(), 100);
  ASSERT_EQ(stat(path.c_str(), &after), 0);
  EXPECT_EQ(before.st_ino, after.st_ino);  // not rewritten
  EXPECT_EQ(ReadAll(path), text);
  TruncateMetricsAfter((dir / "absent.csv").string(), 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "absent.csv"));
}

TEST(TruncateMetricsAfter, AFailedRewriteIsAWriteFailureAndKeepsTheFile) {
  const auto dir = FreshFolder("truncate_metrics_fail");
  const auto path = dir / "metrics.csv";
  const std::string text = std::string(kHeader) + "train,100,1,1,5,10,0,0,0,1,1\n" +
                           "train,300,3,2,7,10,0,0,0,1,1\n";
  std::ofstream(path) << text;
  // A folder where the temporary would go: it cannot be opened as a file (root included).
  const std::string temporary = ".metrics.csv.tmp-" + std::to_string(getpid());
  std::filesystem::create_directories(dir / temporary / "occupied");
  try {
    TruncateMetricsAfter(path.string(), 100);
    ADD_FAILURE() << "no WriteFailure";
  } catch (const WriteFailure& e) {
    EXPECT_NE(std::string(e.what()).find("metrics.csv: cannot rewrite it without the rows after "
                                         "step 100"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(ReadAll(path), text);
}

TEST(Progress, LineHasEveryField) {
  ProgressState s{50000, 200000, 250, 240, 812.5, 1003.25, 200};
  const std::string line = Progress::Format(s);
  EXPECT_NE(line.find("step 50000/200000 (25.0%)"), std::string::npos) << line;
  EXPECT_NE(line.find("250 env steps/s"), std::string::npos) << line;
  EXPECT_NE(line.find("240 updates/s"), std::string::npos) << line;
  EXPECT_NE(line.find("train 812.5"), std::string::npos) << line;
  EXPECT_NE(line.find("eval 1003.2"), std::string::npos) << line;
  EXPECT_NE(line.find("elapsed 03:20"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 10:00"), std::string::npos) << line;  // 150000 steps at 250/s
}

}  // namespace
}  // namespace bsac::engine
