// Clean stops and exact resumes, with the real `bsac` binary.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "algo/bsac.h"
#include "engine/checkpoint.h"
#include "engine/checkpoint_keeper.h"
#include "engine/config.h"
#include "engine/metrics.h"
#include "io/h5_file.h"
#include "kernels/isa.h"
#include "tests/support/files.h"
#include "tests/support/process.h"

#include <toml++/toml.h>

extern char** environ;

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::ReadText;
using bsac::testing::RunProcess;

std::vector<std::string> TrainArgs(const fs::path& out, int steps, int batch = 64) {
  return {BsacBinary(), "train", "--env", "Hopper-v2", "--bsn", "hopper-3p", "--hidden", "32",
          "--batch", std::to_string(batch), "--steps", std::to_string(steps), "--random-steps", "500",
          "--eval-every", "1000", "--eval-episodes", "2", "--threads", "2", "--seed", "3",
          "--out", out.string(), "--log-every", "0.2"};
}

fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  return dir;
}

// Every parameter of a run's latest checkpoint, loaded into a learner.
std::vector<float> FinalParameters(const fs::path& run) {
  const auto latest = CheckpointKeeper::Latest((run / "checkpoints").string());
  EXPECT_TRUE(latest.has_value()) << run;
  const CheckpointInfo info = ReadCheckpointInfo(*latest);
  RunConfig config;
  ApplyToml(info.config_toml, "config", config);
  algo::BsacConfig c = algo::SettingsOf<algo::BsacConfig>(config.learner());
  algo::BsacLearner learner(algo::ParseBsnToml(info.bsn_toml, 3, "checkpoint"), 11, {1, 1, 1},
                            c, 1);
  LoadCheckpoint(*latest, learner, nullptr);
  std::vector<float> all;
  for (auto* a : {&learner.actor_params(), &learner.critic_params(), &learner.critic_target_params()}) {
    all.insert(all.end(), a->data(), a->data() + a->size());
  }
  all.insert(all.end(), learner.log_alpha().begin(), learner.log_alpha().end());
  return all;
}

// Whether two runs' latest checkpoints hold the same parameters, bit for bit.
::testing::AssertionResult SameFinalParameters(const fs::path& a_run, const fs::path& b_run) {
  const auto a = FinalParameters(a_run), b = FinalParameters(b_run);
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << a.size() << " against " << b.size() << " parameters";
  }
  if (std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) != 0) {
    return ::testing::AssertionFailure() << b_run << " differs from " << a_run;
  }
  return ::testing::AssertionSuccess();
}

// Raises a finished run's planned steps in its config.toml, so that `bsac resume` has work.
void PlanSteps(const fs::path& run, int from, int to) {
  std::string config = ReadText(run / "config.toml");
  const std::string old = "steps = " + std::to_string(from);
  ASSERT_NE(config.find(old), std::string::npos) << config;
  config.replace(config.find(old), old.size(), "steps = " + std::to_string(to));
  std::ofstream(run / "config.toml") << config;
}

constexpr fs::perms kReadOnly = fs::perms::owner_read | fs::perms::owner_exec |
                                fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec;

// `bsac resume run`, as root without the capabilities that override permission bits.
std::vector<std::string> ResumeHonouringPermissions(const fs::path& run) {
  std::vector<std::string> resume = {BsacBinary(), "resume", run.string()};
  if (geteuid() == 0) {
    resume.insert(resume.begin(),
                  {"/usr/bin/setpriv", "--bounding-set=-dac_override,-dac_read_search"});
  }
  return resume;
}

