// sarad experiment end to end on a tiny budget: every file with its
// columns, a rendered figure, resuming after a kill; the tables' statistics.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "base/error.h"
#include "base/files.h"
#include "base/lock.h"
#include "report/crashes.h"
#include "report/experiment.h"
#include "report/figure.h"
#include "report/plan.h"
#include "report/tables.h"
#include "safety/features.h"
#include "test_util.h"

namespace sarad::report {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

std::vector<std::string> tiny(const std::string& out, const std::string& variants, int seeds, int jobs) {
  return {"experiment", "--variants", variants, "--seeds", std::to_string(seeds), "--steps", "1500", "--jobs",
          std::to_string(jobs), "--per-class", "300", "--eval-episodes", "3", "--configs",
          std::string(SARAD_SOURCE) + "/configs", "--out", out};
}

// Figure 4 once reused gnuplot's 8 default colours (the 9th variant looked
// like the 1st): every variant has a style of its own, however many there are.
TEST(Figure, EveryVariantHasAColourAndDashOfItsOwn) {
  std::set<std::pair<std::string, int>> styles;
  std::set<std::string> colours;
  for (size_t v = 0; v < 40; ++v) {
    styles.insert({report::series_style(v).colour, report::series_style(v).dash});
    if (v < 10) colours.insert(report::series_style(v).colour);
  }
  EXPECT_EQ(styles.size(), 40u);
  EXPECT_EQ(colours.size(), 10u);  // the first ten differ in colour alone
}

TEST(Experiment, WritesEveryTableTheFigureAndTheReport) {
  TempDir dir;
  const std::string out = dir.file("exp");
  const testing::RunResult r = testing::run_sarad(tiny(out, "dqn,sarad-g,sarad-gp", 2, 2));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("# Table 3"), std::string::npos);  // printed at the end
  for (const char* table : {"table2.csv", "table3.csv"}) {
    const std::vector<std::string> lines = testing::read_lines(out + "/" + table);
    ASSERT_EQ(lines.size(), 4u) << table;
    EXPECT_EQ(lines[0].rfind("variant,seeds,steps_mean,steps_ci95,reward_per_step_mean", 0), 0u);
    EXPECT_EQ(lines[1].rfind("dqn,2,", 0), 0u);
    EXPECT_EQ(lines[2].rfind("sarad-g,2,", 0), 0u);
    EXPECT_EQ(lines[3].rfind("sarad-gp,2,", 0), 0u);
    EXPECT_EQ(std::count(lines[1].begin(), lines[1].end(), ','), 15);
  }
  for (const char* md : {"table2.md", "table3.md"}) {
    const std::string text = testing::read_text(out + "/" + md);
    EXPECT_NE(text.find("| sarad-g | 2 |"), std::string::npos) << md;
    EXPECT_NE(text.find("SARAD-DLH"), std::string::npos) << md;  // the paper's block
  }
  const std::string eval = testing::read_text(out + "/eval.md");
  EXPECT_NE(eval.find("| dqn | off |"), std::string::npos);
  // each variant's own shield settings (sarad-gp steps in later), the shield's defaults for dqn
  EXPECT_NE(eval.find("| sarad-g | all, threshold 0.5 / braking above 0.9 |"), std::string::npos) << eval;
  EXPECT_NE(eval.find("| sarad-gp | all, threshold 0.9 / braking above 0.95 |"), std::string::npos) << eval;
  EXPECT_NE(eval.find("| dqn | all, threshold 0.5 / braking above 0.9 |"), std::string::npos) << eval;
  // the reference rows: the ceiling (with the true simulator as its model it does not crash), the fair teacher
  EXPECT_NE(eval.find("| planner (oracle ceiling) | off | 0.000 |"), std::string::npos) << eval;
  EXPECT_NE(eval.find("| rule expert (no lookahead) | off |"), std::string::npos) << eval;
  // sarad-g and sarad-gp reflect on their crashes (with an expert); dqn has none to reflect
  const std::string crashes = testing::read_text(out + "/crashes.md");
  EXPECT_NE(crashes.find("| variant | collisions | reflected | LANE_LEFT |"), std::string::npos) << crashes;
  EXPECT_NE(crashes.find("| dqn | "), std::string::npos) << crashes;
  EXPECT_NE(crashes.find("| sarad-gp | "), std::string::npos) << crashes;
  const std::string png = testing::read_text(out + "/fig4.png");
  ASSERT_GT(png.size(), 20000u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_NE(testing::read_text(out + "/fig4.svg").find("<svg"), std::string::npos);
  const std::string script = testing::read_text(out + "/fig4/fig4.gp");
  EXPECT_NE(script.find("title 'sarad-gp'"), std::string::npos);
  EXPECT_NE(script.find(std::string(" lc rgb '") + report::series_style(2).colour + "' dt 1 title 'sarad-gp'"),
            std::string::npos)
      << script;
  // the same curves against wall-clock time: x is each episode's run_seconds, in minutes
  EXPECT_EQ(testing::read_text(out + "/fig4-wall.png").substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::string wall_script = testing::read_text(out + "/fig4-wall/fig4-wall.gp");
  EXPECT_NE(wall_script.find("set xlabel 'wall-clock time of the run (minutes)'"), std::string::npos) << wall_script;
  EXPECT_NE(wall_script.find("'fig4-wall/sarad-gp.dat' using ($1/60"), std::string::npos) << wall_script;
  const std::string report = testing::read_text(out + "/report.md");
  for (const char* part : {"command: `sarad experiment", "commit:", "(crashes.md)", "machine:", "wall time", "fig4.png", "fig4-wall.png", "sarad-g seed 1",
                           "![dqn](episodes/dqn.gif)", "![sarad-g](episodes/sarad-g.gif)", "![planner](episodes/planner.gif)", "(greedy+shield)",
                           "(episodes/sarad-g.html)"})
    EXPECT_NE(report.find(part), std::string::npos) << part;
  for (const char* episode : {"dqn.gif", "sarad-g.gif", "planner.gif"}) {
    const std::string gif = testing::read_text(out + "/episodes/" + episode);
    EXPECT_EQ(gif.substr(0, 6), "GIF89a") << episode;
    EXPECT_GT(gif.size(), 10000u) << episode;
  }
  EXPECT_NE(testing::read_text(out + "/episodes/sarad-g.html").find("\"source\":\"shield\""), std::string::npos)
      << "the shield's interventions are marked";
}

// PPO in the experiment (the local backend): ppo and ppo-g (behind
// sarad-g's shield, its predictor fitted by the experiment) train, are
// evaluated and shown like the DQN variants.
TEST(Experiment, PpoVariantsTrainAndAreEvaluatedBehindTheirShield) {
  TempDir dir;
  const std::string out = dir.file("exp");
  std::vector<std::string> args = tiny(out, "ppo,ppo-g", 1, 2);
  args[6] = "1024";  // --steps: 2 rollouts of 16 envs x 32 steps
  args.insert(args.end(), {"--set", "algorithm.n_steps=32", "--set", "algorithm.batch_size=128"});
  const testing::RunResult r = testing::run_sarad(args);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const std::vector<std::string> lines = testing::read_lines(out + "/table3.csv");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1].rfind("ppo,1,", 0), 0u);
  EXPECT_EQ(lines[2].rfind("ppo-g,1,", 0), 0u);
  const std::string eval = testing::read_text(out + "/eval.md");
  EXPECT_NE(eval.find("| ppo | off |"), std::string::npos) << eval;
  EXPECT_NE(eval.find("| ppo-g | all, threshold 0.5 / braking above 0.9 |"), std::string::npos) << eval;
  const nlohmann::json summary = nlohmann::json::parse(testing::read_text(out + "/ppo-g/seed0/summary.json"));
  EXPECT_EQ(summary["algorithm"], "ppo");
  EXPECT_EQ(summary["ppo"]["updates"], 2);
  EXPECT_TRUE(summary.contains("shield"));
  EXPECT_EQ(testing::read_text(out + "/episodes/ppo-g.gif").substr(0, 6), "GIF89a");
}

