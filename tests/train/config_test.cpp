// Training configs: the paper's defaults, bad keys and values, --set, and the
// resolved config.toml round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <toml++/toml.h>

#include "base/error.h"
#include "base/files.h"
#include "test_util.h"
#include "train/config.h"
#include "train/key_toml.h"

namespace sarad::train {
namespace {

TrainConfig parse(const std::string& text, const std::vector<std::string>& sets = {}) {
  return parse_train_config(text, "test.toml", sets);
}

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse(text, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// `extends`: the base first, this file's keys over it table by table, then
// --set; bases extend bases; a cycle, a missing base or a non-string is named.
TEST(TrainConfigTest, ExtendsReadsTheBaseThenThisFilesKeysThenTheSets) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.file("bases"));
  write_file_atomic(dir.file("bases/root.toml"),
                    "[agent]\ngamma = 0.8\nbatch_size = 16\n[env.observation]\nvehicles_count = 7\n[run]\nseed = 3\n");
  write_file_atomic(dir.file("bases/middle.toml"), "extends = \"root.toml\"\n[agent]\ngamma = 0.7\n");
  write_file_atomic(dir.file("child.toml"), "extends = \"bases/middle.toml\"\n[agent]\nlearning_rate = 5e-4\n");
  const TrainConfig c = load_train_config(dir.file("child.toml"), {"run.seed=9"});
  EXPECT_EQ(c.agent.dqn.gamma, 0.7);            // middle over root
  EXPECT_EQ(c.agent.batch_size, 16);            // root's, in a table child also sets
  EXPECT_EQ(c.agent.dqn.learning_rate, 5e-4);   // child's own
  EXPECT_EQ(c.env.observation.vehicles_count, 7);  // a nested table of the root
  EXPECT_EQ(c.run.seed, 9);                     // --set last
  // the resolved config is the whole config: it loads alone, the same
  write_file_atomic(dir.file("resolved.toml"), to_toml(c));
  EXPECT_EQ(to_toml(load_train_config(dir.file("resolved.toml"), {})), to_toml(c));

