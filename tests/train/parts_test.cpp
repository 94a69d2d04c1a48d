// The parts of a training run (train/part.h) and their checkpoint sections:
// each part's sections round-trip through a fresh run, no two parts share a
// section, and a checkpoint that lacks any part's section is refused naming
// it, for a DQN run with every DQN-side part and for a PPO run.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "base/blob_file.h"
#include "base/error.h"
#include "safety/dataset.h"
#include "safety/fit.h"
#include "rl/algorithm.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "test_util.h"
#include "train/config.h"
#include "train/part.h"
#include "train/policy_registry.h"
#include "train/run_directory.h"
#include "train/trainer_loop.h"

namespace sarad::train {
namespace {

using testing::TempDir;

// A small GBDT+LR predictor for the shield, shared by the tests.
class TrainerPartsTest : public ::testing::TestWithParam<const char*> {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    safety::CollectOptions o;
    o.per_class = 300;
    o.seed = 5;
    PolicyOptions mixed;  // the collision dataset's behaviour, from the registry
    mixed.policy = "mixed";
    sim::EnvConfig unused;
    const policy::Factory behaviour = policy_factory(mixed, &unused);
    const safety::Dataset d = safety::collect(sim::make_preset("sarad"), o, behaviour);
    safety::fit_predictor(d, safety::FitOptions{}, predictor_path(), {});
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string predictor_path() { return dir_->path() + "/gbdt-lr.bin"; }

  // The named case's config: 240 steps on 2 envs (or 4 for PPO), checkpointless.
  static TrainConfig config(const std::string& name) {
    const std::string source = SARAD_SOURCE;
    std::vector<std::string> sets = {"run.total_timesteps=240", "run.learner_threads=1", "run.seed=2"};
    if (name == "ppo") {
      for (const char* s : {"run.n_envs=4", "algorithm.n_steps=32", "algorithm.batch_size=64"}) sets.push_back(s);
      return load_train_config(source + "/configs/ppo.toml", sets);
    }
    // every DQN-side part: the expert, its memory and reflections, the
    // discriminator, the shield with penalties (their own buffer) and an
    // annealed threshold, risk shaping, n-step windows
    const std::string memory = dir_->path() + "/" + name + ".sqlite";
    for (const std::string& s : std::vector<std::string>{
             "run.n_envs=2", "shield.predictor=\"" + predictor_path() + "\"", "shield.penalize_proposals=true",
             "shield.threshold_final=0.9", "shield.penalty_share=0.25", "agent.risk_shaping=0.5",
             "agent.learning_starts=50", "agent.n_step=3",
             "memory.memory_path=\"" + memory + "\""})
      sets.push_back(s);
    return load_train_config(source + "/configs/sarad-dgh.toml", sets);
  }

  static TempDir* dir_;
};
TempDir* TrainerPartsTest::dir_ = nullptr;

double fixed_clock() { return 1000.0; }

std::set<std::string> names_of(const Sections& s) {
  std::set<std::string> names;
  for (const auto& [name, bytes] : s) names.insert(name);
  return names;
}

// The sections holding LibTorch archives: libtorch keys an optimizer's
// state by the parameter's address, so the same state saved from two
// objects differs in names and order. They are checked by the greedy
// actions of the learner they hold (and the resume tests by continuing).
const std::set<std::string> kTorchArchives = {"agent.v1", "imitation.v1.discriminator", "ppo.v1.network"};

// A part saved, loaded into a fresh run's part and saved again gives the
// same bytes; together the parts write every section but the format's, each once.
TEST_P(TrainerPartsTest, EveryPartsSectionsRoundTripThroughAFreshRun) {
  const TrainConfig c = config(GetParam());
  Trainer trained(c, RunDirectory(), {}, fixed_clock);
  trained.start_fresh();
  ASSERT_EQ(trained.run().steps, 240);
  const Sections whole = trained.checkpoint();

  Trainer fresh(c, RunDirectory(), {}, fixed_clock);
  fresh.load_checkpoint("(the checkpoint)", whole);
  ASSERT_EQ(fresh.parts().size(), trained.parts().size());
  std::set<std::string> written = {"format"};
  for (size_t k = 0; k < trained.parts().size(); ++k) {
    Sections before, after;
    trained.parts()[k]->save(&before);
    fresh.parts()[k]->save(&after);
    EXPECT_EQ(names_of(before), names_of(after)) << "part " << k;
    for (const auto& [name, bytes] : before) {
      EXPECT_TRUE(written.insert(name).second) << name << " is written by two parts";
      if (kTorchArchives.count(name)) continue;
      EXPECT_TRUE(after.count(name) && after.at(name) == bytes) << name << " changed in the round trip (part " << k << ")";
    }
  }
  EXPECT_EQ(written, names_of(whole));

  // the learner of each holds the same network
  write_sections(dir_->file("trained.ckpt"), "SARADCKPT", whole);
  write_sections(dir_->file("fresh.ckpt"), "SARADCKPT", fresh.checkpoint());
  const auto a = load_checkpoint_learner(dir_->file("trained.ckpt"), c), b = load_checkpoint_learner(dir_->file("fresh.ckpt"), c);
  sim::HighwayEnv env(c.env);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const float* obs = env.reset(seed).data();
    EXPECT_EQ(a->greedy_action(obs), b->greedy_action(obs)) << "seed " << seed;
  }
}

// Every section a part needs: without it the checkpoint is refused, naming it.
TEST_P(TrainerPartsTest, ACheckpointWithoutAPartsSectionIsRefusedNamingIt) {
  const TrainConfig c = config(GetParam());
  Trainer trained(c, RunDirectory(), {}, fixed_clock);
  trained.start_fresh();
  trained.run();
  const Sections whole = trained.checkpoint();
  // the run's config (which a resume compares first) and variant are optional
  const std::set<std::string> optional = {"config", "variant.v1"};
  int refused = 0;
  for (const auto& [name, bytes] : whole) {
    if (optional.count(name)) continue;
    Sections cut = whole;
    cut.erase(name);
    Trainer fresh(c, RunDirectory(), {}, fixed_clock);
    try {
      fresh.load_checkpoint("run/latest.ckpt", cut);
      ADD_FAILURE() << "a checkpoint without " << name << " was loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("run/latest.ckpt"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(name == "format" ? "format" : name), std::string::npos) << e.what();
      ++refused;
    }
  }
  EXPECT_GE(refused, GetParam() == std::string("ppo") ? 6 : 14);  // the test covered the parts it means to
}

INSTANTIATE_TEST_SUITE_P(Runs, TrainerPartsTest, ::testing::Values("dqn-every-part", "ppo"),
                         [](const auto& info) { return std::string(info.param) == "ppo" ? "Ppo" : "DqnWithEveryPart"; });

}  // namespace
}  // namespace sarad::train