TEST(Experiment, ARerunAfterAKillSkipsFinishedRuns) {
  TempDir dir;
  const std::string out = dir.file("exp");
  const std::vector<std::string> args = tiny(out, "dqn", 3, 1);
  const pid_t pid = testing::spawn_sarad(args, dir.path());
  const std::string first = out + "/dqn/seed0/summary.json";
  ASSERT_TRUE(testing::wait_for_file(first, 120));
  ::usleep(300000);
  ::kill(pid, SIGKILL);  // its training children die with it
  testing::wait_exit(pid);
  const auto finished_at = fs::last_write_time(first);
  // the killed experiment's lock file stays, its pid in it: it does not block the re-run
  EXPECT_EQ(testing::read_text(out + "/experiment.lock"), std::to_string(pid) + "\n");
  const testing::RunResult r = testing::run_sarad(args);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("dqn seed 0: finished before, skipped"), std::string::npos) << r.out;
  EXPECT_EQ(fs::last_write_time(first), finished_at);
  for (int s = 0; s < 3; ++s) EXPECT_TRUE(fs::exists(out + "/dqn/seed" + std::to_string(s) + "/summary.json"));
}

// A run keeps the config it was trained with: re-running the experiment
// after its variant's config changed is refused, naming the run and the
// keys (the run is not retrained); a change of an output or logging key is
// not a change of the run.
TEST(Experiment, ARerunOverARunWhoseConfigChangedIsRefused) {
  TempDir dir;
  const std::string out = dir.file("exp"), configs = dir.file("configs");
  fs::create_directories(configs);
  const std::string original = testing::read_text(std::string(SARAD_SOURCE) + "/configs/dqn.toml");
  const auto write_config = [&](const std::string& from, const std::string& to) {
    std::string text = original;
    if (!from.empty()) {
      const size_t at = text.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      text.replace(at, from.size(), to);
    }
    std::ofstream(configs + "/dqn.toml") << text;
  };
  write_config("", "");
  const std::vector<std::string> args = {"experiment", "--variants", "dqn", "--seeds", "1", "--steps", "600", "--jobs", "1",
                                         "--per-class", "300", "--eval-episodes", "2", "--configs", configs, "--out", out};
  const testing::RunResult first = testing::run_sarad(args);
  ASSERT_EQ(first.exit_code, 0) << first.err << first.out;
  const std::string summary = out + "/dqn/seed0/summary.json";
  const auto finished_at = fs::last_write_time(summary);
  write_config("gamma = 0.9\n", "gamma = 0.5\n");
  testing::expect_input_error(args, "agent.gamma (0.9 -> 0.5)");
  const testing::RunResult refused = testing::run_sarad(args);
  EXPECT_NE(refused.err.find("dqn seed 0"), std::string::npos) << refused.err;
  EXPECT_EQ(fs::last_write_time(summary), finished_at);
  write_config("log_interval = 10000\n", "log_interval = 500\n");
  const testing::RunResult again = testing::run_sarad(args);
  ASSERT_EQ(again.exit_code, 0) << again.err << again.out;
  EXPECT_NE(again.out.find("dqn seed 0: finished before, skipped"), std::string::npos) << again.out;
}