  write_file_atomic(dir.file("a.toml"), "extends = \"b.toml\"\n");
  write_file_atomic(dir.file("b.toml"), "extends = \"a.toml\"\n");
  const auto error = [&](const std::string& file) {
    try {
      load_train_config(dir.file(file), {});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("b.toml").find(dir.file("a.toml") + ": extends " + dir.file("b.toml") + ", a cycle: " + dir.file("b.toml") +
                                 " -> " + dir.file("a.toml") + " -> " + dir.file("b.toml")),
            std::string::npos)
      << error("b.toml");
  write_file_atomic(dir.file("lost.toml"), "extends = \"nowhere.toml\"\n");
  EXPECT_NE(error("lost.toml").find("lost.toml: extends " + dir.file("nowhere.toml") + ", which does not exist"),
            std::string::npos)
      << error("lost.toml");
  write_file_atomic(dir.file("number.toml"), "extends = 3\n");
  EXPECT_NE(error("number.toml").find("number.toml: extends: expected the file name of a config"), std::string::npos);
}

TEST(TrainConfigTest, EveryShippedVariantConfigLoads) {
  int loaded = 0;
  for (const auto& file : std::filesystem::directory_iterator(std::string(SARAD_SOURCE) + "/configs")) {
    if (file.path().extension() != ".toml") continue;  // configs/llm holds LLM settings
    const TrainConfig c = load_train_config(file.path().string(), {});
    // the paper's budget; PPO, which learns at the simulator's speed, runs 2,000,000 (5,000,000
    // with a teacher: sarad-drive), DAgger 200,000
    const bool taught_ppo = c.algorithm.name == AlgorithmName::kPpo && c.algorithm.ppo.bc_coef > 0;
    const int64_t budget = taught_ppo                                   ? 5000000
                           : c.algorithm.name == AlgorithmName::kPpo    ? 2000000
                           : c.algorithm.name == AlgorithmName::kDagger ? 200000
                                                                        : 160000;
    EXPECT_EQ(c.run.total_timesteps, budget) << file.path();
    // SARAD+'s levers are taught by the fair expert: the rules alone
    if (file.path().filename().string().rfind("plus-", 0) == 0) EXPECT_EQ(c.expert.rule.lookahead_steps, 0) << file.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 14);
  EXPECT_TRUE(load_train_config(std::string(SARAD_SOURCE) + "/configs/sarad-gp.toml", {}).shield.penalize_proposals);
  EXPECT_FALSE(load_train_config(std::string(SARAD_SOURCE) + "/configs/sarad-g.toml", {}).shield.penalize_proposals);
}

TEST(TrainConfigTest, DefaultsAreThePapers) {
  const TrainConfig c = parse("");
  EXPECT_EQ(c.env_preset, "sarad");
  EXPECT_EQ(c.env.vehicles_count, 9);
  EXPECT_EQ(c.agent.dqn.net_arch, (std::vector<int>{256, 256}));
  EXPECT_EQ(c.agent.dqn.learning_rate, 1e-4);
  EXPECT_EQ(c.agent.batch_size, 32);
  EXPECT_EQ(c.agent.buffer_size, 15000);
  EXPECT_EQ(c.agent.dqn.gamma, 0.9);
  EXPECT_EQ(c.agent.learning_starts, 200);
  EXPECT_EQ(c.agent.target_update_interval, 50);
  EXPECT_EQ(c.agent.dqn.max_grad_norm, 10);
  EXPECT_EQ(c.agent.exploration.fraction, 0.1);
  EXPECT_EQ(c.agent.exploration.final_eps, 0.05);
  EXPECT_FALSE(c.agent.dqn.double_q);
  EXPECT_EQ(c.run.total_timesteps, 160000);
}

TEST(TrainConfigTest, MisspelledKeysAreNamedWithASuggestion) {
  EXPECT_EQ(error_of("[agent]\nlearning_rat = 0.1\n"),
            "test.toml: [agent] learning_rat: unknown key (did you mean 'learning_rate'?)");
  EXPECT_EQ(error_of("[agnet]\n"), "test.toml: [agnet]: unknown table (did you mean 'agent'?)");
  EXPECT_EQ(error_of("[expert]\nttc = 3\n"), "test.toml: [expert] ttc: unknown key");
  EXPECT_EQ(error_of("[agent]\nexploration = 'greedy'\n"),
            "test.toml: [agent] exploration: expected \"random\" or \"expert\", got \"greedy\"");
  EXPECT_NE(error_of("[env]\nvehicle_count = 3\n").find("vehicle_count: unknown key (did you mean 'vehicles_count'?)"),
            std::string::npos);
}

TEST(TrainConfigTest, WrongTypesAndRangesAreNamed) {
  EXPECT_EQ(error_of("[agent]\nbatch_size = 'big'\n"), "test.toml: [agent] batch_size: expected an integer");
  EXPECT_EQ(error_of("[agent]\ngamma = 1.5\n"), "test.toml: [agent] gamma: must be in [0, 1], got 1.500000");
  EXPECT_EQ(error_of("[agent]\nbatch_size = 64\nbuffer_size = 10\n"),
            "test.toml: [agent] batch_size (64) must not exceed buffer_size (10)");
  EXPECT_NE(error_of("[env]\nlanes_count = 'x'\n").find("lanes_count: expected an integer"), std::string::npos);
  EXPECT_NE(error_of("[run\n").find("test.toml:1: not valid TOML"), std::string::npos);
  EXPECT_NE(error_of("[agent]\ndiscriminator = true\n").find("needs exploration = \"expert\""), std::string::npos);
}

TEST(TrainConfigTest, SetOverridesDottedAndBareKeys) {
  const TrainConfig c = parse("[agent]\ngamma = 0.8\n", {"agent.gamma=0.95", "batch_size=64", "seed=7", "lanes_count=3",
                                                         "env.observation.vehicles_count=5", "time_gap=2",
                                                         "agent.exploration=expert"});
  EXPECT_EQ(c.agent.dqn.gamma, 0.95);
  EXPECT_EQ(c.agent.batch_size, 64);
  EXPECT_EQ(c.run.seed, 7u);
  EXPECT_EQ(c.env.lanes_count, 3);
  EXPECT_EQ(c.env.observation.vehicles_count, 5);
  EXPECT_EQ(c.expert.rule.time_gap, 2);
  EXPECT_TRUE(c.agent.exploration.expert);  // a bare word is a string
  EXPECT_EQ(error_of("", {"gamma"}), "--set gamma: expected key=value, e.g. agent.learning_rate=5e-4");
  // every table's keys are bare keys (seed: run is looked up before llm)
  const TrainConfig d = parse("", {"high_risk_threshold=0.8", "lambda=0.3", "temperature=0.4", "reask=false"});
  EXPECT_EQ(d.shield.high_risk_threshold, 0.8);
  EXPECT_EQ(d.memory.retrieval_options.lambda, 0.3);
  EXPECT_EQ(d.llm.temperature, 0.4);
  EXPECT_FALSE(d.expert.reask);
}

// The SARAD+ levers refuse combinations that cannot work, naming the key.
TEST(TrainConfigTest, LeverCombinationsThatCannotWorkAreNamed) {
  EXPECT_NE(error_of("[agent]\nmargin_weight = 1.0\n").find("[agent] margin_weight > 0 needs exploration = \"expert\""), std::string::npos);
  EXPECT_NE(error_of("[agent]\nrisk_shaping = 0.5\n").find("[agent] risk_shaping > 0 needs a [shield]"), std::string::npos);
  EXPECT_EQ(error_of("[agent]\nrisk_shaping = -1.0\n"), "test.toml: [agent] risk_shaping: must be >= 0");
  EXPECT_NE(error_of("[shield]\nthreshold = 0.7\nthreshold_final = 0.6\n").find("[shield] threshold_final: anneals from threshold up"),
            std::string::npos);
  EXPECT_NE(error_of("[agent]\nn_step = 0\n").find("[agent] n_step: must be in [1, 10]"), std::string::npos);
  EXPECT_NE(error_of("[shield]\npenalty_share = 0.25\n").find("[shield] penalty_share > 0 needs penalize_proposals = true"),
            std::string::npos);
  EXPECT_NE(error_of("[shield]\nmode = \"all\"\npredictor = \"m.bin\"\npenalize_proposals = true\npenalty_share = 1.0\n")
                .find("[shield] penalty_share: must be below 1"),
            std::string::npos);
}

// Each learner's keys stay in its own table, and PPO's rounds and
// minibatches must fit; each error is one line naming the key.
TEST(TrainConfigTest, PpoConfigErrorsNameTheKey) {
  EXPECT_EQ(error_of("[algorithm]\nn_steps = 64\n"),
            "test.toml: [algorithm] n_steps: a PPO key, but name = \"dqn\" (DQN's keys are [agent]'s)");
  EXPECT_EQ(error_of("[algorithm]\nname = \"ppo\"\n[agent]\ngamma = 0.9\n"),
            "test.toml: [agent] gamma: a DQN key, but [algorithm] name = \"ppo\" (PPO's keys are [algorithm]'s)");
  EXPECT_EQ(error_of("[algorithm]\nname = \"ppo\"\nn_steps = 100\nbatch_size = 64\n[run]\nn_envs = 2\n"),
            "test.toml: [algorithm] batch_size: must divide n_steps * n_envs (100 * 2 = 200), got 64");
  EXPECT_EQ(error_of("[algorithm]\nname = \"ppo\"\nn_steps = 64\n[run]\nn_envs = 16\ntotal_timesteps = 3000\n"),
            "test.toml: [run] total_timesteps: PPO steps every env each round: must be a multiple of n_envs (16), got 3000");
  EXPECT_EQ(error_of("[algorithm]\nname = \"ppo\"\n[shield]\nmode = \"all\"\npredictor = \"m.bin\"\npenalize_proposals = true\n"),
            "test.toml: [shield] penalize_proposals: DQN only (penalty transitions enter its replay buffer), but [algorithm] name = \"ppo\"");
  // PPO's teacher: the rule expert or the planner, and only with bc_coef > 0
  const std::string ppo = "[algorithm]\nname = \"ppo\"\n";
  EXPECT_EQ(error_of(ppo + "[expert]\nkind = \"planner\"\n"),
            "test.toml: [expert] kind: \"planner\" teaches DAgger or PPO's bc_coef only ([algorithm] name = \"dagger\", or \"ppo\" with bc_coef > 0)");
  EXPECT_EQ(error_of(ppo + "bc_coef = 1.0\n[expert]\nkind = \"llm\"\n[llm]\nmodel = \"m\"\n"),
            "test.toml: [algorithm] bc_coef: PPO asks its teacher at every step: [expert] kind = \"rule\" or \"planner\", not \"llm\"");
  EXPECT_EQ(error_of(ppo + "bc_coef = -1.0\n"), "test.toml: [algorithm] bc_coef: must be >= 0, got -1.000000");
  EXPECT_TRUE(parse(ppo + "bc_coef = 0.5\n[expert]\nkind = \"planner\"\n").asks_expert());
  EXPECT_EQ(error_of(ppo + "bc_label = 4\n"), "test.toml: [algorithm] bc_label: weighs the teacher's labels, but bc_coef = 0 asks no teacher");
  EXPECT_EQ(error_of(ppo + "bc_coef = 1.0\nbc_label = 5\n"), "test.toml: [algorithm] bc_label: action 5, but the env has 5 actions");
  EXPECT_EQ(parse(ppo + "bc_coef = 1.0\nbc_label = 4\nbc_label_coef = 2.0\n").algorithm.ppo.bc_label_coef, 2.0);
  EXPECT_EQ(error_of(ppo + "bc_coef = 1.0\nbc_coef_final = 0.5\n"),
            "test.toml: [algorithm] bc_coef_final: the linear schedule's end, but bc_coef_schedule = \"constant\"");
  // the env: Kinematics rows and discrete actions for the learners, the five meta-actions for an expert
  EXPECT_EQ(error_of(ppo + "[env]\npreset = \"two-way-v0\"\n"),
            "test.toml: [env.observation] type: the learners read Kinematics rows: \"Kinematics\" or \"ExitObservation\"");
  EXPECT_EQ(error_of(ppo + "[env.action]\ntype = \"ContinuousAction\"\n"),
            "test.toml: [env.action] type: the learners choose discrete actions: \"DiscreteMetaAction\" or \"DiscreteAction\"");
  EXPECT_EQ(error_of(ppo + "bc_coef = 1.0\n[env]\npreset = \"intersection-v0\"\n"),
            "test.toml: [env.action] type: an expert decides among DiscreteMetaAction's five meta-actions, but this env has 3 DiscreteMetaAction actions");
  EXPECT_EQ(parse(ppo + "[env]\npreset = \"intersection-v0\"\n").env.scenario, sim::Scenario::kIntersection);
  EXPECT_FALSE(parse(ppo).asks_expert());
  EXPECT_EQ(error_of("[algorithm]\nname = \"a2c\"\n"), "test.toml: [algorithm] name: expected \"dqn\", \"ppo\" or \"dagger\", got \"a2c\"");
  // a bare key goes to [algorithm] when the config names PPO, to [agent] otherwise
  EXPECT_EQ(parse("[algorithm]\nname = \"ppo\"\n", {"gamma=0.8"}).algorithm.ppo.gamma, 0.8);
  EXPECT_EQ(parse("", {"gamma=0.8"}).agent.dqn.gamma, 0.8);
  // a DQN run's config.toml has no [algorithm] table: it reads as before PPO
  EXPECT_EQ(to_toml(parse("")).find("[algorithm]"), std::string::npos);
  EXPECT_EQ(parse(to_toml(parse("[algorithm]\nname = \"ppo\"\nclip_range_vf = 0.3\n"))).algorithm.ppo.clip_range_vf, 0.3);
}

TEST(TrainConfigTest, DaggerConfigErrorsNameTheKey) {
  const std::string dagger = "[algorithm]\nname = \"dagger\"\n";
  EXPECT_EQ(error_of(dagger + "[dagger]\nregret_weight = 1.0\n"),
            "test.toml: [dagger] regret_weight: needs a teacher with action values: [expert] kind = \"planner\"");
  EXPECT_EQ(error_of(dagger + "[dagger]\nregret_weight = -0.5\n"), "test.toml: [dagger] regret_weight: must be >= 0, got -0.500000");
  EXPECT_EQ(parse(dagger + "[dagger]\nregret_weight = 2.0\n[expert]\nkind = \"planner\"\n").algorithm.dagger.regret_weight, 2.0);
}

// Every declared key, set at once to a valid value other than its default,
// is read, written to config.toml as set, and read back the same: DQN's
// with every table but [algorithm], PPO's (its example name is "ppo") alone.
// Every key set to its example, written out and read back as set: PPO's
// [algorithm] keys, DAgger's [dagger] keys, and with DQN every other table.
class EveryKeyTest : public ::testing::TestWithParam<AlgorithmName> {};

TEST_P(EveryKeyTest, SetToANonDefaultValueRoundTrips) {
  const AlgorithmName learner = GetParam();
  const auto tested = [learner](const ConfigKeyInfo& k) {
    if (k.table == "dagger") return learner == AlgorithmName::kDagger;
    if (k.table == "algorithm") return learner == AlgorithmName::kPpo;
    return learner == AlgorithmName::kDqn;
  };
  std::map<std::string, std::string> tables;
  for (const ConfigKeyInfo& k : config_keys()) {
    ASSERT_NE(k.example_toml, k.default_toml) << k.table << "." << k.key;
    if (tested(k)) tables[k.table] += k.key + " = " + k.example_toml + "\n";
  }
  if (learner == AlgorithmName::kDagger) {
    tables["algorithm"] = "name = \"dagger\"\n";
    tables["expert"] = "kind = \"planner\"\n";  // the teacher regret_weight needs
  }
  std::string text;
  for (const auto& [table, lines] : tables) text += "[" + table + "]\n" + lines;
  const std::string written = to_toml(parse(text));
  EXPECT_EQ(to_toml(parse(written)), written);
  const toml::table resolved = toml::parse(written);
  EXPECT_EQ(resolved.contains("agent"), learner == AlgorithmName::kDqn);  // the other learners' tables are not written
  EXPECT_EQ(resolved.contains("algorithm"), learner != AlgorithmName::kDqn);
  EXPECT_EQ(resolved.contains("dagger"), learner == AlgorithmName::kDagger);
  const auto formatted = [](const toml::node& n) {  // the value's TOML, inline tables as plain ones
    toml::table holder{{"v", n}};
    if (toml::table* t = holder["v"].as_table()) t->is_inline(false);
    std::ostringstream out;
    out << toml::toml_formatter(holder);
    return out.str();
  };
  for (const ConfigKeyInfo& k : config_keys()) {
    if (!tested(k)) continue;
    const toml::node* got = resolved[k.table][k.key].node();
    ASSERT_NE(got, nullptr) << k.table << "." << k.key << " is not written";
    const toml::table example = toml::parse("v = " + k.example_toml);
    EXPECT_EQ(formatted(*got), formatted(*example["v"].node())) << k.table << "." << k.key;
  }
}

INSTANTIATE_TEST_SUITE_P(Learners, EveryKeyTest,
                         ::testing::Values(AlgorithmName::kDqn, AlgorithmName::kPpo, AlgorithmName::kDagger),
                         [](const auto& info) { return std::string(algorithm_name(info.param)); });

// The key tables as the docs page shows them: a "|" inside a meaning (e.g.
// "P(collision | s, a)") is escaped, else Markdown ends the cell there.
std::string docs_tables(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.rfind("| `", 0) == 0 && line.size() > 4) {  // | `key` | `default` | meaning |
      size_t cell = 0;
      for (int separators = 0; separators < 2 && cell != std::string::npos; ++separators)
        cell = line.find(" | ", cell + 1);
      if (cell != std::string::npos) {
        std::string meaning = line.substr(cell + 3, line.size() - 2 - (cell + 3));
        for (size_t at = meaning.find('|'); at != std::string::npos; at = meaning.find('|', at + 2))
          meaning.insert(at, "\\");
        line = line.substr(0, cell + 3) + meaning + " |";
      }
    }
    out += line + "\n";
  }
  return out;
}

