// The collision dataset, the predictors, their report and the shield.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "llm/client.h"
#include "rl/replay_buffer.h"
#include "safety/dataset.h"
#include "safety/fit.h"
#include "safety/gbdt_lr.h"
#include "safety/metrics.h"
#include "safety/shield.h"
#include "safety/shielded_policy.h"
#include "sim/scene.h"
#include "support/openai_stub.h"
#include "test_util.h"
#include "train/metrics.h"
#include "train/policy_registry.h"
#include "train/trainer.h"

namespace sarad::safety {
namespace {

using nlohmann::json;
using testing::TempDir;

// The collision dataset's behaviour, from the registry.
policy::Factory mixed_policy() {
  train::PolicyOptions o;
  o.policy = "mixed";
  sim::EnvConfig unused;
  return train::policy_factory(o, &unused);
}

// One small dataset and a GBDT+LR fitted on it, shared by the tests.
class SafetyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    CollectOptions o;
    o.per_class = 1500;
    o.seed = 3;
    o.keep_scene_text = true;
    dataset_ = new Dataset(collect(sim::make_preset("sarad"), o, mixed_policy()));
    save_dataset(*dataset_, dir_->path() + "/data");
    report_ = new json(json::parse(fit_predictor(*dataset_, FitOptions{}, model_path(), mixed_policy())));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete dataset_;
    delete dir_;
  }
  static std::string model_path() { return dir_->path() + "/gbdt-lr.bin"; }

  static TempDir* dir_;
  static Dataset* dataset_;
  static json* report_;
};
TempDir* SafetyTest::dir_ = nullptr;
Dataset* SafetyTest::dataset_ = nullptr;
json* SafetyTest::report_ = nullptr;

TEST(DatasetLabels, TheLastThreeStepsOfRef4AreRisky) {
  // ref4: highway-v0, seed 1, FASTER twice then IDLE until the crash
  const std::vector<std::string> lines = testing::read_lines(testing::data_path("highway-env/ref4_highway-v0_seed1_crash_frames.jsonl"));
  const std::vector<int> actions = json::parse(lines.front())["actions"].get<std::vector<int>>();
  sim::HighwayEnv env(sim::make_preset("highway-v0"));
  env.reset(1);
  int steps = 0;
  bool crashed = false;
  for (int a : actions) {
    ++steps;
    const sim::StepResult& r = env.step(a);
    if (r.terminated || r.truncated) {
      crashed = r.crashed;
      break;
    }
  }
  ASSERT_TRUE(crashed);
  const std::vector<uint8_t> labels = label_steps(steps, crashed, 3);
  for (int k = 0; k < steps; ++k) EXPECT_EQ(labels[static_cast<size_t>(k)], k >= steps - 3 ? 1 : 0) << "step " << k;
  EXPECT_EQ(label_steps(steps, false, 3), std::vector<uint8_t>(static_cast<size_t>(steps), 0));
  EXPECT_EQ(label_steps(2, true, 3), (std::vector<uint8_t>{1, 1}));
}

TEST_F(SafetyTest, ClassesAreBalancedAndNoEpisodeFeedsTwoSplits) {
  const Dataset& d = *dataset_;
  ASSERT_EQ(d.size(), 3000u);
  EXPECT_EQ(std::count(d.label.begin(), d.label.end(), 1), 1500);
  std::map<int64_t, Split> split_of_episode;
  for (size_t i = 0; i < d.size(); ++i) {
    const auto [it, fresh] = split_of_episode.emplace(d.episode[i], d.split[i]);
    EXPECT_EQ(it->second, d.split[i]) << "episode " << d.episode[i];
    EXPECT_EQ(d.state_index[i] >= 0, d.split[i] == Split::kTest);
  }
  for (Split s : {Split::kTrain, Split::kValidation, Split::kTest}) EXPECT_FALSE(d.rows_of(s).empty());
  // the same dataset from one thread, and from the file
  CollectOptions o;
  o.per_class = 1500;
  o.seed = 3;
  o.threads = 1;
  const Dataset again = collect(sim::make_preset("sarad"), o, mixed_policy());
  EXPECT_EQ(again.x, d.x);
  EXPECT_EQ(again.label, d.label);
  const Dataset loaded = load_dataset(dir_->path() + "/data");
  EXPECT_EQ(loaded.x, d.x);
  EXPECT_EQ(loaded.episode, d.episode);
  EXPECT_EQ(loaded.states.size(), d.states.size());
  EXPECT_TRUE(std::filesystem::exists(dir_->path() + "/data/samples.csv"));
}