// One experiment at a time in a folder (its experiment.lock, held with
// flock): a second is refused at once, naming the holder's pid and
// --status, which works while the first runs (it only reads).
TEST(Experiment, ASecondExperimentInTheSameFolderIsRefusedNamingTheHolder) {
  TempDir dir;
  ExperimentOptions o;
  o.variants = "dqn";
  o.seeds = 1;
  o.steps = 300;
  o.eval_episodes = 2;
  o.configs = std::string(SARAD_SOURCE) + "/configs";
  o.out = dir.file("exp");
  save_plan(make_plan(o, /*fit_missing=*/false));
  DirectoryLock lock;
  long holder = 0;
  ASSERT_TRUE(lock.try_lock(o.out, "experiment.lock", &holder));
  const std::vector<std::string> args = {"experiment", "--variants", "dqn", "--seeds", "1", "--steps", "300",
                                         "--eval-episodes", "2", "--configs", o.configs, "--out", o.out};
  const std::string pid = "pid " + std::to_string(::getpid());
  testing::expect_input_error(args, "in use by another sarad experiment (" + pid + ")");
  const testing::RunResult refused = testing::run_sarad(args);
  EXPECT_NE(refused.err.find("sarad experiment --status " + o.out), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(o.out + "/dqn")) << "the second experiment trained";
  const testing::RunResult status = testing::run_sarad({"experiment", "--status", o.out});
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("0/1 runs done"), std::string::npos) << status.out;
}

// sarad-dlh without an LLM is sarad-dnh in the experiment as in sarad train
// (train::variant_name, the one rule).
TEST(ExperimentPlan, SaradDlhOfflineIsSaradDnh) {
  TempDir dir;
  ExperimentOptions o;
  o.variants = "sarad-dlh";
  o.seeds = 1;
  o.configs = std::string(SARAD_SOURCE) + "/configs";
  o.out = dir.file("exp");
  const Plan plan = make_plan(o, /*fit_missing=*/false);
  ASSERT_EQ(plan.runs.size(), 1u);
  EXPECT_EQ(plan.runs[0].name, "sarad-dnh");
  EXPECT_EQ(plan.runs[0].dir, o.out + "/sarad-dnh/seed0");
}