// The configuration tables of docs/training.md are generated from the key
// tables (SARAD_UPDATE_DOCS=1 rewrites them after a change of a key).
TEST(TrainConfigTest, TheDocsTablesAreTheKeyTables) {
  const std::string path = std::string(SARAD_SOURCE) + "/docs/training.md";
  const std::string page = testing::read_text(path);
  const std::string begin = "<!-- config-keys: generated from src/train/config.cpp -->\n", end = "<!-- /config-keys -->";
  const size_t from = page.find(begin), to = page.find(end);
  ASSERT_NE(from, std::string::npos) << path << " has no config-keys markers";
  ASSERT_NE(to, std::string::npos) << path << " has no config-keys end marker";
  const std::string generated = docs_tables(config_reference_markdown());
  if (std::getenv("SARAD_UPDATE_DOCS")) {
    write_file_atomic(path, page.substr(0, from + begin.size()) + generated + page.substr(to));
    return;
  }
  EXPECT_EQ(page.substr(from + begin.size(), to - from - begin.size()), generated)
      << "docs/training.md's configuration tables differ from the key tables; run the test with SARAD_UPDATE_DOCS=1";
}

TEST(TrainConfigTest, ResolvedTomlRoundTrips) {
  const TrainConfig c = parse(
      "[env]\npreset = 'highway-fast-v0'\nvehicles_count = 7\n[agent]\ndouble_q = true\nexploration = 'expert'\n"
      "expert_final_eps = 0.01\ndiscriminator = true\n[expert]\nmin_gap = 12.5\n");
  const std::string text = to_toml(c);
  const TrainConfig again = parse(text);
  EXPECT_EQ(to_toml(again), text);
  EXPECT_EQ(again.env.simulation_frequency, 5);
  EXPECT_FALSE(again.env.npc_collisions);
  EXPECT_EQ(again.env.vehicles_count, 7);
  EXPECT_TRUE(again.agent.dqn.double_q);
  EXPECT_TRUE(again.agent.exploration.expert);
  EXPECT_EQ(again.agent.exploration.expert_final_eps, 0.01);
  EXPECT_TRUE(again.agent.discriminator);
  EXPECT_EQ(again.expert.rule.min_gap, 12.5);
  EXPECT_NE(text.find("learning_rate = 0.0001"), std::string::npos);
}

