#include "render/recording.h"

#include <cstdio>
#include <string>
#include <utility>

namespace sarad::render {

double Recording::total_reward() const {
  double sum = 0;
  for (const StepNote& s : steps) sum += s.reward;
  return sum;
}

EpisodeRecorder::EpisodeRecorder(sim::HighwayEnv* env, std::string title) : env_(env) {
  const sim::EnvConfig& config = env->config();
  recording_.title = std::move(title);
  recording_.road = env->state().road;
  recording_.view = sim::view_of(config);
  recording_.simulation_frequency = config.simulation_frequency;
  recording_.frames_per_step = config.frames_per_action();
  add_frame(env->state());
  env->set_frame_observer([this](const sim::EnvState& state) { add_frame(state); });
}

EpisodeRecorder::~EpisodeRecorder() { env_->set_frame_observer(nullptr); }

void EpisodeRecorder::end_step(StepNote note) {
  const sim::StepResult& r = env_->last_step();
  note.reward = r.reward;
  note.speed = r.speed;
  note.crashed = r.crashed;
  recording_.steps.push_back(std::move(note));
}

std::string action_label(int id) { return std::to_string(id); }

std::string action_label(const sim::ContinuousValues& values) {
  std::string text = "[";
  for (int k = 0; k < values.size; ++k) {
    char number[32];
    std::snprintf(number, sizeof number, "%.3g", values.values[k]);
    text += (k ? ", " : "") + std::string(number);
  }
  return text + "]";
}

Recording record_episode(sim::HighwayEnv* env, uint64_t seed, policy::Policy& policy, const std::string& title,
                         int max_steps, const Describe& describe) {
  env->reset(seed);
  EpisodeRecorder recorder(env, title);
  for (int step = 0; max_steps < 0 || step < max_steps; ++step) {
    StepNote note(policy.decide(*env));
    if (describe) note.scene_text = describe(*env);
    const sim::StepResult& r = env->step(note.action);
    recorder.end_step(std::move(note));
    if (r.terminated || r.truncated) break;
  }
  return recorder.recording();
}

}  // namespace sarad::render