// --set goes to every run of the plan (before the plan's own settings) and
// is part of the experiment's identity; a bad key fails before any run.
TEST(ExperimentPlan, SetsReachEveryRunAndNameTheExperiment) {
  TempDir dir;
  ExperimentOptions o;
  o.variants = "dqn,expert-d";
  o.seeds = 2;
  o.configs = std::string(SARAD_SOURCE) + "/configs";
  o.out = dir.file("exp");
  o.sets = {"expert.lookahead_steps=0"};
  const Plan plan = make_plan(o, /*fit_missing=*/false);
  ASSERT_EQ(plan.runs.size(), 4u);
  for (const report::Run& r : plan.runs) {
    const auto at = std::find(r.args.begin(), r.args.end(), "expert.lookahead_steps=0");
    ASSERT_NE(at, r.args.end()) << r.name;
    EXPECT_EQ(*(at - 1), "--set");
    EXPECT_LT(at - r.args.begin(), std::find(r.args.begin(), r.args.end(), "run.torch_threads=1") - r.args.begin());
  }
  save_plan(plan);
  EXPECT_EQ(load_plan(o.out, false).options.sets, o.sets);
  const auto error_of = [](const ExperimentOptions& options) {
    try {
      save_plan(make_plan(options, false));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  ExperimentOptions other = o;
  other.sets = {"expert.lookahead_steps=1"};
  EXPECT_NE(error_of(other).find("holds an experiment of sets"), std::string::npos) << error_of(other);
  other.sets = {"agent.no_such_key=1"};
  EXPECT_NE(error_of(other).find("no_such_key: unknown key"), std::string::npos) << error_of(other);
}

// A step budget sarad train would refuse (PPO steps its n_envs envs each
// round) fails the plan, naming the variant, before any run starts.
TEST(ExperimentPlan, APpoStepBudgetNotAMultipleOfItsEnvsIsRefused) {
  TempDir dir;
  ExperimentOptions o;
  o.variants = "dqn,ppo";
  o.seeds = 1;
  o.steps = 3000;
  o.configs = std::string(SARAD_SOURCE) + "/configs";
  o.out = dir.file("exp");
  try {
    make_plan(o, /*fit_missing=*/false);
    ADD_FAILURE() << "a PPO budget of 3000 steps over 16 envs was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--variants ppo --steps 3000: [run] total_timesteps: PPO steps every env each round: must be a multiple "
              "of n_envs (16), got 3000");
  }
  o.steps = 3008;
  EXPECT_EQ(make_plan(o, false).runs.size(), 2u);
}

// The predictor cache is keyed on every option that changes a dataset or a
// fitted predictor: a changed fit default never reuses an old file.
TEST(ExperimentPredictorCache, KeysOnEveryOptionOfTheCollectionAndTheFit) {
  const sim::EnvConfig env = sim::make_preset("sarad");
  const safety::CollectOptions collect;
  const safety::FitOptions fit;
  const PredictorCacheEntry base = predictor_cache_entry("c", env, collect, fit);
  EXPECT_EQ(predictor_cache_entry("c", env, collect, fit).predictor, base.predictor);
  EXPECT_EQ(base.predictor.rfind("c/gbdt-lr-", 0), 0u) << base.predictor;

  safety::FitOptions more_trees = fit;
  more_trees.gbdt.trees += 1;
  safety::FitOptions other_c = fit;
  other_c.gbdt.lr_c *= 2;
  safety::FitOptions neural = fit;
  neural.kind = safety::PredictorKind::kNeural;
  for (const safety::FitOptions& f : {more_trees, other_c, neural}) {
    const PredictorCacheEntry e = predictor_cache_entry("c", env, collect, f);
    EXPECT_EQ(e.dataset_dir, base.dataset_dir);
    EXPECT_NE(e.predictor, base.predictor);
  }
  safety::CollectOptions longer_horizon = collect;
  longer_horizon.horizon = 4;
  safety::CollectOptions more_threads = collect;
  more_threads.threads = 8;  // results do not depend on it
  EXPECT_NE(predictor_cache_entry("c", env, longer_horizon, fit).dataset_dir, base.dataset_dir);
  EXPECT_NE(predictor_cache_entry("c", env, longer_horizon, fit).predictor, base.predictor);
  EXPECT_EQ(predictor_cache_entry("c", env, more_threads, fit).predictor, base.predictor);
  sim::EnvConfig denser = env;
  denser.vehicles_density = 1.5;
  EXPECT_NE(predictor_cache_entry("c", denser, collect, fit).dataset_dir, base.dataset_dir);
  // the versions of the formats and features are part of the identity
  EXPECT_NE(safety::collect_identity_json(env, collect).find(safety::kFeatureVersion), std::string::npos);
  EXPECT_NE(safety::fit_identity_json(fit).find("\"predictor_format\":" + std::to_string(safety::kPredictorFormat)),
            std::string::npos);
}

TEST(ExperimentTables, MeanAndConfidenceIntervalOverSeeds) {
  std::vector<RunMetrics> runs(2);
  runs[0].variant = runs[1].variant = "v";
  runs[0].window.mean_steps = 20;
  runs[1].window.mean_steps = 22;
  runs[0].shield_window = 10;
  runs[1].shield_window = 14;
  const std::vector<VariantRow> rows = variant_rows(runs, true);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].seeds, 2);
  EXPECT_DOUBLE_EQ(rows[0].steps.mean, 21);
  // two values 1 apart from their mean: sd sqrt(2), t(0.975, 1) = 12.7062 * sqrt(2) / sqrt(2)
  EXPECT_NEAR(rows[0].steps.half_width, 12.7062, 1e-3);
  EXPECT_NEAR(rows[0].shield.half_width, 2 * 12.7062, 2e-3);
  EXPECT_NE(table_markdown(rows, 3).find("| v | 2 | 21.00 ± 12.71 |"), std::string::npos);
}