// The same collection is the same file, byte for byte: nothing of a
// struct's padding (a vehicle's, the generator's) reaches it.
TEST_F(SafetyTest, TheSameDatasetIsTheSameFileByteForByte) {
  save_dataset(*dataset_, dir_->path() + "/again");
  EXPECT_EQ(testing::read_text(dir_->path() + "/again/dataset.bin"), testing::read_text(dir_->path() + "/data/dataset.bin"));
  CollectOptions o;
  o.per_class = 200;
  o.seed = 13;
  save_dataset(collect(sim::make_preset("sarad"), o, mixed_policy()), dir_->path() + "/small-a");
  save_dataset(collect(sim::make_preset("sarad"), o, mixed_policy()), dir_->path() + "/small-b");
  EXPECT_EQ(testing::read_text(dir_->path() + "/small-a/dataset.bin"), testing::read_text(dir_->path() + "/small-b/dataset.bin"));
}

TEST_F(SafetyTest, NativeTreeWalkEqualsXgboostsLeafPrediction) {
  const auto model = load_predictor(model_path(), sim::make_preset("sarad"));
  const auto& gbdt = dynamic_cast<const GbdtLr&>(*model);
  const size_t rows = 1000;
  const std::vector<int32_t> expected = xgboost_leaf_nodes(gbdt.xgboost_json(), dataset_->x.data(), rows, dataset_->feature_count);
  const std::vector<float> margins = xgboost_margins(gbdt.xgboost_json(), dataset_->x.data(), rows, dataset_->feature_count);
  const size_t trees = gbdt.trees().size();
  ASSERT_EQ(expected.size(), rows * trees);
  std::vector<int32_t> nodes(trees);
  for (size_t r = 0; r < rows; ++r) {
    gbdt.leaf_nodes(dataset_->row(r), nodes.data());
    for (size_t t = 0; t < trees; ++t) ASSERT_EQ(nodes[t], expected[r * trees + t]) << "row " << r << " tree " << t;
    EXPECT_NEAR(gbdt.tree_margin(dataset_->row(r)), margins[r], 1e-4);
  }
}

TEST_F(SafetyTest, GbdtLrBeatsTheTimeToCollisionRule) {
  const json& r = *report_;
  EXPECT_GT(r["model"]["roc_auc"].get<double>(), r["baselines"]["time_to_collision"]["roc_auc"].get<double>());
  EXPECT_GT(r["model"]["roc_auc"].get<double>(), 0.8);
  for (const char* key : {"roc_auc", "pr_auc", "recall_at_1pct_fpr", "recall_at_5pct_fpr", "brier", "threshold"})
    EXPECT_TRUE(r["model"].contains(key)) << key;
  EXPECT_TRUE(r["baselines"]["label_oracle"].is_object());
  EXPECT_EQ(r["rows"]["test"].get<size_t>(), dataset_->rows_of(Split::kTest).size());
}

TEST(SafetyMetrics, AgainstHandComputedValues) {
  const std::vector<double> s = {0.9, 0.8, 0.7, 0.6, 0.5, 0.4};
  const std::vector<uint8_t> y = {1, 0, 1, 1, 0, 0};
  EXPECT_NEAR(roc_auc(s, y), 7.0 / 9.0, 1e-12);  // 7 of 9 positive-negative pairs ordered
  EXPECT_NEAR(average_precision(s, y), (1.0 + 2.0 / 3 + 3.0 / 4) / 3, 1e-12);
  EXPECT_NEAR(roc_auc({0.5, 0.5}, {1, 0}), 0.5, 1e-12);
  EXPECT_EQ(threshold_at_fpr(s, y, 0.0), 0.8);  // no negative above it
  EXPECT_NEAR(recall_above(s, y, 0.8), 1.0 / 3, 1e-12);
  EXPECT_NEAR(brier({1.0, 0.0, 0.5}, {1, 1, 0}), (0 + 1 + 0.25) / 3, 1e-12);
}

// The situation of a hand-built scene (the sarad preset's road).
class Scenes {
 public:
  explicit Scenes(const std::string& json_text) : env_(sim::make_preset("sarad")) {
    env_.reset(sim::parse_scene(json_text, "test scene"));
  }
  Situation situation() const { return situation_of(env_); }
  const sim::HighwayEnv& env() const { return env_; }

 private:
  sim::HighwayEnv env_;
};

TEST_F(SafetyTest, TheShieldReplacesALaneChangeIntoAnOccupiedGap) {
  ShieldOptions o;
  o.mode = ShieldMode::kAll;
  o.predictor = model_path();
  const auto shield = make_shield(o, sim::make_preset("sarad"), nullptr);
  // a car right beside the ego on the left lane
  const Scenes scene(R"({"ego": {"x": 200, "lane": 2, "speed": 25}, "others": [{"x": 201, "lane": 1, "speed": 25}, {"x": 320, "lane": 2, "speed": 25}]})");
  ASSERT_TRUE(scene.env().available_actions().contains(sim::kLaneLeft));
  const ShieldVerdict v = shield->screen(scene.situation(), sim::kLaneLeft);
  EXPECT_GT(v.risk, o.threshold);
  EXPECT_TRUE(v.intervened);
  EXPECT_NE(v.action, sim::kLaneLeft);
  // the lane change to the free right lane passes
  EXPECT_FALSE(shield->screen(scene.situation(), sim::kLaneRight).intervened);
}