// A resume compares the config it is given with the checkpoint's: every
// changed key is named with both values, but for those a resume may change.
TEST(TrainConfigTest, ChangedKeysAreNamedButThoseAResumeMayChange) {
  const std::string before = to_toml(parse(""));
  EXPECT_TRUE(changed_config_keys(before, before).empty());
  EXPECT_TRUE(changed_config_keys(before, to_toml(parse(to_toml(parse(""))))).empty()) << "the round trip changes nothing";
  const std::string after = to_toml(parse("", {"agent.gamma=0.5", "env.lanes_count=3", "agent.net_arch=[64]",
                                               "run.total_timesteps=99", "run.log_interval=7", "run.checkpoint_interval=5",
                                               "run.summary_window=9", "agent.expert_final_eps=0.1",
                                               "llm.base_url=\"http://127.0.0.1:9999/v1\""}));
  const std::vector<std::string> changed = changed_config_keys(before, after);
  ASSERT_EQ(changed.size(), 4u) << ::testing::PrintToString(changed);
  EXPECT_EQ(changed[0], "agent.gamma (0.9 -> 0.5)");
  EXPECT_EQ(changed[1].rfind("agent.net_arch (", 0), 0u) << changed[1];
  EXPECT_EQ(changed[2], "env.lanes_count (4 -> 3)");
  EXPECT_EQ(changed[3], "agent.expert_final_eps (unset -> 0.1)");
  // with an LLM expert the server may move (a restarted local one), the model may not
  const auto llm_run = [&](const std::string& base_url, const std::string& model) {
    return to_toml(parse("", {"expert.kind=\"llm\"", "llm.base_url=\"" + base_url + "\"", "llm.model=\"" + model + "\""}));
  };
  const std::string llm_before = llm_run("http://127.0.0.1:8080/v1", "gemma");
  EXPECT_TRUE(changed_config_keys(llm_before, llm_run("http://127.0.0.1:9999/v1", "gemma")).empty());
  const std::vector<std::string> model = changed_config_keys(llm_before, llm_run("http://127.0.0.1:8080/v1", "qwen"));
  ASSERT_EQ(model.size(), 1u) << ::testing::PrintToString(model);
  EXPECT_EQ(model[0], "llm.model ('gemma' -> 'qwen')");
  for (const char* key : {"run.total_timesteps", "run.checkpoint_interval", "run.log_interval", "run.summary_window",
                          "llm.decision_log", "llm.base_url", "llm.read_timeout_s"})
    EXPECT_NE(std::find(keys_resume_may_change().begin(), keys_resume_may_change().end(), key), keys_resume_may_change().end()) << key;
  EXPECT_THROW(changed_config_keys("not = [toml", before), InputError);
}

