// PPO on hand-made data: GAE with a truncation and a termination, the
// clipped surrogate, value clipping, and the learner's rounds and
// checkpoint.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "base/binary_io.h"

#include "rl/ppo.h"
#include "rl/rollout.h"

namespace sarad::rl {
namespace {

// Two envs, three rounds, one-float observations (the value of obs x is
// looked up by the test). Env 0 is truncated at step 1 (final observation
// 7) and runs on; env 1 terminates at step 0.
RolloutBuffer hand_made_rollout() {
  RolloutBuffer b(/*n_steps=*/3, /*n_envs=*/2, /*obs_dim=*/1);
  const float obs[3][2] = {{0, 10}, {1, 11}, {2, 12}};
  const float values[3][2] = {{0.5f, 0.2f}, {1.0f, 0.4f}, {1.5f, 0.6f}};
  const int actions[2] = {0, 1};
  const float log_probs[2] = {-1, -1};
  const float rewards[3][2] = {{1, 1}, {2, 1}, {3, 2}};
  const float next_obs[3][2] = {{1, 99}, {7, 12}, {9, 5}};  // the final observation where the step ended its episode
  const bool terminated[3][2] = {{false, true}, {false, false}, {false, false}};
  const bool truncated[3][2] = {{false, false}, {true, false}, {false, false}};
  for (int t = 0; t < 3; ++t) {
    b.add_round(obs[t], actions, log_probs, values[t]);
    for (int e = 0; e < 2; ++e) b.add_outcome(e, rewards[t][e], terminated[t][e], truncated[t][e], &next_obs[t][e]);
  }
  return b;
}

TEST(GaeTest, MatchesAHandComputationWithATruncationAndATermination) {
  RolloutBuffer b = hand_made_rollout();
  ASSERT_TRUE(b.full());
  // the truncated step's final observation, then each env's last next observation
  EXPECT_EQ(b.bootstrap_observations(), (std::vector<float>{7, 9, 5}));
  b.finish(/*V of 7, 9, 5:*/ {4, 2, 1}, /*gamma=*/0.5, /*gae_lambda=*/0.5);
  // env 0: r_1 = 2 + 0.5 * V(7) = 4 and the episode ends there;
  //   A_2 = 3 + 0.5 * 2 - 1.5 = 2.5
  //   A_1 = 4 - 1.0 = 3.0 (nothing carried over the end)
  //   A_0 = (1 + 0.5 * 1.0 - 0.5) + 0.5 * 0.5 * 3.0 = 1.75
  // env 1: A_2 = 2 + 0.5 * 1 - 0.6 = 1.9
  //   A_1 = (1 + 0.5 * 0.6 - 0.4) + 0.25 * 1.9 = 1.375
  //   A_0 = 1 - 0.2 = 0.8 (terminated: no bootstrap)
  const std::vector<float> expected = {1.75f, 0.8f, 3.0f, 1.375f, 2.5f, 1.9f};  // row = step * 2 + env
  const std::vector<float> values = {0.5f, 0.2f, 1.0f, 0.4f, 1.5f, 0.6f};
  for (size_t row = 0; row < expected.size(); ++row) {
    EXPECT_NEAR(b.advantages()[row], expected[row], 1e-6) << row;
    EXPECT_NEAR(b.returns()[row], expected[row] + values[row], 1e-6) << row;
  }
  EXPECT_FLOAT_EQ(b.rewards()[2], 4.0f);
}

TEST(GaeTest, ARolloutInProgressSurvivesACheckpoint) {
  RolloutBuffer whole = hand_made_rollout(), half(3, 2, 1), copy(3, 2, 1);
  const float obs[2] = {0, 10}, values[2] = {0.5f, 0.2f}, log_probs[2] = {-1, -1}, next[2] = {1, 99};
  const int actions[2] = {0, 1};
  half.add_round(obs, actions, log_probs, values);
  half.add_outcome(0, 1, false, false, &next[0]);
  std::stringstream stream;
  half.save(stream);
  copy.load(stream);
  copy.add_outcome(1, 1, true, false, &next[1]);
  const float obs1[2] = {1, 11}, values1[2] = {1.0f, 0.4f}, next1[2] = {7, 12};
  const float obs2[2] = {2, 12}, values2[2] = {1.5f, 0.6f}, next2[2] = {9, 5};
  copy.add_round(obs1, actions, log_probs, values1);
  copy.add_outcome(0, 2, false, true, &next1[0]);
  copy.add_outcome(1, 1, false, false, &next1[1]);
  copy.add_round(obs2, actions, log_probs, values2);
  copy.add_outcome(0, 3, false, false, &next2[0]);
  copy.add_outcome(1, 2, false, false, &next2[1]);
  whole.finish({4, 2, 1}, 0.5, 0.5);
  copy.finish({4, 2, 1}, 0.5, 0.5);
  EXPECT_EQ(copy.advantages(), whole.advantages());
  EXPECT_EQ(copy.obs(), whole.obs());
  std::stringstream other;
  RolloutBuffer(4, 2, 1).save(other);
  EXPECT_THROW(copy.load(other), CorruptData);
}

// Three rows: a ratio of 1.5 on a positive advantage (clipped to 1.2), of
// 0.5 on a negative one (clipped to 0.8), and of 1.1 inside the range.
PpoMinibatch known_batch() {
  PpoMinibatch b;
  b.old_log_prob = {std::log(0.5f), std::log(0.5f), std::log(0.5f)};
  b.log_prob = {std::log(0.75f), std::log(0.25f), std::log(0.55f)};
  b.advantage = {1.0f, -2.0f, 0.5f};
  b.value = {2.0f, 1.0f, 0.0f};
  b.old_value = {1.0f, 1.2f, 0.0f};
  b.returns = {3.0f, 0.0f, 0.0f};
  b.entropy = {1.0f, 0.5f, 0.0f};
  return b;
}

PpoOptions loss_options() {
  PpoOptions o;
  o.clip_range = 0.2;
  o.ent_coef = 0.01;
  o.vf_coef = 0.5;
  o.normalize_advantage = false;
  return o;
}

TEST(PpoLossTest, ClipsTheSurrogateOnAKnownBatch) {
  const PpoLoss loss = ppo_loss(known_batch(), loss_options());
  // -mean(min(r A, clip(r) A)) = -(1.2 * 1 + 0.8 * -2 + 1.1 * 0.5) / 3
  EXPECT_NEAR(loss.policy, -(1.2 - 1.6 + 0.55) / 3, 1e-6);
  EXPECT_NEAR(loss.value, (1.0 + 1.0 + 0.0) / 3, 1e-6);  // unclipped: (3 - 2)^2, (0 - 1)^2, 0
  EXPECT_NEAR(loss.entropy, -0.5, 1e-6);
  EXPECT_NEAR(loss.clip_fraction, 2.0 / 3, 1e-6);
  EXPECT_NEAR(loss.total, loss.policy + 0.01 * loss.entropy + 0.5 * loss.value, 1e-6);
}

TEST(PpoLossTest, NormalizesAdvantagesPerMinibatch) {
  PpoOptions o = loss_options();
  o.normalize_advantage = true;
  // (A - mean) / (std + 1e-8), std with Bessel's correction: mean -1/6, std sqrt(31/12)
  const double mean = -1.0 / 6, std = std::sqrt(31.0 / 12);
  const double a0 = (1 - mean) / std, a1 = (-2 - mean) / std, a2 = (0.5 - mean) / std;
  EXPECT_NEAR(ppo_loss(known_batch(), o).policy, -(1.2 * a0 + 0.8 * a1 + 1.1 * a2) / 3, 1e-5);
}

TEST(PpoLossTest, ClipsTheValuePredictionAroundTheRolloutsValue) {
  PpoOptions o = loss_options();
  o.clip_range_vf = 0.5;
  // predictions 1 + clip(1, +-0.5) = 1.5 and 1.2 + clip(-0.2) = 1.0: (3 - 1.5)^2 + (0 - 1)^2
  EXPECT_NEAR(ppo_loss(known_batch(), o).value, (2.25 + 1.0) / 3, 1e-6);
  o.clip_range_vf = 10;  // wide: as unclipped
  EXPECT_NEAR(ppo_loss(known_batch(), o).value, 2.0 / 3, 1e-6);
}

PpoOptions tiny_ppo() {
  PpoOptions o;
  o.n_steps = 4;
  o.batch_size = 4;
  o.n_epochs = 2;
  o.net_arch = {8};
  o.learning_rate = 1e-2;
  return o;
}

// A two-env, one-step bandit: action 2 pays 1, the others 0 (obs 1, 0); a
// teacher, when `teacher` >= 0, labels every state with that action.
void play_rounds(PpoLearner* ppo, int rounds, int64_t* step, int teacher = -1) {
  const float obs[4] = {1, 0, 1, 0};
  Choice choices[2];
  for (int r = 0; r < rounds; ++r) {
    ppo->act(obs, 2, *step, choices);
    for (int e = 0; e < 2; ++e) {
      Transition t;
      t.env = e;
      t.obs = t.next_obs = obs + 2 * e;
      t.action = choices[e].action;
      t.reward = choices[e].action == 2 ? 1.0f : 0.0f;
      t.terminated = true;
      t.teacher_action = teacher;
      ppo->observe(t);
      ++*step;
      ppo->update(*step);
    }
  }
}

TEST(PpoLearnerTest, TheRewardedActionBecomesGreedy) {
  PpoLearner ppo(tiny_ppo(), 2, 5, 2, 4000, 0, 1);
  int64_t step = 0;
  play_rounds(&ppo, 400, &step);
  EXPECT_EQ(ppo.stats().updates, 100);
  const float obs[2] = {1, 0};
  EXPECT_EQ(ppo.greedy_action(obs), 2);
}

TEST(PpoLearnerTest, ACheckpointMidRolloutContinuesExactly) {
  PpoLearner straight(tiny_ppo(), 2, 5, 2, 4000, 0, 1), split(tiny_ppo(), 2, 5, 2, 4000, 0, 1);
  int64_t a = 0, b = 0;
  play_rounds(&straight, 6, &a);
  play_rounds(&split, 6, &b);
  Sections s;
  split.save(&s);
  PpoLearner resumed(tiny_ppo(), 2, 5, 2, 4000, 7, 8);  // other seeds: all of it comes from the checkpoint
  resumed.load(s);
  play_rounds(&straight, 10, &a);
  play_rounds(&resumed, 10, &b);
  EXPECT_EQ(resumed.stats().updates, 4);
  EXPECT_EQ(resumed.summary_json(), straight.summary_json());
  Sections s1, s2;
  straight.save(&s1);
  resumed.save(&s2);
  EXPECT_TRUE(s1.at("ppo.v1.rollout") == s2.at("ppo.v1.rollout"));
  EXPECT_TRUE(s1.at("ppo.v1.rng") == s2.at("ppo.v1.rng"));
  PpoOptions wider = tiny_ppo();
  wider.net_arch = {16};
  PpoLearner other(wider, 2, 5, 2, 4000, 0, 1);
  EXPECT_THROW(other.load(s), CorruptData);
}

PpoOptions cloning_ppo() {
  PpoOptions o = tiny_ppo();
  o.bc_coef = 5;
  return o;
}

TEST(PpoLearnerTest, TheTeachersLabelsOutweighTheRewardWithALargeBcCoef) {
  PpoLearner ppo(cloning_ppo(), 2, 5, 2, 4000, 0, 1);
  const float obs[4] = {1, 0, 1, 0};
  Choice choices[2];
  ppo.act(obs, 2, 0, choices);
  EXPECT_TRUE(choices[0].label && choices[1].label);  // it asks for the teacher's label
  Transition unlabelled;
  unlabelled.obs = unlabelled.next_obs = obs;
  EXPECT_THROW(ppo.observe(unlabelled), std::logic_error);

  PpoLearner taught(cloning_ppo(), 2, 5, 2, 4000, 0, 1);
  int64_t step = 0;
  play_rounds(&taught, 400, &step, /*teacher=*/4);
  EXPECT_EQ(taught.greedy_action(obs), 4);  // plain PPO learns 2 here (TheRewardedActionBecomesGreedy)
  EXPECT_EQ(taught.stats().teacher_agreement, 1.0);
  EXPECT_LT(taught.stats().bc_loss, 0.5);
  EXPECT_EQ(taught.stats().bc_coef, 5.0);
}

// bc_label_coef replaces bc_coef on the rows labelled bc_label only: the
// same large bc_coef teaches nothing when the label's rows weigh 0, and a
// tiny bc_coef teaches the label when its rows weigh 5.
TEST(PpoLearnerTest, TheLabelsOwnCoefWeighsOnlyTheRowsOfThatLabel) {
  const float obs[4] = {1, 0, 1, 0};
  const auto greedy_after_teaching = [&](double bc_coef, double label_coef) {
    PpoOptions o = cloning_ppo();
    o.bc_coef = bc_coef;
    o.bc_label = 4;
    o.bc_label_coef = label_coef;
    PpoLearner ppo(o, 2, 5, 2, 4000, 0, 1);
    int64_t step = 0;
    play_rounds(&ppo, 400, &step, /*teacher=*/4);
    return ppo.greedy_action(obs);
  };
  EXPECT_EQ(greedy_after_teaching(5, 0), 2);  // the rewarded action, as plain PPO
  EXPECT_EQ(greedy_after_teaching(0.01, 5), 4);
}

TEST(PpoLearnerTest, TheLinearBcScheduleFallsToItsFinalValueOverTheRun) {
  PpoOptions o = cloning_ppo();
  o.bc_linear_schedule = true;
  PpoLearner ppo(o, 2, 5, 2, /*total_timesteps=*/400, 0, 1);
  int64_t step = 0;
  play_rounds(&ppo, 100, &step, /*teacher=*/4);
  EXPECT_EQ(ppo.stats().bc_coef, 5.0 * (1 - 200.0 / 400));  // its last update at step 200
  play_rounds(&ppo, 150, &step, /*teacher=*/4);
  EXPECT_EQ(ppo.stats().bc_coef, 0.0);  // at step 500, past the schedule's end
  o.bc_coef_final = 1;  // to 1 instead
  PpoLearner floored(o, 2, 5, 2, /*total_timesteps=*/400, 0, 1);
  step = 0;
  play_rounds(&floored, 100, &step, /*teacher=*/4);
  EXPECT_EQ(floored.stats().bc_coef, 1.0 + 4.0 * (1 - 200.0 / 400));
  play_rounds(&floored, 150, &step, /*teacher=*/4);
  EXPECT_EQ(floored.stats().bc_coef, 1.0);
}

TEST(PpoLearnerTest, ACheckpointKeepsTheTeachersLabels) {
  PpoLearner straight(cloning_ppo(), 2, 5, 2, 4000, 0, 1), split(cloning_ppo(), 2, 5, 2, 4000, 0, 1);
  int64_t a = 0, b = 0;
  play_rounds(&straight, 6, &a, 3);
  play_rounds(&split, 6, &b, 3);
  Sections s;
  split.save(&s);
  PpoLearner resumed(cloning_ppo(), 2, 5, 2, 4000, 7, 8);
  resumed.load(s);
  play_rounds(&straight, 10, &a, 3);
  play_rounds(&resumed, 10, &b, 3);
  EXPECT_EQ(resumed.summary_json(), straight.summary_json());
  s.erase("ppo.v1.teacher");
  EXPECT_THROW(resumed.load(s), CorruptData);
}

}  // namespace
}  // namespace sarad::rl