TEST_F(SafetyTest, AValidatedThresholdIsThePredictorFilesOwn) {
  ShieldOptions o;
  o.mode = ShieldMode::kAll;
  o.predictor = model_path();
  o.validated_threshold = true;
  const sim::EnvConfig env = sim::make_preset("sarad");
  const double stored = load_predictor(model_path(), env)->threshold();
  EXPECT_EQ(stored, (*report_)["model"]["threshold"].get<double>());
  EXPECT_NE(stored, o.threshold);
  EXPECT_EQ(make_shield(o, env, nullptr)->options().threshold, stored);
  o.validated_threshold = false;
  EXPECT_EQ(make_shield(o, env, nullptr)->options().threshold, 0.5);
}

TEST_F(SafetyTest, ThePredictorKindComesFromTheConfigAndIsChecked) {
  ShieldOptions o;
  o.mode = ShieldMode::kAll;
  o.predictor = model_path();
  EXPECT_EQ(predictor_file_kind(model_path()), PredictorKind::kGbdtLr);
  o.predictor_kind = PredictorKind::kNeural;
  try {
    make_shield(o, sim::make_preset("sarad"), nullptr);
    FAIL() << "a gbdt-lr file served as a neural predictor";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds a gbdt-lr predictor; [shield] predictor_kind is neural"), std::string::npos)
        << e.what();
  }
}

TEST_F(SafetyTest, TheShieldBrakesInsteadOfSpeedingIntoACloseLeader) {
  ShieldOptions o;
  o.mode = ShieldMode::kAll;
  o.predictor = model_path();
  const auto shield = make_shield(o, sim::make_preset("sarad"), nullptr);
  const Scenes scene(R"({"ego": {"x": 200, "lane": 1, "speed": 30}, "others": [{"x": 212, "lane": 1, "speed": 20}]})");
  const ShieldVerdict v = shield->screen(scene.situation(), sim::kFaster);
  EXPECT_TRUE(v.intervened);
  EXPECT_EQ(v.action, sim::kSlower);
  EXPECT_EQ(v.reason, ShieldReason::kEmergencyBraking);
  EXPECT_STREQ(shield_reason_name(v.reason), "emergency braking");
  EXPECT_EQ(shield->stats().emergency_braking, 1);
  EXPECT_NEAR(min_safe_distance(30, 30, o), 32, 1e-9);  // 15 + 90 - 75 + 2
}

// A policy that always proposes one action.
struct Always final : policy::Policy {
  explicit Always(int action) : action(action) {}
  policy::Decision decide(const sim::HighwayEnv&) override {
    policy::Decision d;
    d.action = action;
    d.source = "agent";
    d.note = "inner";
    return d;
  }
  int action;
};

TEST_F(SafetyTest, TheShieldedPolicyReplacesARiskyDecisionAndKeepsASafeOne) {
  ShieldOptions o;
  o.mode = ShieldMode::kAll;
  o.predictor = model_path();
  const std::shared_ptr<Shield> shield = make_shield(o, sim::make_preset("sarad"), nullptr);
  const Scenes scene(R"({"ego": {"x": 200, "lane": 1, "speed": 30}, "others": [{"x": 212, "lane": 1, "speed": 20}]})");
  ShieldedPolicy risky(std::make_unique<Always>(sim::kFaster), shield);
  const policy::Decision replaced = risky.decide(scene.env());
  EXPECT_EQ(replaced.action, sim::kSlower);
  EXPECT_EQ(replaced.proposed, sim::kFaster);
  EXPECT_EQ(replaced.source, "shield");
  EXPECT_EQ(replaced.note, "emergency braking");
  EXPECT_GT(replaced.risk, o.threshold);
  // far from everyone, the inner decision passes with its risk attached
  const Scenes free_road(R"({"ego": {"x": 200, "lane": 1, "speed": 25}, "others": [{"x": 400, "lane": 3, "speed": 25}]})");
  ShieldedPolicy safe(std::make_unique<Always>(sim::kIdle), shield);
  const policy::Decision kept = safe.decide(free_road.env());
  EXPECT_EQ(kept.action, sim::kIdle);
  EXPECT_EQ(kept.proposed, -1);
  EXPECT_EQ(kept.source, "agent");
  EXPECT_EQ(kept.note, "inner");
  EXPECT_LE(kept.risk, o.threshold);
  EXPECT_EQ(shield->stats().emergency_braking, 1);
}