// The one rule of sarad-dlh's name (train and experiment): without an LLM
// predictor it is named by its predictor file; with one it is sarad-dlh.
TEST(TrainConfigTest, SaradDlhWithoutAnLlmPredictorIsNamedByItsPredictor) {
  const std::string dlh_path = std::string(SARAD_SOURCE) + "/configs/sarad-dlh.toml";
  EXPECT_EQ(variant_of(dlh_path), "sarad-dlh");
  EXPECT_EQ(variant_of(""), "dqn");
  const TrainConfig dlh = load_train_config(dlh_path, {});
  const VariantName offline = variant_name("sarad-dlh", dlh);
  EXPECT_EQ(offline.name, "sarad-dnh");
  EXPECT_NE(offline.note.find("sarad-dlh without an LLM predictor: the neural predictor"), std::string::npos) << offline.note;
  TrainConfig online = dlh;
  online.shield.llm_predictor = true;
  EXPECT_EQ(variant_name("sarad-dlh", online).name, "sarad-dlh");
  EXPECT_EQ(variant_name("sarad-dlh", online).note, "");
  TrainConfig gbdt = dlh;
  gbdt.shield.predictor_kind = safety::PredictorKind::kGbdtLr;
  EXPECT_EQ(variant_name("sarad-dlh", gbdt).name, "sarad-dgh");
  EXPECT_EQ(variant_name("sarad-dgh", load_train_config(std::string(SARAD_SOURCE) + "/configs/sarad-dgh.toml", {})).name, "sarad-dgh");
  EXPECT_EQ(variant_name("dqn", parse("")).note, "");
}

