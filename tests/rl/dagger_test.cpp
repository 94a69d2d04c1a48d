// DAgger on hand-made data: the beta schedule, who drives, what is kept,
// the student learning a rule from its labels, the regret term outweighing
// a majority of costly labels, and an exact resume.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "rl/dagger.h"

namespace sarad::rl {
namespace {

constexpr int kObs = 4, kActions = 3;

// The teacher's rule on a hand-made observation: the index of its largest
// of the first three features.
int rule(const float* x) { return static_cast<int>(std::max_element(x, x + kActions) - x); }

DaggerOptions small() {
  DaggerOptions o;
  o.learning_starts = 64;
  o.train_freq = 64;
  o.gradient_steps = 20;
  o.batch_size = 32;
  o.net_arch = {32};
  o.learning_rate = 3e-3;
  return o;
}

// `rounds` rounds of `n` envs on random observations, every step labelled
// by the rule; returns the share of teacher-driven choices.
double drive(DaggerLearner* learner, int rounds, int n, int64_t* step, std::mt19937* gen) {
  std::normal_distribution<float> feature(0, 1);
  std::vector<float> obs(static_cast<size_t>(n) * kObs);
  std::vector<Choice> choices(static_cast<size_t>(n));
  int64_t teacher = 0;
  for (int r = 0; r < rounds; ++r) {
    for (float& v : obs) v = feature(*gen);
    learner->act(obs.data(), n, *step, choices.data());
    for (int i = 0; i < n; ++i) {
      const Choice& c = choices[static_cast<size_t>(i)];
      EXPECT_TRUE(c.label);
      Transition t;
      t.env = i;
      t.obs = obs.data() + i * kObs;
      t.source = c.source;
      t.teacher_action = rule(t.obs);
      t.action = c.source == ActionSource::kExpert ? t.teacher_action : c.action;
      t.next_obs = t.obs;
      learner->observe(t);
      teacher += c.source == ActionSource::kExpert;
    }
    *step += n;
    learner->update(*step);
  }
  return static_cast<double>(teacher) / (static_cast<double>(rounds) * n);
}

TEST(Dagger, BetaFallsLinearlyOverItsFractionOfTheRun) {
  DaggerOptions o;
  o.beta_start = 1;
  o.beta_end = 0.1;
  o.beta_fraction = 0.5;
  EXPECT_DOUBLE_EQ(dagger_beta(o, 0, 1000), 1);
  EXPECT_DOUBLE_EQ(dagger_beta(o, 250, 1000), 0.55);
  EXPECT_DOUBLE_EQ(dagger_beta(o, 500, 1000), 0.1);
  EXPECT_DOUBLE_EQ(dagger_beta(o, 900, 1000), 0.1);
  o.beta_fraction = 0;
  EXPECT_DOUBLE_EQ(dagger_beta(o, 0, 1000), 0.1);
}

TEST(Dagger, TheStudentLearnsTheTeachersRuleFromItsLabels) {
  DaggerOptions o = small();
  o.beta_fraction = 0.5;
  const int64_t total = 8 * 400;
  DaggerLearner learner(o, kObs, kActions, total, 1, 2);
  std::mt19937 gen(3);
  int64_t step = 0;
  const double early = drive(&learner, 200, 8, &step, &gen);  // steps 0..1600: beta from 1 to 0, 0.5 on average
  const double late = drive(&learner, 200, 8, &step, &gen);   // past the schedule: the student drives
  EXPECT_NEAR(early, 0.5, 0.05);  // binomial sd 0.0125 at n = 1600
  EXPECT_EQ(late, 0);
  EXPECT_EQ(learner.stats().labels, total);
  EXPECT_GT(learner.stats().updates, 40);
  EXPECT_GT(learner.stats().agreement, 0.9);
  EXPECT_GT(learner.stats().on_policy_agreement, 0.9);
  // held-out observations
  std::normal_distribution<float> feature(0, 1);
  int agree = 0;
  for (int k = 0; k < 500; ++k) {
    float x[kObs];
    for (float& v : x) v = feature(gen);
    agree += learner.greedy_action(x) == rule(x);
  }
  EXPECT_GT(agree, 450);
}

TEST(Dagger, UnlabelledAndPenaltyTransitionsAreNotKept) {
  DaggerLearner learner(small(), kObs, kActions, 1000, 1, 2);
  const float x[kObs] = {1, 0, 0, 0};
  Transition t;
  t.obs = t.next_obs = x;
  learner.observe(t);  // no label
  t.teacher_action = 0;
  t.penalty = true;
  learner.observe(t);
  EXPECT_EQ(learner.stats().labels, 0);
  t.penalty = false;
  learner.observe(t);
  EXPECT_EQ(learner.stats().labels, 1);
}

TEST(Dagger, AResumeContinuesExactly) {
  const DaggerOptions o = small();
  const int64_t total = 8 * 60;
  DaggerLearner straight(o, kObs, kActions, total, 1, 2), first(o, kObs, kActions, total, 1, 2);
  std::mt19937 gen_a(5), gen_b(5);
  int64_t step_a = 0, step_b = 0;
  drive(&straight, 30, 8, &step_a, &gen_a);
  drive(&first, 30, 8, &step_b, &gen_b);
  Sections sections;
  first.save(&sections);
  DaggerLearner resumed(o, kObs, kActions, total, 7, 8);  // other seeds: the checkpoint decides
  resumed.load(sections);
  drive(&straight, 30, 8, &step_a, &gen_a);
  drive(&resumed, 30, 8, &step_b, &gen_b);
  Sections a, b;
  straight.save(&a);
  resumed.save(&b);
  // (LibTorch's archives name modules per instance: the network is compared by what it computes)
  for (const char* section : {"dagger.v1.labels", "dagger.v1.rng", "dagger.v1.stats"})
    EXPECT_TRUE(a.at(section) == b.at(section)) << section;
  EXPECT_EQ(straight.stats().loss, resumed.stats().loss);
  std::mt19937 gen(9);
  std::normal_distribution<float> feature(0, 1);
  for (int k = 0; k < 200; ++k) {
    float x[kObs];
    for (float& v : x) v = feature(gen);
    ASSERT_EQ(straight.greedy_action(x), resumed.greedy_action(x)) << k;
  }
}

// One observation labelled 0 three times in five and 1 otherwise, by a
// teacher whose values make 0 cost 5 and 1 nothing: plain DAgger follows the
// majority, the regret term the values.
int student_on_costly_majority(double regret_weight) {
  DaggerOptions o = small();
  o.regret_weight = regret_weight;
  o.beta_start = o.beta_end = 1;
  DaggerLearner learner(o, kObs, kActions, 2000, 1, 2);
  const float x[kObs] = {0.5f, -0.5f, 0.25f, 1};
  const double values[kActions] = {0, 5, 1};
  Transition t;
  t.obs = t.next_obs = x;
  t.source = ActionSource::kExpert;
  t.teacher_values = values;
  for (int64_t step = 1; step <= 2000; ++step) {
    t.teacher_action = step % 5 < 3 ? 0 : 1;
    learner.observe(t);
    learner.update(step);
  }
  return learner.greedy_action(x);
}

TEST(Dagger, TheRegretTermOutweighsAMajorityOfCostlyLabels) {
  EXPECT_EQ(student_on_costly_majority(0), 0);
  EXPECT_EQ(student_on_costly_majority(1), 1);
}

TEST(Dagger, TheRegretTermNeedsTheTeachersValuesAndResumesThem) {
  DaggerOptions o = small();
  o.regret_weight = 1;
  DaggerLearner learner(o, kObs, kActions, 1000, 1, 2);
  const float x[kObs] = {1, 0, 0, 0};
  Transition t;
  t.obs = t.next_obs = x;
  t.teacher_action = 0;
  EXPECT_THROW(learner.observe(t), std::invalid_argument);
  const double values[kActions] = {2, 1, 0.5};
  t.teacher_values = values;
  learner.observe(t);
  Sections sections;
  learner.save(&sections);
  DaggerLearner resumed(o, kObs, kActions, 1000, 1, 2);
  resumed.load(sections);
  Sections again;
  resumed.save(&again);
  EXPECT_TRUE(sections.at("dagger.v1.regrets") == again.at("dagger.v1.regrets"));
  sections.erase("dagger.v1.regrets");
  EXPECT_THROW(resumed.load(sections), CorruptData);
}

}  // namespace
}  // namespace sarad::rl