// Two seeds of one variant: the window starts at step 101; reflections
// before it and collisions before it do not count.
TEST(ExperimentCrashCauses, CountTheWindowsCollisionsByTheirDecisiveAction) {
  TempDir dir;
  std::vector<RunMetrics> runs(2);
  std::vector<std::string> dirs{dir.file("seed0"), dir.file("seed1")};
  const auto episode = [](int64_t last_step, bool collision) {
    train::EpisodeRecord e;
    e.last_step = last_step;
    e.collision = collision;
    return e;
  };
  for (size_t i = 0; i < runs.size(); ++i) {
    runs[i].variant = "v";
    runs[i].dir = dirs[i];
    runs[i].window_first_step = 101;
    std::filesystem::create_directories(dirs[i]);
  }
  runs[0].episodes = {episode(50, true), episode(120, true), episode(160, false), episode(190, true)};
  runs[1].episodes = {episode(140, true), episode(180, true)};
  const auto reflection = [](int64_t step, int action, int frame) {
    return "{\"step\":" + std::to_string(step) + ",\"crash_action\":" + std::to_string(action) +
           ",\"frame\":" + std::to_string(frame) + ",\"frames\":3,\"lesson\":\"...\"}\n";
  };
  write_file_atomic(dirs[0] + "/reflections.jsonl",
                    reflection(50, sim::kFaster, 2) + reflection(120, sim::kLaneRight, 2) + reflection(190, sim::kLaneRight, 0));
  write_file_atomic(dirs[1] + "/reflections.jsonl", reflection(140, sim::kIdle, 1));  // 180: nothing avoided it
  const std::vector<CrashCauses> rows = crash_causes(runs);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].collisions, 4);
  EXPECT_EQ(rows[0].reflected, 3);
  EXPECT_EQ(rows[0].decisive_action[sim::kLaneRight], 2);
  EXPECT_EQ(rows[0].decisive_action[sim::kIdle], 1);
  EXPECT_EQ(rows[0].decisive_action[sim::kFaster], 0);
  EXPECT_EQ(rows[0].steps_before, (std::map<int, int64_t>{{1, 1}, {2, 1}, {3, 1}}));
  EXPECT_NE(crash_causes_markdown(rows, 100).find("| v | 4 | 75 % | 0 % | 33 % | 67 % | 0 % | 0 % | 33 % | 33 % | 33 % |"),
            std::string::npos)
      << crash_causes_markdown(rows, 100);

  write_file_atomic(dirs[1] + "/reflections.jsonl", reflection(140, sim::kIdle, 1) + "{\"step\":150}\n");
  try {
    crash_causes(runs);
    FAIL() << "a reflection without its action was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seed1/reflections.jsonl:2: not a reflection"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sarad::report