TEST(TrainConfigTest, TheShieldThresholdIsANumberOrValidated) {
  const TrainConfig c = parse("[shield]\nthreshold = 'validated'\n");
  EXPECT_TRUE(c.shield.validated_threshold);
  const std::string text = to_toml(c);
  EXPECT_NE(text.find("threshold = 'validated'"), std::string::npos) << text;
  EXPECT_TRUE(parse(text).shield.validated_threshold);
  EXPECT_EQ(to_toml(parse(text)), text);
  const TrainConfig n = parse("[shield]\nthreshold = 0.8\n");
  EXPECT_FALSE(n.shield.validated_threshold);
  EXPECT_EQ(n.shield.threshold, 0.8);
  try {
    parse("[shield]\nthreshold = 'auto'\n");
    FAIL() << "accepted threshold = 'auto'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("[shield] threshold: expected a number in [0, 1] or \"validated\""), std::string::npos)
        << e.what();
  }
}

TEST(TrainConfigTest, LlmTableIsReadCheckedAndRoundTrips) {
  const std::string text =
      "[agent]\nexploration = \"expert\"\n[expert]\nkind = \"llm\"\n[run]\nn_envs = 8\n"
      "[llm]\nbase_url = \"https://dashscope.aliyuncs.com/compatible-mode/v1\"\nmodel = \"qwen-plus\"\n"
      "api_key_env = \"DASHSCOPE_API_KEY\"\nseed = 3\ncache = \"read-only\"\nextra_body = { enable_thinking = false }\n";
  const TrainConfig c = parse(text);
  EXPECT_EQ(c.llm.model, "qwen-plus");
  EXPECT_EQ(c.llm.cache_mode, llm::CacheMode::kReadOnly);
  EXPECT_EQ(*c.llm.seed, 3);
  EXPECT_EQ(c.run.n_envs, 8);
  const TrainConfig again = parse(to_toml(c));
  EXPECT_EQ(again.llm.base_url, c.llm.base_url);
  EXPECT_EQ(again.llm.extra_body_json, c.llm.extra_body_json);
  EXPECT_EQ(again.llm.api_key_env, "DASHSCOPE_API_KEY");
  EXPECT_EQ(again.expert.kind, ExpertKind::kLlm);

  EXPECT_NE(error_of("[llm]\nmodel = \"m\"\napi_key = \"sk-1\"\n").find("api_key_env"), std::string::npos);
  EXPECT_NE(error_of("[expert]\nkind = \"llm\"\n").find("[llm] table"), std::string::npos);
  EXPECT_NE(error_of("[llm]\nmodel = \"m\"\ncache = \"sometimes\"\n").find("[llm] cache"), std::string::npos);
  EXPECT_NE(error_of("[llm]\nmodle = \"m\"\n").find("did you mean"), std::string::npos);
  EXPECT_NE(error_of("[run]\nn_envs = 0\n").find("n_envs"), std::string::npos);
}


