#include "engine/metrics.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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
            "alpha,entropy_hip,entropy_knee,updates_per_s,env_steps_per_s");
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "train,120,0.000,0,55.5,0,0,0,0,1.5,0.2,0.5,-0.25,0,0");
}

TEST(MetricsFile, ForeignFileIsRejected) {
  const std::string path = ::testing::TempDir() + "/not_metrics.csv";
  std::ofstream(path) << "a,b,c\n1,2,3\n";
  Curve eval, train;
  EXPECT_THROW(ReadMetrics(path, &eval, &train), std::runtime_error);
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