TEST_F(SafetyTest, MissingOrCorruptPredictorFilesAreClearErrors) {
  const sim::EnvConfig config = sim::make_preset("sarad");
  EXPECT_THROW(load_predictor(dir_->path() + "/none.bin", config), InputError);
  const std::string corrupt = dir_->path() + "/corrupt.bin";
  std::string bytes = testing::read_text(model_path());
  bytes.resize(bytes.size() / 2);
  std::ofstream(corrupt, std::ios::binary) << bytes;
  try {
    load_predictor(corrupt, config);
    FAIL() << "a truncated predictor loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(corrupt), std::string::npos);
  }
  EXPECT_THROW(load_predictor(model_path(), sim::make_preset("highway-v0")), InputError);  // another observation
  testing::expect_input_error({"eval", "--policy", "rule", "--episodes", "1", "--shield", "all", "--predictor", corrupt},
                              "corrupt");
  testing::expect_input_error({"eval", "--policy", "rule", "--shield", "all"}, "--predictor");
}

TEST_F(SafetyTest, TheLlmPredictorReadsLogprobsAndFallsBackOnErrors) {
  testing::StubServer server;
  server.script({{200, testing::chat_reply_with_logprobs("yes", {{"yes", std::log(0.6)}, {"no", std::log(0.3)}, {"No", std::log(0.1)}}), "", 0, false},
                 {500, testing::error_reply("InternalError", "down"), "", 0, false}});
  llm::Settings s;
  s.base_url = server.base_url();
  s.model = "chat";
  s.predictor_model = "collision";
  s.cache_mode = llm::CacheMode::kOff;
  s.max_retries = 0;
  const sim::EnvConfig config = sim::make_preset("sarad");
  const auto predictor = make_llm_predictor(s, model_path(), config);
  const Scenes scene(R"({"ego": {"x": 200, "lane": 1, "speed": 30}, "others": [{"x": 212, "lane": 1, "speed": 20}]})");
  EXPECT_NEAR(predictor->risk(scene.situation(), sim::kFaster), 0.6, 1e-12);
  const json request = json::parse(server.bodies().at(0));
  EXPECT_EQ(request["model"], "collision");
  EXPECT_EQ(request["max_tokens"], 1);
  EXPECT_NE(request["messages"][1]["content"].get<std::string>().find("Proposed action: FASTER"), std::string::npos);
  const double fallback = load_predictor(model_path(), config)->risk(scene.situation(), sim::kFaster);
  EXPECT_DOUBLE_EQ(predictor->risk(scene.situation(), sim::kFaster), fallback);
  EXPECT_EQ(predictor->fallbacks(), 1);
}

TEST_F(SafetyTest, TheLlmPredictorAsksAPretrainedModelThroughCompletions) {
  testing::StubServer server;
  server.set_responder([](const std::string& path, const json& request) {
    EXPECT_EQ(path, "/v1/completions");
    const std::string prompt = request["prompt"];
    EXPECT_EQ(prompt.rfind("\nAnswer:"), prompt.size() - 8);  // the question's answer comes next
    EXPECT_NE(prompt.find("Proposed action: FASTER"), std::string::npos);
    EXPECT_EQ(request["logprobs"], 20);
    const json body = {{"model", "collision"},
                       {"choices", {{{"text", " Yes"}, {"finish_reason", "length"},
                                     {"logprobs", {{"tokens", {" Yes"}}, {"token_logprobs", {std::log(0.5)}},
                                                   {"top_logprobs", {{{" Yes", std::log(0.5)}, {" no", std::log(0.25)}, {" The", std::log(0.2)}}}}}}}}}};
    return testing::StubReply{200, body.dump(), "", 0, false};
  });
  llm::Settings s;
  s.base_url = server.base_url();
  s.model = "chat";
  s.predictor_model = "collision";
  s.predictor_endpoint = llm::PredictorEndpoint::kCompletions;
  s.cache_mode = llm::CacheMode::kOff;
  const auto predictor = make_llm_predictor(s, model_path(), sim::make_preset("sarad"));
  const Scenes scene(R"({"ego": {"x": 200, "lane": 1, "speed": 30}, "others": [{"x": 212, "lane": 1, "speed": 20}]})");
  EXPECT_NEAR(predictor->risk(scene.situation(), sim::kFaster), 0.5 / 0.75, 1e-12);  // yes against no
  EXPECT_EQ(predictor->fallbacks(), 0);
}

