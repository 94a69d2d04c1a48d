#include "train/imitation_learner.h"

#include <nlohmann/json.hpp>
#include <sstream>

#include "base/rng.h"
#include "sim/highway_env.h"

namespace sarad::train {

ImitationLearner::ImitationLearner(const TrainConfig& c, int obs_dim)
    : beta_(c.agent.beta),
      batch_size_(c.agent.batch_size),
      pairs_(c.agent.buffer_size, obs_dim),
      discriminator_(c.agent.discriminator_options, c.env.observation.vehicles_count,
                     static_cast<int>(c.env.observation.features.size()), sim::kNumActions,
                     stream_seed(c.run.seed, kStreamTorch) + 1) {}

void ImitationLearner::before_step(Round* round) {
  for (const ExpertCall& call : round->expert_calls) {
    const float* obs = round->turns[call.env].obs;
    pairs_.add(obs, call.decision.action, 0, obs, false, rl::ActionSource::kExpert);
  }
}

std::vector<float> ImitationLearner::bonus(const rl::Batch& batch, const rl::ReplayBuffer& replay, std::mt19937_64* rng,
                                           bool* train_discriminator) {
  *train_discriminator = false;
  std::vector<float> bonus = discriminator_.imitation_reward({batch.obs.data(), batch.action.data(), batch.size});
  for (float& b : bonus) {
    counts_.reward_sum += b;
    b *= static_cast<float>(beta_);
  }
  counts_.reward_count += batch.size;
  if (pairs_.size() > 0 && replay.sample_from(rl::ActionSource::kAgent, batch_size_, rng, &agent_batch_)) {
    pairs_.sample(batch_size_, rng, &expert_batch_);
    *train_discriminator = true;
  }
  return bonus;
}

void ImitationLearner::train_step() {
  const int n = batch_size_;
  const imitation::DiscriminatorStats stats = discriminator_.train_step(
      {expert_batch_.obs.data(), expert_batch_.action.data(), n}, {agent_batch_.obs.data(), agent_batch_.action.data(), n});
  counts_.accuracy_sum += stats.accuracy;
  ++counts_.steps;
}

void ImitationLearner::save(Sections* s) {
  std::ostringstream d, p;
  discriminator_.save(d);
  pairs_.save(p);
  (*s)["imitation.v1.discriminator"] = d.str();
  (*s)["imitation.v1.pairs"] = p.str();
  (*s)["imitation.v1.counts"] = pod_section(counts_);
}

void ImitationLearner::load(const Sections& s) {
  std::istringstream d(section_of(s, "imitation.v1.discriminator")), p(section_of(s, "imitation.v1.pairs"));
  discriminator_.load(d);
  pairs_.load(p);
  counts_ = read_pod_section<ImitationCounts>(s, "imitation.v1.counts");
}

void ImitationLearner::summary(nlohmann::json* out) const {
  (*out)["imitation"] = nlohmann::json{{"mean_imitation_reward", counts_.reward_count ? counts_.reward_sum / counts_.reward_count : 0.0},
                        {"discriminator_accuracy", counts_.steps ? counts_.accuracy_sum / counts_.steps : 0.0},
                        {"discriminator_steps", counts_.steps},
                        {"expert_pairs", pairs_.size()}};
}

}  // namespace sarad::train