// The file names in a run's checkpoints folder, sorted.
std::vector<std::string> CheckpointFiles(const fs::path& run) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    names.push_back(e.path().filename());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Starts `argv` with output to `log`; returns its pid.
pid_t Spawn(const std::vector<std::string>& argv, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// "kind,step" of every line of a metrics.csv: equal for two runs when each row was written once.
std::vector<std::string> RowKinds(const fs::path& metrics) {
  std::vector<std::string> out;
  std::istringstream in(ReadText(metrics));
  std::string line;
  while (std::getline(in, line)) out.push_back(line.substr(0, line.find(',', line.find(',') + 1)));
  return out;
}

// Every row's cpu_seconds, in file order after the resumed rows replaced the dropped ones.
std::vector<double> CpuColumn(const fs::path& metrics) {
  std::vector<double> out;
  for (const auto& row : bsac::engine::ReadMetricRows(metrics.string())) out.push_back(row.cpu);
  return out;
}

// The step of the last "step N/M" progress line.
long LastLoggedStep(const std::string& log) {
  const size_t at = log.rfind("step ");
  if (at == std::string::npos) return 0;
  return std::strtol(log.c_str() + at + 5, nullptr, 10);
}

// SIGTERM mid-run: the step finishes, a loadable checkpoint is written, the exit code is 0 and
// the message says how to resume. Resuming then ends with exactly the parameters of the same
// run left alone.
TEST(Resume, SigtermThenResumeEqualsTheUninterruptedRun) {
  const fs::path whole = Fresh("resume_whole"), cut = Fresh("resume_cut");
  const auto r = RunProcess(TrainArgs(whole, 3000));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;

  const fs::path log = fs::path(::testing::TempDir()) / "resume_cut.log";
  const pid_t pid = Spawn(TrainArgs(cut, 3000), log);
  // Wait until it is learning past its first checkpoint (its log lines say which step it is
  // at), then stop it between two checkpoints.
  for (int i = 0; i < 1200 && LastLoggedStep(ReadText(log)) < 1300; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << ReadText(log);
  EXPECT_EQ(WEXITSTATUS(status), 0) << ReadText(log);
  const std::string text = ReadText(log);
  EXPECT_NE(text.find("bsac resume " + cut.string()), std::string::npos) << text;
  const auto latest = CheckpointKeeper::Latest((cut / "checkpoints").string());
  ASSERT_TRUE(latest.has_value());
  const CheckpointInfo stopped = ReadCheckpointInfo(*latest);
  EXPECT_GT(stopped.step, 1000);
  EXPECT_LT(stopped.step, 3000) << "the run ended before the signal; the test proves nothing";

  const auto resumed = RunProcess({BsacBinary(), "resume", cut.string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  EXPECT_NE(resumed.out.find("continues exactly"), std::string::npos) << resumed.out;
  EXPECT_TRUE(SameFinalParameters(whole, cut));
}

// At batch 256 (two shards) each of the two threads steps its own copy of the networks
// (algo/thread_copies.h); a resumed run loads the checkpoint into the learner's own arenas, and
// the second thread's copy must be made from them for the run to continue exactly.
TEST(Resume, TwoThreadsWithACopyEachResumeExactly) {
  const fs::path whole = Fresh("resume_copies_whole"), cut = Fresh("resume_copies_cut");
  ASSERT_EQ(RunProcess(TrainArgs(whole, 2000, 256)).exit_code, 0);
  ASSERT_EQ(RunProcess(TrainArgs(cut, 1000, 256)).exit_code, 0);
  ASSERT_NO_FATAL_FAILURE(PlanSteps(cut, 1000, 2000));
  const auto r = RunProcess({BsacBinary(), "resume", cut.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("continues exactly"), std::string::npos) << r.out;
  EXPECT_TRUE(SameFinalParameters(whole, cut));
}

// `bsac resume --steps N` gives a finished run a larger budget: it becomes the run's plan in
// config.toml and sessions.toml, and the run ends as one trained for N steps from the start
// (parameters bit for bit, every metrics row once). A budget below the latest checkpoint is
// refused and changes nothing.
TEST(Resume, StepsExtendAFinishedRunIntoTheLongerRun) {
  const fs::path whole = Fresh("resume_extend_whole"), run = Fresh("resume_extend");
  ASSERT_EQ(RunProcess(TrainArgs(whole, 2000)).exit_code, 0);
  ASSERT_EQ(RunProcess(TrainArgs(run, 1000)).exit_code, 0);
  const auto r = RunProcess({BsacBinary(), "resume", run.string(), "--steps", "2000"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("at step 1000 of 2000 (planned 1000 until now)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("continues exactly"), std::string::npos) << r.out;
  EXPECT_TRUE(SameFinalParameters(whole, run));
  EXPECT_EQ(RowKinds(run / "metrics.csv"), RowKinds(whole / "metrics.csv"));
  RunConfig planned;
  ApplyToml(ReadText(run / "config.toml"), "config.toml", planned);
  EXPECT_EQ(planned.steps, 2000);
  EXPECT_EQ(planned.threads, 2);  // only the budget changed
  const toml::table sessions = toml::parse_file((run / "sessions.toml").string());
  const toml::array* all = sessions["session"].as_array();
  ASSERT_TRUE(all != nullptr && all->size() == 2u);
  EXPECT_EQ((*all->get(1)->as_table())["steps"].value_or(int64_t{0}), 2000);

  const std::string config = ReadText(run / "config.toml");
  const auto shorter = RunProcess({BsacBinary(), "resume", run.string(), "--steps", "1500"});
  EXPECT_EQ(shorter.exit_code, 2) << shorter.out;
  EXPECT_NE(shorter.err.find("is at step 2000"), std::string::npos) << shorter.err;
  EXPECT_EQ(ReadText(run / "config.toml"), config);
  EXPECT_TRUE(SameFinalParameters(whole, run));
}

// Several envs step together, so a run ends at the first multiple of envs at or past its budget
// (1002 for 1001 steps of 2 envs); resuming it finds it done rather than past its budget.
TEST(Resume, ARunOfSeveralEnvsEndedPastItsBudgetIsDone) {
  const fs::path run = Fresh("resume_envs_past");
  std::vector<std::string> train = TrainArgs(run, 1001);
  train.insert(train.end(), {"--envs", "2"});
  ASSERT_EQ(RunProcess(train).exit_code, 0);
  const auto r = RunProcess({BsacBinary(), "resume", run.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bsac: done, 1002 env steps"), std::string::npos) << r.out;
}

// A run killed (SIGKILL, power loss) after writing the replay dump of step 2000 but before its
// checkpoint: the dump of its newest checkpoint (1000) is still there, so the resumed run equals
// the uninterrupted one, and the dump of the checkpoint that never landed is removed.
TEST(Resume, KilledBetweenDumpAndCheckpointResumesExactly) {
  const fs::path whole = Fresh("resume_kill_whole"), killed = Fresh("resume_kill");
  ASSERT_EQ(RunProcess(TrainArgs(whole, 2000)).exit_code, 0);
  EXPECT_FALSE(fs::exists(whole / "checkpoints" / "replay-1000.h5"));  // removed after 2000's
  ASSERT_EQ(RunProcess(TrainArgs(killed, 1000)).exit_code, 0);
  fs::copy_file(whole / "checkpoints" / "replay-2000.h5", killed / "checkpoints" / "replay-2000.h5");
  ASSERT_NO_FATAL_FAILURE(PlanSteps(killed, 1000, 2000));
  // And the temporary of a writer killed while rewriting metrics.csv (a process that has ended).
  const pid_t ended = fork();
  if (ended == 0) _exit(0);
  ASSERT_GT(ended, 0);
  waitpid(ended, nullptr, 0);
  const fs::path stale = killed / (".metrics.csv.tmp-" + std::to_string(ended));
  std::ofstream(stale) << "kind,step\n";

  const auto r = RunProcess({BsacBinary(), "resume", killed.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("continues exactly"), std::string::npos) << r.out;
  EXPECT_TRUE(SameFinalParameters(whole, killed));
  EXPECT_FALSE(fs::exists(stale));
  std::vector<std::string> dumps;
  for (const auto& e : fs::directory_iterator(killed / "checkpoints")) {
    if (e.path().filename().string().rfind("replay", 0) == 0) dumps.push_back(e.path().filename());
  }
  EXPECT_EQ(dumps, std::vector<std::string>{"replay-2000.h5"});
}

// SIGKILL at moments the test does not choose (updates, checkpoint writes, replay dumps, the
// start of a resume), again and again until the run finishes: each time the newest checkpoint
// loads, and the finished run equals the uninterrupted one bit for bit, with no temporary file
// left and each metrics row written once. The kill moments vary from run to run; the outcome
// must not.
TEST(Resume, SurvivesSigkillAtAnyMoment) {
  const auto args = [](const fs::path& out) {
    std::vector<std::string> a = TrainArgs(out, 3000);
    a[std::find(a.begin(), a.end(), "--eval-every") - a.begin() + 1] = "250";
    a[std::find(a.begin(), a.end(), "--eval-episodes") - a.begin() + 1] = "1";
    return a;
  };
  const fs::path whole = Fresh("resume_kill9_whole"), run = Fresh("resume_kill9");
  ASSERT_EQ(RunProcess(args(whole)).exit_code, 0);
  const fs::path log = fs::path(::testing::TempDir()) / "resume_kill9.log";
  int kills = 0;
  bool finished = false;
  for (int attempt = 0; attempt < 40 && !finished; ++attempt) {
    const bool started = CheckpointKeeper::Latest((run / "checkpoints").string()).has_value();
    if (!started) fs::remove_all(run);  // killed before its first checkpoint: start afresh
    const pid_t pid = Spawn(started ? std::vector<std::string>{BsacBinary(), "resume", run.string()}
                                    : args(run),
                            log);
    // Six kills at growing delays, then the run may finish.
    int status = 0;
    bool exited = false;
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::milliseconds(kills < 6 ? 300 + 110 * kills : 600000);
    while (!exited && std::chrono::steady_clock::now() < deadline) {
      exited = waitpid(pid, &status, WNOHANG) == pid;
      if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!exited) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
    }
    if (WIFEXITED(status)) {
      ASSERT_EQ(WEXITSTATUS(status), 0) << ReadText(log);
      finished = true;
      break;
    }
    ++kills;
    if (const auto latest = CheckpointKeeper::Latest((run / "checkpoints").string())) {
      EXPECT_NO_THROW(FinalParameters(run)) << *latest << " does not load after kill " << kills;
    }
  }
  ASSERT_TRUE(finished) << ReadText(log);
  EXPECT_GE(kills, 1) << "the run finished before the first kill; the test proves nothing";
  EXPECT_TRUE(SameFinalParameters(whole, run)) << kills << " kills";
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
  EXPECT_EQ(RowKinds(run / "metrics.csv"), RowKinds(whole / "metrics.csv"));
}

// A full disk (here a file-size limit that the replay dump of step 3000 is the first file to
// reach) stops the run with exit 4 and a message naming the intact checkpoint; no temporary is
// left, and once space is back `bsac resume` finishes the run as if nothing had happened.
TEST(Resume, DiskFullStopsCleanlyAndResumesOnceSpaceIsBack) {
  const fs::path whole = Fresh("resume_full_whole"), full = Fresh("resume_full");
  ASSERT_EQ(RunProcess(TrainArgs(whole, 3000)).exit_code, 0);
  const auto dump = fs::file_size(whole / "checkpoints" / "replay-3000.h5");
  ASSERT_GT(dump, fs::file_size(whole / "checkpoints" / "checkpoint-3000.h5"))
      << "the limit would stop a checkpoint before the dump; the test needs other sizes";
  std::vector<std::string> args = TrainArgs(full, 3000);
  args.insert(args.begin(), {"/usr/bin/prlimit", "--fsize=" + std::to_string(dump - 1)});
  const auto r = RunProcess(args);
  EXPECT_EQ(r.exit_code, 4) << r.err << r.out;
  EXPECT_NE(r.out.find("cannot write the checkpoint of step 3000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("File too large"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("checkpoint-2000.h5, is intact"), std::string::npos) << r.out;
  EXPECT_EQ(CheckpointFiles(full), (std::vector<std::string>{"best.h5", "checkpoint-1000.h5",
                                                            "checkpoint-2000.h5", "replay-2000.h5"}));

  const auto resumed = RunProcess({BsacBinary(), "resume", full.string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  EXPECT_NE(resumed.out.find("continues exactly"), std::string::npos) << resumed.out;
  EXPECT_TRUE(SameFinalParameters(whole, full));
  // The rows between the checkpoint and the failure were dropped and written again, once.
  EXPECT_EQ(RowKinds(full / "metrics.csv"), RowKinds(whole / "metrics.csv"));
  // The CPU seconds go on from the checkpoint's count, not from zero.
  const std::vector<double> cpu = CpuColumn(full / "metrics.csv");
  ASSERT_FALSE(cpu.empty());
  EXPECT_GT(cpu.back(), 0.0);
  for (size_t i = 1; i < cpu.size(); ++i) EXPECT_GE(cpu[i], cpu[i - 1]) << "row " << i;
}

// A run folder that cannot be written (a file system remounted read-only, lost permissions)
// stops the run as a full disk does: exit 4, the older checkpoint intact, and `bsac resume`
// continues once the folder is writable. Root ignores permissions, so as root the resumed run
// drops CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH (setpriv), wherever the checkout lives.
TEST(Resume, ReadOnlyCheckpointFolderStopsCleanlyAndResumesOnceWritable) {
  const fs::path whole = Fresh("resume_ro_whole"), run = Fresh("resume_ro");
  ASSERT_EQ(RunProcess(TrainArgs(whole, 3000)).exit_code, 0);
  ASSERT_EQ(RunProcess(TrainArgs(run, 2000)).exit_code, 0);
  ASSERT_NO_FATAL_FAILURE(PlanSteps(run, 2000, 3000));

  fs::permissions(run / "checkpoints", kReadOnly);
  const auto r = RunProcess(ResumeHonouringPermissions(run));
  fs::permissions(run / "checkpoints", fs::perms::all);
  EXPECT_EQ(r.exit_code, 4) << r.err << r.out;
  EXPECT_NE(r.out.find("cannot write the checkpoint of step 3000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Permission denied"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("checkpoint-2000.h5, is intact"), std::string::npos) << r.out;
  EXPECT_EQ(CheckpointFiles(run), (std::vector<std::string>{"best.h5", "checkpoint-1000.h5",
                                                            "checkpoint-2000.h5", "replay-2000.h5"}));

  const auto resumed = RunProcess({BsacBinary(), "resume", run.string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  EXPECT_TRUE(SameFinalParameters(whole, run));
}

// A resume that cannot rewrite metrics.csv (here: rows of a killed session to drop, in a
// read-only run folder) stops as a running session does: exit 4, nothing changed.
TEST(Resume, ReadOnlyRunFolderStopsBeforeTouchingTheMetrics) {
  const fs::path whole = Fresh("resume_ro_run_whole"), run = Fresh("resume_ro_run");
  ASSERT_EQ(RunProcess(TrainArgs(whole, 3000)).exit_code, 0);
  ASSERT_EQ(RunProcess(TrainArgs(run, 2000)).exit_code, 0);
  ASSERT_NO_FATAL_FAILURE(PlanSteps(run, 2000, 3000));
  // A row from after the checkpoint, as a killed session leaves it.
  std::ofstream(run / "metrics.csv", std::ios::app) << "train,2500,1,1,1,1,0,0,0\n";
  const std::string metrics = ReadText(run / "metrics.csv");

  fs::permissions(run, kReadOnly);
  const auto r = RunProcess(ResumeHonouringPermissions(run));
  fs::permissions(run, fs::perms::all);
  EXPECT_EQ(r.exit_code, 4) << r.err << r.out;
  EXPECT_NE(r.out.find("metrics.csv: cannot rewrite it without the rows after step 2000"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("checkpoint-2000.h5, is intact"), std::string::npos) << r.out;
  EXPECT_EQ(ReadText(run / "metrics.csv"), metrics);

  const auto resumed = RunProcess({BsacBinary(), "resume", run.string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  EXPECT_EQ(ReadText(run / "metrics.csv").find("train,2500,1,1,1,1"), std::string::npos);
  EXPECT_TRUE(SameFinalParameters(whole, run));
}

// A machine crash can leave the newest checkpoint damaged (a writer's own death cannot: its
// writes are atomic): resume takes the newest one that reads, and says which it skipped.
TEST(Resume, SkipsADamagedNewestCheckpoint) {
  const fs::path run = Fresh("resume_damaged");
  ASSERT_EQ(RunProcess(TrainArgs(run, 2000)).exit_code, 0);
  const fs::path newest = run / "checkpoints" / "checkpoint-2000.h5";
  ASSERT_TRUE(fs::exists(newest));
  fs::resize_file(newest, fs::file_size(newest) / 2);
  // Planned steps beyond the end, so that the resumed run has work to do.
  ASSERT_NO_FATAL_FAILURE(PlanSteps(run, 2000, 2500));
  const auto r = RunProcess({BsacBinary(), "resume", run.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("skipping " + newest.string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("checkpoint-1000.h5 at step 1000"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(run / "checkpoints" / "checkpoint-2500.h5"));
}

TEST(Resume, AFolderWithoutACheckpointIsAClearError) {
  const fs::path dir = Fresh("resume_empty");
  fs::create_directories(dir);
  auto r = RunProcess({BsacBinary(), "resume", dir.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("not a run folder"), std::string::npos) << r.err;
  std::ofstream(dir / "config.toml") << "env = \"Hopper-v2\"\n";
  r = RunProcess({BsacBinary(), "resume", dir.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no checkpoint"), std::string::npos) << r.err;
}

// Every start and resume appends a [[session]] to sessions.toml, read here by toml++: the action,
// the step it began at, the commit `bsac --version` names, the kernels and OpenBLAS core in use.
// A resume under another kernel set says the run is no longer bit-identical; OPENBLAS_CORETYPE
// gets a note; an unreadable sessions.toml is appended to, not replaced, and stops nothing.
TEST(Resume, SessionsFileRecordsEveryStartAndResume) {
  const fs::path run = Fresh("resume_sessions");
  std::vector<std::string> train = TrainArgs(run, 1000);
  train.insert(train.begin(), {"/usr/bin/env", "-u", "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE=512"});
  const auto first = RunProcess(train);
  ASSERT_EQ(first.exit_code, 0) << first.err << first.out;
  EXPECT_EQ(first.out.find("OPENBLAS_CORETYPE="), std::string::npos) << first.out;
  const auto version = RunProcess({BsacBinary(), "--version"});
  const size_t at = version.out.find("commit ");
  ASSERT_NE(at, std::string::npos) << version.out;
  const std::string commit = version.out.substr(at + 7, version.out.find(')', at) - at - 7);
  EXPECT_FALSE(commit.empty());

  const std::string current = kernels::IsaName(kernels::ActiveIsa());
  std::string other;
  for (kernels::Isa isa : kernels::SupportedIsas()) {
    if (kernels::IsaName(isa) != current) other = kernels::IsaName(isa);
  }
  ASSERT_NO_FATAL_FAILURE(PlanSteps(run, 1000, 1500));
  std::vector<std::string> resume = {"/usr/bin/env", "OPENBLAS_CORETYPE=Prescott", BsacBinary(),
                                     "resume", run.string()};
  if (!other.empty()) resume.insert(resume.begin() + 1, "BSAC_ISA=" + other);
  const auto second = RunProcess(resume);
  ASSERT_EQ(second.exit_code, 0) << second.err << second.out;
  const std::string said = second.out + second.err;
  EXPECT_NE(said.find("OPENBLAS_CORETYPE=Prescott"), std::string::npos) << said;
  EXPECT_NE(said.find("not bit-identical"), std::string::npos) << said;  // the core changed

  const toml::table file = toml::parse_file((run / "sessions.toml").string());
  const toml::array* sessions = file["session"].as_array();
  ASSERT_NE(sessions, nullptr);
  ASSERT_EQ(sessions->size(), 2u);
  const toml::table& a = *sessions->get(0)->as_table();
  const toml::table& b = *sessions->get(1)->as_table();
  EXPECT_EQ(a["action"].value_or(std::string()), "train");
  EXPECT_EQ(a["from_step"].value_or(int64_t{-1}), 0);
  EXPECT_EQ(a["steps"].value_or(int64_t{-1}), 1000);
  EXPECT_EQ(a["commit"].value_or(std::string()), commit);
  EXPECT_EQ(a["kernels"].value_or(std::string()), current);
  EXPECT_EQ(a["openblas_coretype"].value_or(std::string("?")), "");
  EXPECT_EQ(a["openblas_l2_size"].value_or(std::string()), "512");
  EXPECT_EQ(a["threads"].value_or(int64_t{0}), 2);
  EXPECT_TRUE(a["started"].is_date_time());
  EXPECT_EQ(b["action"].value_or(std::string()), "resume");
  EXPECT_EQ(b["from_step"].value_or(int64_t{-1}), 1000);
  EXPECT_EQ(b["steps"].value_or(int64_t{-1}), 1500);  // as the edited config.toml plans
  EXPECT_EQ(b["kernels"].value_or(std::string()), other.empty() ? current : other);
  EXPECT_EQ(b["blas_core"].value_or(std::string()), "Prescott");
  EXPECT_EQ(b["openblas_coretype"].value_or(std::string()), "Prescott");
  EXPECT_NE(a["blas_core"].value_or(std::string()), "Prescott");
  {  // The newest checkpoint names the program that wrote it (docs/checkpoint-format.md).
    const io::H5File f = io::H5File::Open(*CheckpointKeeper::Latest((run / "checkpoints").string()));
    EXPECT_EQ(f.GetString("/", "engine_commit"), commit);
    EXPECT_EQ(f.GetString("/", "kernels"), other.empty() ? current : other);
    EXPECT_EQ(f.GetString("/", "blas_core"), "Prescott");
  }

  const std::string damaged = "[[session]\nnot toml at all\n";
  std::ofstream(run / "sessions.toml") << damaged;
  ASSERT_NO_FATAL_FAILURE(PlanSteps(run, 1500, 1600));
  const auto third = RunProcess({BsacBinary(), "resume", run.string()});
  ASSERT_EQ(third.exit_code, 0) << third.err << third.out;
  EXPECT_NE((third.out + third.err).find("cannot read"), std::string::npos) << third.out << third.err;
  const std::string after = ReadText(run / "sessions.toml");
  EXPECT_EQ(after.rfind(damaged, 0), 0u) << after;
  EXPECT_NE(after.find("from_step = 1500", damaged.size()), std::string::npos) << after;
}

}  // namespace
}  // namespace bsac::engine
