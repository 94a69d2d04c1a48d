// The counts of a training run's parts (module train). Each part saves its
// struct whole in its own versioned checkpoint section (train/part.h), so a
// field added to one cannot be forgotten on resume; read_checkpoint_counters
// (train/trainer.h) reads them back.
#pragma once

#include <cstdint>

namespace sarad::train {

// The loop's and the env driver's ("trainer.v1.counts").
struct TrainerCounts {
  int64_t step = 0, episodes = 0, grad_steps = 0;
  double recent_reward = 0, recent_collision = 0;  // exponential averages over episodes
  double prior_seconds = 0;                        // wall time of the sessions before this one
};
// Crash reflection's ("expert.v1.counts").
struct ExpertCounts {
  int64_t reflections = 0;           // lines written to reflections.jsonl
  int64_t reflection_fallbacks = 0;  // of them, the rule expert answering for an unusable LLM answer
};
// The imitation learner's ("imitation.v1.counts").
struct ImitationCounts {
  double reward_sum = 0;  // imitation rewards of the DQN batches
  int64_t reward_count = 0;
  double accuracy_sum = 0;  // discriminator accuracy per training step
  int64_t steps = 0;
};
// The memory writer's ("memory_writer.v1.counts").
struct MemoryWriterCounts {
  int64_t size_at_start = 0, candidates = 0, writes = 0, reflections = 0, failures = 0;
};

}  // namespace sarad::train
