// `sarad train` / `sarad eval` end to end: real learning, exact resume after
// SIGKILL, clean SIGINT, and bad input that loses nothing.
#include <gtest/gtest.h>

#include <csignal>
#include <nlohmann/json.hpp>

#include "base/lock.h"
#include "test_util.h"
#include "train/metrics.h"

namespace sarad {
namespace {

using nlohmann::json;
using testing::expect_input_error;
using testing::run_sarad;



// 10,000 steps of the paper's DQN (gamma 0.9: it maximises the near-term
// reward rate) give a greedy policy that earns more reward per step than a
// random one on held-out seeds. (Whether it also survives longer after so
// short a run depends on the seed and, through LibTorch's kernels, the CPU.)
TEST(LearningTest, GreedyPolicyEarnsMoreRewardPerStepThanRandomOnHeldOutSeeds) {
  testing::TempDir dir;
  const auto train = run_sarad({"train", "--config", std::string(SARAD_SOURCE) + "/configs/dqn.toml", "--steps",
                                "10000", "--seed", "1", "--out", dir.file("run")});
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const auto greedy = run_sarad({"eval", "--run", dir.file("run"), "--episodes", "100", "--seed", "5000"});
  ASSERT_EQ(greedy.exit_code, 0) << greedy.err;
  const auto random = run_sarad({"eval", "--policy", "random", "--episodes", "100", "--seed", "5000"});
  ASSERT_EQ(random.exit_code, 0) << random.err;
  const json g = json::parse(greedy.out), r = json::parse(random.out);
  const auto reward_per_step = [](const json& e) {
    return e["mean_total_reward"]["mean"].get<double>() / e["mean_steps"]["mean"].get<double>();
  };
  EXPECT_GT(reward_per_step(g), reward_per_step(r)) << "greedy " << g.dump() << "\nrandom " << r.dump();
  EXPECT_EQ(json::parse(testing::read_text(dir.file("run/eval.json")))["episodes"], 100);
  const json summary = json::parse(testing::read_text(dir.file("run/summary.json")));
  EXPECT_EQ(summary["steps"], 10000);
  EXPECT_EQ(summary["grad_steps"], 10000 - 200);
  EXPECT_EQ(summary["window_steps"], 5000);
  EXPECT_GT(summary["whole_run"]["episodes"].get<int>(), 100);
}

// A run killed (SIGKILL) after its first checkpoint and resumed writes the
// episodes of the run that was never interrupted.
void expect_killed_run_resumes_to_the_same_episodes(const std::vector<std::string>& common) {
  testing::TempDir dir;
  auto with_out = [&](const std::string& out) {
    std::vector<std::string> a = common;
    a.insert(a.end(), {"--out", out});
    return a;
  };
  ASSERT_EQ(run_sarad(with_out(dir.file("straight"))).exit_code, 0);
  const pid_t pid = testing::spawn_sarad(with_out(dir.file("killed")), dir.path());
  ASSERT_TRUE(testing::wait_for_file(dir.file("killed/checkpoints/latest.ckpt"), 60));
  ::kill(pid, SIGKILL);
  EXPECT_EQ(testing::wait_exit(pid), 128 + SIGKILL);
  ASSERT_FALSE(std::filesystem::exists(dir.file("killed/summary.json"))) << "the run finished before the kill";
  const auto resumed = run_sarad({"train", "--resume", dir.file("killed")});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(testing::rows_without_wall_time(dir.file("killed/episodes.csv")),
            testing::rows_without_wall_time(dir.file("straight/episodes.csv")));
  EXPECT_EQ(json::parse(testing::read_text(dir.file("killed/summary.json")))["whole_run"],
            json::parse(testing::read_text(dir.file("straight/summary.json")))["whole_run"]);
  // the run's clock goes on across the resume: each episode ends later than the one before
  const std::vector<train::EpisodeRecord> episodes = train::read_episodes_csv(dir.file("killed/episodes.csv"));
  ASSERT_GT(episodes.size(), 2u);
  for (size_t i = 1; i < episodes.size(); ++i) EXPECT_GE(episodes[i].run_seconds, episodes[i - 1].run_seconds) << i;
  EXPECT_GT(episodes.back().run_seconds, 0);
}

TEST(ResumeTest, KilledRunResumesToTheSameEpisodes) {
  expect_killed_run_resumes_to_the_same_episodes({"train", "--steps", "6000", "--seed", "3", "--set",
                                                  "run.checkpoint_interval=1000", "--set", "agent.learning_starts=100"});
}

// Batched DQN: 4 envs, a phase every 2 rounds of as many gradient steps as
// its 8 env steps; its checkpoints hold each env's n-step window and state.
TEST(ResumeTest, KilledBatchedDqnRunResumesToTheSameEpisodes) {
  expect_killed_run_resumes_to_the_same_episodes({"train", "--steps", "6000", "--seed", "3", "--set",
                                                  "run.checkpoint_interval=1000", "--set", "run.n_envs=4", "--set",
                                                  "agent.train_freq=2", "--set", "agent.gradient_steps=-1"});
}

// SB3's meaning over n_envs envs: train_freq counts rounds (a step of every
// env), gradient_steps is per phase, learning_starts counts env steps.
TEST(TrainCliTest, BatchedDqnTrainsPerRound) {
  const auto grad_steps = [](std::vector<std::string> sets) {
    testing::TempDir dir;
    std::vector<std::string> args = {"train", "--steps", "1600", "--out", dir.file("run"), "--set", "run.n_envs=4"};
    for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
    const auto r = run_sarad(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const json summary = json::parse(testing::read_text(dir.file("run/summary.json")));
    EXPECT_EQ(summary["replay_size"], 1600);  // every env's transitions stored
    return summary["grad_steps"].get<int64_t>();
  };
  // 400 rounds; rounds 51..400 are past the 200 steps of learning_starts
  EXPECT_EQ(grad_steps({}), 350);
  // a phase every 2nd of them (rounds 52, 54, ..., 400) of 2 rounds x 4 envs
  EXPECT_EQ(grad_steps({"agent.train_freq=2", "agent.gradient_steps=-1"}), 175 * 8);
}

// DAgger's checkpoints hold the student, Adam's state, every label so far
// and the teacher-draw stream; the rule expert (no lookahead) teaches.
TEST(ResumeTest, KilledDaggerRunResumesToTheSameEpisodes) {
  expect_killed_run_resumes_to_the_same_episodes(
      {"train", "--config", std::string(SARAD_SOURCE) + "/configs/dagger-rule.toml", "--steps", "24000", "--seed", "3",
       "--set", "run.checkpoint_interval=2000", "--set", "dagger.learning_starts=500", "--set", "dagger.train_freq=500",
       "--set", "dagger.gradient_steps=10", "--set", "dagger.batch_size=64"});
}

// DAgger taught by the rule expert: the teacher labels every step (its
// decisions in summary.json equal the env steps), drives a beta share of
// them, and the student is a policy `sarad eval` drives.
TEST(TrainCliTest, DaggerLabelsEveryStepAndItsStudentDrivesAlone) {
  testing::TempDir dir;
  const std::string run = dir.file("run");
  const auto trained = run_sarad({"train", "--config", std::string(SARAD_SOURCE) + "/configs/dagger-rule.toml", "--steps",
                                  "4000", "--seed", "1", "--out", run, "--set", "dagger.learning_starts=500", "--set",
                                  "dagger.train_freq=500", "--set", "dagger.gradient_steps=20", "--set",
                                  "dagger.batch_size=64", "--set", "dagger.beta_fraction=0.5"});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const json summary = json::parse(testing::read_text(run + "/summary.json"));
  EXPECT_EQ(summary["algorithm"], "dagger");
  EXPECT_EQ(summary["exploration"], "teacher");
  EXPECT_EQ(summary["dagger"]["labels"], 4000);
  EXPECT_EQ(summary["expert"]["decisions"], 4000);
  // beta falls from 1 to 0 over the first 2,000 steps: the teacher drove about 1,000 of them
  EXPECT_NEAR(summary["dagger"]["teacher_steps"].get<double>(), 1000, 150);  // sd about 20
  EXPECT_EQ(summary["dagger"]["updates"], 8);  // after the rounds ending at 504, 1,000, 1,504, ..., 4,000
  EXPECT_GT(summary["dagger"]["agreement"].get<double>(), 0.5);
  const std::string config = testing::read_text(run + "/config.toml");
  EXPECT_NE(config.find("[dagger]"), std::string::npos) << config;
  EXPECT_EQ(config.find("[agent]"), std::string::npos) << config;
  const auto eval = run_sarad({"eval", "--run", run, "--episodes", "3"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_EQ(json::parse(eval.out)["episodes"], 3);
  // a DAgger key without DAgger, and an LLM teacher, are refused by name
  testing::expect_input_error({"train", "--steps", "100", "--out", dir.file("bad"), "--set", "dagger.batch_size=64"},
                              "[dagger] batch_size: a DAgger key, but [algorithm] name is not \"dagger\"");
  testing::expect_input_error({"train", "--config", std::string(SARAD_SOURCE) + "/configs/dagger.toml", "--steps", "100",
                               "--out", dir.file("bad"), "--set", "expert.kind=\"llm\"", "--set", "llm.model=\"m\""},
                              "DAgger asks its teacher at every step");
}

// The learners on a road of fewer actions: PPO on intersection-v0 (3 actions)
// trains and drives, and its evaluation reports the road's success (arrival).
TEST(TrainCliTest, PpoLearnsOnTheIntersectionsThreeActionsAndReportsArrivals) {
  testing::TempDir dir;
  const std::string run = dir.file("run");
  const auto trained = run_sarad({"train", "--config", std::string(SARAD_SOURCE) + "/configs/ppo.toml", "--steps", "2048",
                                  "--out", run, "--set", "env.preset=\"intersection-v0\""});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const auto eval = run_sarad({"eval", "--run", run, "--episodes", "4"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json result = json::parse(eval.out);
  ASSERT_TRUE(result.contains("success_rate")) << eval.out;
  const double success = result["success_rate"]["mean"].get<double>();
  EXPECT_TRUE(success >= 0 && success <= 1) << success;
  // the planner plans among the 3 actions on the normalised reward; the rule expert knows only the highway's 5
  const auto planner = run_sarad({"eval", "--policy", "planner", "--budget", "5", "--env", "intersection-v0", "--episodes", "1"});
  ASSERT_EQ(planner.exit_code, 0) << planner.err;
  EXPECT_TRUE(json::parse(planner.out).contains("success_rate")) << planner.out;
  testing::expect_input_error({"eval", "--policy", "rule", "--env", "intersection-v0", "--episodes", "1"},
                              "--policy rule decides among DiscreteMetaAction's five meta-actions, but the env has 3 DiscreteMetaAction actions");
  // highway defines no success
  const auto highway = run_sarad({"eval", "--policy", "idle", "--episodes", "1"});
  ASSERT_EQ(highway.exit_code, 0) << highway.err;
  EXPECT_FALSE(json::parse(highway.out).contains("success_rate"));
}

// PPO's checkpoints fall mid-rollout (every 1,000 steps of rollouts of 16 x
// 64 = 1,024): the rollout so far, the sampling stream and Adam's state
// are in them. Long enough that the kill comes before the end.
TEST(ResumeTest, KilledPpoRunResumesToTheSameEpisodes) {
  expect_killed_run_resumes_to_the_same_episodes(
      {"train", "--config", std::string(SARAD_SOURCE) + "/configs/ppo.toml", "--steps", "96000", "--seed", "3", "--set",
       "run.checkpoint_interval=1000", "--set", "algorithm.n_steps=64"});
}

// SIGINT (Ctrl-C) and SIGTERM (a cluster's preemption) stop a run at a
// final checkpoint with status 128 + the signal; the run resumes from it.
void expect_clean_stop_on(int signal) {
  testing::TempDir dir;
  const pid_t pid = testing::spawn_sarad({"train", "--steps", "100000", "--set", "run.checkpoint_interval=500",
                                          "--out", dir.file("run")},
                                         dir.path());
  ASSERT_TRUE(testing::wait_for_file(dir.file("run/checkpoints/latest.ckpt"), 60));
  ::kill(pid, signal);
  EXPECT_EQ(testing::wait_exit(pid), 128 + signal);
  const json summary = json::parse(testing::read_text(dir.file("run/summary.json")));
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  const int64_t stopped = summary["steps"];
  EXPECT_LT(stopped, 100000);
  const auto resumed = run_sarad({"train", "--resume", dir.file("run"), "--steps", std::to_string(stopped + 300)});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(json::parse(testing::read_text(dir.file("run/summary.json")))["steps"], stopped + 300);
}

TEST(ResumeTest, SigintEndsCleanlyWithACheckpoint) { expect_clean_stop_on(SIGINT); }

TEST(ResumeTest, SigtermEndsCleanlyWithACheckpoint) { expect_clean_stop_on(SIGTERM); }

// The checkpoint records the config it was trained with: a resume on an
// edited config.toml is refused naming the changed keys (nothing in the run
// is touched); the total steps and the output and logging keys may change.
TEST(ResumeTest, AChangedConfigIsRefusedNamingTheKeys) {
  testing::TempDir dir;
  const std::string run = dir.file("run");
  ASSERT_EQ(run_sarad({"train", "--config", std::string(SARAD_SOURCE) + "/configs/dqn.toml", "--steps", "600", "--set",
                       "run.checkpoint_interval=300", "--out", run})
                .exit_code,
            0);
  const std::string trained = testing::read_text(run + "/config.toml");
  const auto edited = [&](const std::vector<std::pair<std::string, std::string>>& edits) {
    std::string text = trained;
    for (const auto& [from, to] : edits) {
      const size_t at = text.find(from);
      EXPECT_NE(at, std::string::npos) << from;
      if (at != std::string::npos) text.replace(at, from.size(), to);
    }
    std::ofstream(run + "/config.toml") << text;
  };
  edited({{"gamma = 0.9\n", "gamma = 0.5\n"}, {"learning_starts = 200\n", "learning_starts = 100\n"}});
  const std::string episodes = testing::read_text(run + "/episodes.csv");
  expect_input_error({"train", "--resume", run, "--steps", "900"}, "agent.gamma (0.9 -> 0.5)");
  const auto refused = run_sarad({"train", "--resume", run, "--steps", "900"});
  EXPECT_NE(refused.err.find("agent.learning_starts (200 -> 100)"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("config.toml"), std::string::npos) << refused.err;
  EXPECT_EQ(testing::read_text(run + "/episodes.csv"), episodes);
  EXPECT_EQ(json::parse(testing::read_text(run + "/summary.json"))["steps"], 600);
  // what may change on resume: the steps (--steps or the file), the output and logging keys
  edited({{"log_interval = 10000\n", "log_interval = 100\n"}, {"summary_window = 80000\n", "summary_window = 200\n"},
          {"checkpoint_interval = 300\n", "checkpoint_interval = 200\n"}, {"total_timesteps = 600\n", "total_timesteps = 700\n"}});
  const auto resumed = run_sarad({"train", "--resume", run});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(json::parse(testing::read_text(run + "/summary.json"))["steps"], 700);
  EXPECT_EQ(json::parse(testing::read_text(run + "/summary.json"))["window_steps"], 200);
}

TEST(TrainCliTest, BadConfigsAreNamed) {
  testing::TempDir dir;
  std::ofstream(dir.file("typo.toml")) << "[agent]\nlearning_rat = 0.001\n";
  expect_input_error({"train", "--config", dir.file("typo.toml"), "--out", dir.file("a")},
                     "[agent] learning_rat: unknown key (did you mean 'learning_rate'?)");
  std::ofstream(dir.file("type.toml")) << "[agent]\nbatch_size = 3.5\n";
  expect_input_error({"train", "--config", dir.file("type.toml"), "--out", dir.file("b")},
                     "[agent] batch_size: expected an integer");
  expect_input_error({"train", "--config", dir.file("none.toml")}, "none.toml: cannot open");
  expect_input_error({"train", "--set", "agent.gamma=2", "--out", dir.file("c")}, "[agent] gamma: must be in [0, 1]");
  EXPECT_FALSE(std::filesystem::exists(dir.file("a")));
}

// A run that stops at start on bad input (here a missing predictor) leaves
// no memory behind, and the next run on the same memory path works.
TEST(TrainCliTest, ARunStoppedAtStartLeavesAMemoryTheNextRunOpens) {
  testing::TempDir dir;
  const std::string config = std::string(SARAD_SOURCE) + "/configs/sarad-dgh.toml";
  const std::string memory = "memory.memory_path=\"" + dir.file("M") + "\"";
  expect_input_error({"train", "--config", config, "--set", memory, "--set",
                      "shield.predictor=\"" + dir.file("missing.bin") + "\"", "--steps", "300", "--out", dir.file("a")},
                     "missing.bin");
  EXPECT_FALSE(std::filesystem::exists(dir.file("M")));
  for (const char* run : {"b", "c"}) {  // c opens the memory b wrote
    const auto r = run_sarad({"train", "--config", config, "--set", memory, "--set", "shield.mode=\"off\"", "--steps",
                              "300", "--out", dir.file(run)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const json summary = json::parse(testing::read_text(dir.file("c/summary.json")));
  EXPECT_EQ(summary["memory"]["size_at_start"],
            json::parse(testing::read_text(dir.file("b/summary.json")))["memory"]["size_at_end"]);
}

// A row that cannot be written (here a file-size limit, as a full disk)
// stops the run with a one-line environment error (exit 1) naming the file;
// every row written before stays whole.
TEST(TrainCliTest, AFailedWriteStopsTheRunNamingTheFile) {
  testing::TempDir dir;
  // 24 KiB per file (dash counts 512-byte blocks): config.toml fits, episodes.csv fills up
  const auto r = run_sarad({"train", "--steps", "20000", "--out", dir.file("run")}, "ulimit -f 48; trap '' XFSZ;");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(dir.file("run/episodes.csv") + ": cannot append (File too large)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the run stopped at step"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const std::string csv = testing::read_text(dir.file("run/episodes.csv"));
  ASSERT_GT(csv.size(), 20000u);
  EXPECT_EQ(csv.back(), '\n');  // no partial row
  const auto rows = testing::read_lines(dir.file("run/episodes.csv"));
  const size_t columns = std::count(rows.front().begin(), rows.front().end(), ',');
  for (const std::string& row : rows) EXPECT_EQ(std::count(row.begin(), row.end(), ','), columns) << row;
}

TEST(TrainCliTest, ExistingRunIsNeverOverwritten) {
  testing::TempDir dir;
  ASSERT_EQ(run_sarad({"train", "--steps", "300", "--out", dir.file("run")}).exit_code, 0);
  const std::string before = testing::read_text(dir.file("run/episodes.csv"));
  expect_input_error({"train", "--steps", "300", "--out", dir.file("run")}, "already holds a run; use --resume");
  EXPECT_EQ(testing::read_text(dir.file("run/episodes.csv")), before);
}

// One process at a time trains in a run directory (its train.lock, held
// with flock): another is refused at once, naming the holder's pid; a lock
// file a dead process left (its pid written, no flock held) does not block.
TEST(TrainCliTest, ARunDirectoryInUseIsRefusedNamingItsHolder) {
  testing::TempDir dir;
  const std::string run = dir.file("run"), fresh = dir.file("fresh");
  ASSERT_EQ(run_sarad({"train", "--steps", "300", "--out", run}).exit_code, 0);
  const std::string pid = "pid " + std::to_string(::getpid());
  {
    DirectoryLock lock, fresh_lock;
    long holder = -1;
    ASSERT_TRUE(lock.try_lock(run, "train.lock", &holder));
    std::filesystem::create_directories(fresh);
    ASSERT_TRUE(fresh_lock.try_lock(fresh, "train.lock", &holder));
    const std::string episodes = testing::read_text(run + "/episodes.csv");
    expect_input_error({"train", "--resume", run, "--steps", "400"}, "in use by another sarad train (" + pid + ")");
    EXPECT_EQ(testing::read_text(run + "/episodes.csv"), episodes);
    expect_input_error({"train", "--steps", "300", "--out", fresh}, pid);
    EXPECT_FALSE(std::filesystem::exists(fresh + "/config.toml"));
    DirectoryLock again;
    EXPECT_FALSE(again.try_lock(run, "train.lock", &holder));
    EXPECT_EQ(holder, ::getpid());
  }
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  testing::wait_exit(dead);
  std::ofstream(run + "/train.lock") << dead << "\n";
  const auto resumed = run_sarad({"train", "--resume", run, "--steps", "400"});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(json::parse(testing::read_text(run + "/summary.json"))["steps"], 400);
  EXPECT_NE(testing::read_text(run + "/train.lock"), std::to_string(dead) + "\n");
}

// Two runs started on one directory at the same moment: one trains, the
// other is refused (it never writes into the first one's files).
TEST(TrainCliTest, TwoRunsStartedTogetherOnOneDirectoryTrainOnce) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    testing::TempDir dir;
    std::filesystem::create_directories(dir.file("a"));
    std::filesystem::create_directories(dir.file("b"));
    const std::vector<std::string> args = {"train", "--steps", "300", "--out", dir.file("run")};
    const pid_t first = testing::spawn_sarad(args, dir.file("a")), second = testing::spawn_sarad(args, dir.file("b"));
    const int a = testing::wait_exit(first), b = testing::wait_exit(second);
    EXPECT_EQ((a == 0) + (b == 0), 1) << a << " " << b << "\n" << testing::read_text(dir.file("a/spawn.err"))
                                      << testing::read_text(dir.file("b/spawn.err"));
    EXPECT_EQ(std::min(a, b), 0);
    EXPECT_EQ(std::max(a, b), 2);
    EXPECT_EQ(json::parse(testing::read_text(dir.file("run/summary.json")))["steps"], 300);
  }
}

// sarad-dlh without an LLM predictor is screened by the neural predictor of
// its file: it is sarad-dnh, as the experiment names it, on the first line
// of train.log, in summary.json (also after a resume) and in the default
// run directory.
TEST(TrainCliTest, SaradDlhWithoutAnLlmPredictorIsNamedSaradDnh) {
  testing::TempDir dir;
  ASSERT_EQ(run_sarad({"collect", "--per-class", "150", "--out", dir.file("data")}).exit_code, 0);
  const auto fit = run_sarad({"fit-predictor", "--kind", "neural", "--data", dir.file("data"), "--out", dir.file("neural.bin")});
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const auto r = run_sarad({"train", "--config", std::string(SARAD_SOURCE) + "/configs/sarad-dlh.toml", "--steps", "300",
                            "--set", "shield.predictor=\"" + dir.file("neural.bin") + "\"", "--set",
                            "memory.memory_path=\"" + dir.file("memory.sqlite") + "\""},
                           "cd " + testing::shell_quote(dir.path()) + ";");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string run = dir.file("runs/sarad-dnh-seed0");
  ASSERT_TRUE(std::filesystem::exists(run + "/summary.json")) << r.out;
  const std::vector<std::string> log = testing::read_lines(run + "/train.log");
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.front().find("sarad-dnh"), std::string::npos) << log.front();
  EXPECT_NE(log.front().find("sarad-dlh without an LLM predictor"), std::string::npos) << log.front();
  for (int session = 0; session < 2; ++session) {
    const json summary = json::parse(testing::read_text(run + "/summary.json"));
    EXPECT_EQ(summary["variant"], "sarad-dnh");
    EXPECT_NE(summary["variant_note"].get<std::string>().find("neural predictor"), std::string::npos) << summary["variant_note"];
    if (session == 0) {
      ASSERT_EQ(run_sarad({"train", "--resume", run, "--steps", "400"}).exit_code, 0);
    }
  }
  // the paper's variants keep their names, without a note
  const auto dqn = run_sarad({"train", "--steps", "300", "--out", dir.file("dqn")});
  ASSERT_EQ(dqn.exit_code, 0) << dqn.err;
  const json summary = json::parse(testing::read_text(dir.file("dqn/summary.json")));
  EXPECT_EQ(summary["variant"], "dqn");
  EXPECT_FALSE(summary.contains("variant_note"));
}

TEST(TrainCliTest, BadResumeTargetsAreNamed) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.file("empty"));
  expect_input_error({"train", "--resume", dir.file("empty")}, "not a run directory");
  ASSERT_EQ(run_sarad({"train", "--steps", "300", "--out", dir.file("run")}).exit_code, 0);
  const std::string checkpoint = dir.file("run/checkpoints/latest.ckpt");
  std::string bytes = testing::read_text(checkpoint);
  bytes[bytes.size() / 2] ^= 0x5a;
  std::ofstream(checkpoint, std::ios::binary) << bytes;
  const std::string episodes = testing::read_text(dir.file("run/episodes.csv"));
  expect_input_error({"train", "--resume", dir.file("run"), "--steps", "600"}, "latest.ckpt: corrupt");
  EXPECT_EQ(testing::read_text(dir.file("run/episodes.csv")), episodes);
  expect_input_error({"eval", "--run", dir.file("run")}, "latest.ckpt: corrupt");
  std::filesystem::remove(checkpoint);
  expect_input_error({"train", "--resume", dir.file("run")}, "latest.ckpt: missing");
  expect_input_error({"eval", "--run", dir.file("empty")}, "not a run directory");
  expect_input_error({"eval", "--policy", "sideways"}, "unknown policy 'sideways'");
}

TEST(EvalCliTest, ThePlannerIsTheCeilingAndReportsItsCost) {
  const std::vector<std::string> episodes = {"--episodes", "3", "--seed", "7300"};
  const auto eval = [&](std::vector<std::string> args) {
    args.insert(args.begin(), "eval");
    args.insert(args.end(), episodes.begin(), episodes.end());
    const auto r = run_sarad(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  };
  const auto planner = eval({"--policy", "planner", "--horizon", "4", "--budget", "40"});
  const auto rule = eval({"--policy", "rule"});
  EXPECT_EQ(planner["policy"], "planner");
  EXPECT_GE(planner["mean_total_reward"]["mean"].get<double>(), rule["mean_total_reward"]["mean"].get<double>());
  const auto& cost = planner["decisions"];
  EXPECT_EQ(cost["horizon"], 4);
  EXPECT_EQ(cost["budget"], 40);
  EXPECT_EQ(cost["decisions"].get<double>(), planner["mean_steps"]["mean"].get<double>() * 3);
  EXPECT_GT(cost["steps_simulated_per_decision"].get<double>(), 5);  // more than the root's children
  EXPECT_LE(cost["steps_simulated_per_decision"].get<double>(), 40 * 5);
  EXPECT_EQ(run_sarad({"eval", "--policy", "planner", "--budget", "0"}).exit_code, 2);
}

// `--policy teacher --run DIR` drives the run's teacher: the [expert] keys
// of its config, --lookahead overriding its lookahead_steps; `--policy rule`
// stays the default rule expert, run or not.
TEST(EvalCliTest, TheTeacherPolicyIsTheRunsConfiguredExpert) {
  testing::TempDir dir;
  const auto run_with = [&](const std::string& name, const std::string& expert_keys) {
    std::filesystem::create_directories(dir.file(name));
    std::ofstream(dir.file(name + "/config.toml")) << "[expert]\n" << expert_keys;
    return dir.file(name);
  };
  const std::string plain = run_with("plain", "lookahead_steps = 0\n");
  const std::string bold = run_with("bold", "lookahead_steps = 0\ntime_gap = 0.5\nttc_brake = 2.0\nside_gap_behind = 5.0\n");
  const auto eval = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {"eval", "--episodes", "20", "--seed", "7400"});
    const auto r = run_sarad(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    nlohmann::json j = nlohmann::json::parse(r.out);
    return j["mean_forward_speed"]["mean"].get<double>() + 1000 * j["collision_rate"]["mean"].get<double>();
  };
  EXPECT_EQ(eval({"--policy", "teacher", "--run", plain}), eval({"--policy", "rule", "--lookahead", "0"}));
  EXPECT_EQ(eval({"--policy", "teacher", "--run", plain, "--lookahead", "2"}), eval({"--policy", "rule"}));
  const double bold_teacher = eval({"--policy", "teacher", "--run", bold});
  EXPECT_NE(bold_teacher, eval({"--policy", "teacher", "--run", plain}));  // a shorter headway drives another way
  EXPECT_EQ(eval({"--policy", "rule", "--run", bold, "--lookahead", "0"}), eval({"--policy", "rule", "--lookahead", "0"}));
  testing::expect_input_error({"eval", "--policy", "teacher"}, "--policy teacher needs --run DIR");
  const std::string llm = run_with("llm", "kind = \"llm\"\n[llm]\nmodel = \"m\"\n");
  testing::expect_input_error({"eval", "--policy", "teacher", "--run", llm}, "the run's teacher is its LLM");
}

TEST(BenchCliTest, TrainBenchPrintsOneJsonLine) {
  const auto r = run_sarad({"bench", "train", "--steps", "400"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json line = json::parse(r.out);
  EXPECT_EQ(line["bench"], "train");
  EXPECT_EQ(line["steps"], 400);
  EXPECT_EQ(line["grad_steps"], 200);
  EXPECT_GT(line["steps_per_s"].get<double>(), 0);
}

}  // namespace
}  // namespace sarad