// Defaults are declared once, in the options headers: an empty config holds,
// key by key, the value of its module's default-constructed options struct,
// and config_keys() (the docs' tables) gives that value. A default repeated
// elsewhere (a member initializer in config.h, a value set while parsing)
// shows here.
TEST(TrainConfigTest, EveryDefaultIsItsOptionsStructsOwn) {
  const TrainConfig parsed = parse("");
  const auto documented = [](const std::string& table, const std::string& key) {
    for (const ConfigKeyInfo& k : config_keys()) {
      if (k.table == table && k.key == key) return k.default_toml;
    }
    return std::string("(not a key)");
  };
  const auto check = [&](const std::string& table, const auto& keys, const auto& in_config, const auto& fresh) {
    const toml::table written = write_table(fresh, keys);
    for (const auto& k : keys) {
      EXPECT_TRUE(k.get(in_config) == k.get(fresh)) << table << "." << k.name << ": the config's default is not the struct's";
      const toml::node* value = written.get(k.name);
      EXPECT_EQ(documented(table, k.name), value ? toml_text(*value) : "") << table << "." << k.name;
    }
  };
  check("agent", rl::dqn_learner_keys(), static_cast<const rl::DqnLearnerOptions&>(parsed.agent), rl::DqnLearnerOptions{});
  check("agent", imitation::discriminator_keys(), parsed.agent.discriminator_options, imitation::DiscriminatorOptions{});
  check("algorithm", rl::ppo_keys(), parsed.algorithm.ppo, rl::PpoOptions{});
  check("expert", expert::rule_expert_keys(), parsed.expert.rule, expert::RuleExpertOptions{});
  check("memory", memory::retrieval_keys(), parsed.memory.retrieval_options, memory::RetrievalOptions{});
  check("shield", safety::shield_keys(), parsed.shield, safety::ShieldOptions{});
  check("llm", llm::settings_keys(), parsed.llm, llm::Settings{});
}

}  // namespace
}  // namespace sarad::train