TEST_F(SafetyTest, TheLlamaFactoryExportRegistersItsDataset) {
  const std::string out = dir_->path() + "/llama-factory";
  export_llama_factory(*dataset_, out);
  const json info = json::parse(testing::read_text(out + "/dataset_info.json"));
  ASSERT_TRUE(info.contains("sarad_collision"));
  EXPECT_EQ(info["sarad_collision"]["formatting"], "alpaca");
  const std::string file = out + "/" + info["sarad_collision"]["file_name"].get<std::string>();
  const std::vector<std::string> rows = testing::read_lines(file);
  EXPECT_EQ(rows.size(), dataset_->rows_of(Split::kTrain).size());
  for (const std::string& line : rows) {
    const json row = json::parse(line);
    EXPECT_EQ(row["instruction"], kCollisionQuestion);
    EXPECT_TRUE(row["output"] == "yes" || row["output"] == "no");
    EXPECT_NE(row["input"].get<std::string>().find("Proposed action:"), std::string::npos);
  }
  const std::string yaml = testing::read_text(out + "/lora_sft.yaml");
  for (const char* key : {"lora_rank: 8", "learning_rate: 5.0e-5", "lr_scheduler_type: cosine", "num_train_epochs: 5.0",
                          "fp16: true", "model_name_or_path: Qwen/Qwen3-0.6B", "dataset: sarad_collision"})
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
}

// A 400-step DQN run behind the shield: its interventions (shield.jsonl
// lines) and the replay buffer of its last checkpoint.
struct ShieldedRun {
  std::string dir;
  std::vector<std::string> interventions;
  std::unique_ptr<rl::ReplayBuffer> replay;
};

ShieldedRun train_shielded(const std::string& dir, const std::string& predictor, const std::vector<std::string>& extra_sets) {
  std::vector<std::string> args = {"train", "--config", std::string(SARAD_SOURCE) + "/configs/dqn.toml", "--steps", "400",
                                   "--out", dir, "--set", "shield.mode=\"all\"", "--set",
                                   "shield.predictor=\"" + predictor + "\""};
  for (const std::string& set : extra_sets) args.insert(args.end(), {"--set", set});
  const testing::RunResult r = testing::run_sarad(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ShieldedRun run{dir, testing::read_lines(dir + "/shield.jsonl"), std::make_unique<rl::ReplayBuffer>(15000, 40)};
  const Sections s = read_sections(dir + "/checkpoints/latest.ckpt", "SARADCKPT");
  std::istringstream in(s.at("replay.v2"));
  run.replay->load(in);
  return run;
}

TEST_F(SafetyTest, TheReplayBufferStoresTheShieldsExecutedAction) {
  const ShieldedRun run = train_shielded(dir_->path() + "/run", model_path(), {});
  ASSERT_FALSE(run.interventions.empty());
  ASSERT_EQ(run.replay->size(), 400);
  for (const std::string& line : run.interventions) {
    const json j = json::parse(line);
    const int index = j["step"].get<int>() - 1;  // one transition per step, none overwritten yet
    EXPECT_EQ(run.replay->action_at(index), j["executed"].get<int>()) << line;
    EXPECT_NE(j["executed"], j["proposed"]);
  }
  const json summary = json::parse(testing::read_text(run.dir + "/summary.json"));
  EXPECT_EQ(summary["shield"]["interventions"].get<size_t>(), run.interventions.size());
  EXPECT_GT(summary["shield"]["predictor_latency_us_p50"].get<double>(), 0);
}

// With the default penalty_reward (0) and a lower one.
class PenaltyTransitionTest : public SafetyTest, public ::testing::WithParamInterface<float> {};

TEST_P(PenaltyTransitionTest, PenalizedProposalsGoToTheReplayBufferBeforeTheExecutedAction) {
  const float penalty = GetParam();
  const ShieldedRun run = train_shielded(dir_->path() + "/run-penalized" + std::to_string(penalty), model_path(),
                                         {"shield.penalize_proposals=true", "shield.penalty_reward=" + std::to_string(penalty)});
  ASSERT_FALSE(run.interventions.empty());
  const rl::ReplayBuffer& replay = *run.replay;
  ASSERT_EQ(replay.size(), 400 + static_cast<int>(run.interventions.size()));
  int index = 0, step = 0;  // walk the buffer: one transition per step, a penalty before each replaced one
  for (const std::string& line : run.interventions) {
    const json j = json::parse(line);
    index += j["step"].get<int>() - 1 - step;
    step = j["step"].get<int>();
    EXPECT_EQ(replay.action_at(index), j["proposed"].get<int>()) << line;
    EXPECT_EQ(replay.source_at(index), rl::ActionSource::kShield);
    EXPECT_EQ(replay.reward_at(index), penalty);
    EXPECT_TRUE(replay.terminated_at(index));
    EXPECT_EQ(replay.action_at(index + 1), j["executed"].get<int>()) << line;
    index += 2;
  }
}

INSTANTIATE_TEST_SUITE_P(Rewards, PenaltyTransitionTest, ::testing::Values(0.0f, -0.5f));

// penalty_share: the penalty transitions go to their own buffer, in order,
// and the replay buffer holds the executed steps alone.
TEST_F(SafetyTest, WithAPenaltyShareThePenaltiesKeepTheirOwnBuffer) {
  const ShieldedRun run = train_shielded(dir_->path() + "/run-share", model_path(),
                                         {"shield.penalize_proposals=true", "shield.penalty_reward=-0.5", "shield.penalty_share=0.25"});
  ASSERT_FALSE(run.interventions.empty());
  ASSERT_EQ(run.replay->size(), 400);
  const int capacity = static_cast<int>(std::lround(0.25 * train::load_run_config(run.dir).agent.buffer_size));
  rl::ReplayBuffer penalties(capacity, 40);
  std::istringstream in(read_sections(run.dir + "/checkpoints/latest.ckpt", "SARADCKPT").at("penalty_replay.v1"));
  penalties.load(in);
  ASSERT_EQ(penalties.size(), static_cast<int>(run.interventions.size()));
  for (int i = 0; i < penalties.size(); ++i) {
    const json j = json::parse(run.interventions[static_cast<size_t>(i)]);
    EXPECT_EQ(penalties.action_at(i), j["proposed"].get<int>()) << j;
    EXPECT_EQ(penalties.reward_at(i), -0.5f);
    EXPECT_TRUE(penalties.terminated_at(i));
    EXPECT_EQ(run.replay->action_at(j["step"].get<int>() - 1), j["executed"].get<int>()) << j;
  }
  EXPECT_EQ(json::parse(testing::read_text(run.dir + "/summary.json"))["penalty_replay_size"].get<int>(), penalties.size());
}

TEST(ThresholdScheduleTest, AnnealsFromStrictToLenientAsTheAgentsRiskFalls) {
  ShieldOptions o;
  o.threshold = 0.5;
  o.threshold_final = 0.9;
  o.risk_reference = 0.1;
  o.risk_window = 10;
  ThresholdSchedule schedule(o);
  EXPECT_DOUBLE_EQ(schedule.threshold(), 0.5);  // the agent's risk starts at the reference
  schedule.observe(0.0);                       // r = 0.1 + (0 - 0.1) / 10 = 0.09
  EXPECT_NEAR(schedule.agent_risk(), 0.09, 1e-12);
  EXPECT_NEAR(schedule.threshold(), 0.5 + 0.4 * 0.1, 1e-12);
  for (int k = 0; k < 500; ++k) schedule.observe(0.0);
  EXPECT_NEAR(schedule.threshold(), 0.9, 1e-6);
  for (int k = 0; k < 500; ++k) schedule.observe(0.6);  // risky again: strict again, never below the start
  EXPECT_DOUBLE_EQ(schedule.threshold(), 0.5);
  ThresholdSchedule restored(o);
  restored.restore(schedule.agent_risk());
  EXPECT_EQ(restored.threshold(), schedule.threshold());
}

// Risk shaping adds gamma * Phi(s') - Phi(s) to each replayed reward, with
// Phi(s) = -w * min_a P(collision | s, a) and Phi = 0 after the episode's
// end: over the first episode the discounted added rewards telescope to
// -Phi(s_0), the risk of reset(0)'s safest action times w. (No learning in
// either run: the same random actions.)
TEST_F(SafetyTest, RiskShapingAddsAPotentialDifferenceThatTelescopes) {
  const std::vector<std::string> no_learning = {"agent.learning_starts=400"};
  std::vector<std::string> shaped_sets = no_learning;
  shaped_sets.push_back("agent.risk_shaping=0.5");
  const ShieldedRun plain = train_shielded(dir_->path() + "/run-unshaped", model_path(), no_learning);
  const ShieldedRun shaped = train_shielded(dir_->path() + "/run-shaped", model_path(), shaped_sets);
  const auto episodes = train::read_episodes_csv(plain.dir + "/episodes.csv");
  ASSERT_FALSE(episodes.empty());
  const int length = static_cast<int>(episodes.front().steps);
  double discounted = 0, discount = 1;
  for (int k = 0; k < length; ++k) {
    ASSERT_EQ(shaped.replay->action_at(k), plain.replay->action_at(k)) << k;
    discounted += discount * (shaped.replay->reward_at(k) - plain.replay->reward_at(k));
    discount *= 0.9;
  }
  ShieldOptions o;
  o.mode = ShieldMode::kAll;
  o.predictor = model_path();
  const auto shield = make_shield(o, sim::make_preset("sarad"), nullptr);
  sim::HighwayEnv env(sim::make_preset("sarad"));
  env.reset(0);
  const Situation start = situation_of(env);
  double lowest = 1;
  for (int a : start.available) lowest = std::min(lowest, shield->risk(start, a));
  EXPECT_GT(lowest, 0.0);
  EXPECT_NEAR(discounted, 0.5 * lowest, 1e-5);
}

// sarad-gp with its shield at 0.5, learning from step 50, and `sets`: a
// run straight to 900 steps and one split at 500 and resumed, in `dir`
// (created), whose episodes must be the same; returns their directories
// (straight, split).
std::pair<std::string, std::string> straight_and_resumed(const std::string& dir, const std::string& predictor,
                                                         const std::vector<std::string>& sets) {
  const auto args = [&](const std::string& run, int steps) {
    std::vector<std::string> a = {"train", "--config", std::string(SARAD_SOURCE) + "/configs/sarad-gp.toml", "--steps",
                                  std::to_string(steps), "--out", dir + "/" + run, "--set",
                                  "shield.predictor=\"" + predictor + "\"", "--set", "shield.threshold=0.5", "--set",
                                  "agent.learning_starts=50", "--set", "agent.exploration_fraction=0"};
    for (const std::string& set : sets) a.insert(a.end(), {"--set", set});
    return a;
  };
  std::filesystem::create_directories(dir);
  EXPECT_EQ(testing::run_sarad(args("straight", 900)).exit_code, 0);
  EXPECT_EQ(testing::run_sarad(args("split", 500)).exit_code, 0);
  const testing::RunResult resumed = testing::run_sarad({"train", "--resume", dir + "/split", "--steps", "900"});
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(testing::rows_without_wall_time(dir + "/split/episodes.csv"),
            testing::rows_without_wall_time(dir + "/straight/episodes.csv"));
  return {dir + "/straight", dir + "/split"};
}

// The annealed threshold's state and the shaping keep a shielded run's resume exact.
TEST_F(SafetyTest, AnnealedThresholdAndShapingResumeExactly) {
  const auto [straight_dir, split_dir] =
      straight_and_resumed(dir_->path() + "/anneal", model_path(),
                           {"shield.threshold_final=0.9", "shield.risk_reference=0.5", "agent.risk_shaping=0.5"});
  const json straight = json::parse(testing::read_text(straight_dir + "/summary.json"));
  const json split = json::parse(testing::read_text(split_dir + "/summary.json"));
  EXPECT_EQ(split["shield"]["agent_risk"], straight["shield"]["agent_risk"]);
  const double annealed = straight["shield"]["annealed_threshold"].get<double>();
  EXPECT_GT(annealed, 0.5);  // it moved (risk_reference 0.5: above the agent's)
  // evaluated behind its shield, the agent is screened where training left the threshold, unless told otherwise
  train::PolicyOptions eval;
  eval.run = straight_dir;
  eval.shield = train::ShieldUse::kAll;
  EXPECT_DOUBLE_EQ(train::make_driving_policy(eval).shield->options().threshold, annealed);
  eval.threshold = 0.7;
  EXPECT_DOUBLE_EQ(train::make_driving_policy(eval).shield->options().threshold, 0.7);
}

TEST_F(SafetyTest, APenaltyShareRunResumesExactly) {
  const auto [straight_dir, split_dir] = straight_and_resumed(dir_->path() + "/share", model_path(), {"shield.penalty_share=0.25"});
  const Sections split = read_sections(split_dir + "/checkpoints/latest.ckpt", "SARADCKPT");
  const Sections straight = read_sections(straight_dir + "/checkpoints/latest.ckpt", "SARADCKPT");
  for (const char* section : {"replay.v2", "penalty_replay.v1"}) {
    ASSERT_TRUE(split.count(section) && straight.count(section)) << section;
    EXPECT_TRUE(split.at(section) == straight.at(section)) << section << " differs";
  }
  EXPECT_GT(json::parse(testing::read_text(straight_dir + "/summary.json"))["penalty_replay_size"].get<int>(), 0);
}

// PPO behind the shield (configs/ppo-g.toml): the shield screens every
// sampled action in the env and logs its replacements; a run split
// mid-rollout resumes to the same episodes; the run's greedy policy is
// evaluated and rendered behind the same shield.
TEST_F(SafetyTest, APpoRunTrainsResumesEvaluatesAndRendersBehindTheShield) {
  const std::string dir = dir_->path() + "/ppo";
  const auto args = [&](const std::string& run, int steps) {
    return std::vector<std::string>{"train", "--config", std::string(SARAD_SOURCE) + "/configs/ppo-g.toml", "--steps",
                                    std::to_string(steps), "--out", dir + "/" + run, "--set",
                                    "shield.predictor=\"" + model_path() + "\"", "--set", "algorithm.n_steps=16", "--set",
                                    "algorithm.batch_size=64", "--set",
                                    "algorithm.learning_rate_schedule=\"constant\""};  // a split run's schedule would end at its first budget
  };
  ASSERT_EQ(testing::run_sarad(args("straight", 1024)).exit_code, 0);
  ASSERT_EQ(testing::run_sarad(args("split", 400)).exit_code, 0);  // 25 rounds: 9 into the second rollout of 16
  const testing::RunResult resumed = testing::run_sarad({"train", "--resume", dir + "/split", "--steps", "1024"});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(testing::rows_without_wall_time(dir + "/split/episodes.csv"),
            testing::rows_without_wall_time(dir + "/straight/episodes.csv"));
  EXPECT_EQ(testing::read_lines(dir + "/split/shield.jsonl"), testing::read_lines(dir + "/straight/shield.jsonl"));

  const json summary = json::parse(testing::read_text(dir + "/straight/summary.json"));
  EXPECT_EQ(summary["algorithm"], "ppo");
  EXPECT_EQ(summary["ppo"]["updates"], 4);  // 1,024 steps of rollouts of 16 x 16
  const std::vector<std::string> interventions = testing::read_lines(dir + "/straight/shield.jsonl");
  ASSERT_FALSE(interventions.empty());
  EXPECT_EQ(summary["shield"]["interventions"].get<size_t>(), interventions.size());
  for (const std::string& line : interventions) EXPECT_EQ(json::parse(line)["source"], "agent") << line;

  const testing::RunResult eval =
      testing::run_sarad({"eval", "--run", dir + "/straight", "--episodes", "3", "--seed", "100", "--shield", "all"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json e = json::parse(eval.out);
  EXPECT_EQ(e["policy"], "greedy+shield");
  EXPECT_EQ(e["shield"]["predictor"], model_path());  // the run's own
  EXPECT_EQ(e["shield"]["threshold"], 0.5);
  const testing::RunResult render = testing::run_sarad(
      {"render", "--run", dir + "/straight", "--shield", "all", "--episode-seed", "100", "--out", dir + "/episode.html"});
  ASSERT_EQ(render.exit_code, 0) << render.err;
  EXPECT_NE(testing::read_text(dir + "/episode.html").find("\"source\":\"agent\""), std::string::npos);
}

// Every part of a run with all of them (epsilon-expert, discriminator,
// shield with penalty transitions, memory, two envs) counts through a kill
// and a resume exactly as through the uninterrupted run: each part's counts
// travel whole in its own checkpoint section.
TEST_F(SafetyTest, EveryCounterOfEveryPartSurvivesAKillAndAResume) {
  const std::string config = std::string(SARAD_SOURCE) + "/configs/sarad-dgh.toml";
  const auto args = [&](const std::string& run) {
    return std::vector<std::string>{"train", "--config", config, "--steps", "2400", "--seed", "4", "--out", dir_->path() + "/" + run,
                                    "--set", "shield.predictor=\"" + model_path() + "\"", "--set", "shield.penalize_proposals=true",
                                    "--set", "memory.memory_path=\"" + dir_->path() + "/" + run + ".sqlite\"", "--set",
                                    "run.n_envs=2", "--set", "run.checkpoint_interval=400", "--set", "run.learner_threads=1"};
  };
  ASSERT_EQ(testing::run_sarad(args("straight")).exit_code, 0);
  const pid_t pid = testing::spawn_sarad(args("killed"), dir_->path());
  ASSERT_TRUE(testing::wait_for_file(dir_->path() + "/killed/checkpoints/latest.ckpt", 120));
  ::kill(pid, SIGKILL);
  testing::wait_exit(pid);
  ASSERT_FALSE(std::filesystem::exists(dir_->path() + "/killed/summary.json")) << "the run finished before the kill";
  const testing::RunResult resumed = testing::run_sarad({"train", "--resume", dir_->path() + "/killed"});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  // the logs hold each line once: the lines written after the checkpoint, before the kill, are not repeated
  for (const char* log : {"shield.jsonl", "reflections.jsonl"})
    EXPECT_EQ(testing::read_lines(dir_->path() + "/killed/" + log), testing::read_lines(dir_->path() + "/straight/" + log)) << log;
  const train::RunCounters a = train::read_checkpoint_counters(dir_->path() + "/straight/checkpoints/latest.ckpt");
  train::RunCounters b = train::read_checkpoint_counters(dir_->path() + "/killed/checkpoints/latest.ckpt");
  b.trainer.prior_seconds = a.trainer.prior_seconds;  // wall time
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "a part's counts differ after the resume";
  // the counts were exercised (not all still at their defaults)
  EXPECT_EQ(a.trainer.step, 2400);
  EXPECT_GT(a.trainer.episodes, 0);
  EXPECT_GT(a.trainer.grad_steps, 0);
  EXPECT_GT(a.expert.reflections, 0);
  EXPECT_GT(a.imitation.steps, 0);
  EXPECT_GT(a.shield.interventions, 0);
  EXPECT_GT(a.memory.writes, 0);
  EXPECT_EQ(testing::rows_without_wall_time(dir_->path() + "/killed/episodes.csv"),
            testing::rows_without_wall_time(dir_->path() + "/straight/episodes.csv"));
}

}  // namespace
}  // namespace sarad::safety
