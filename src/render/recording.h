// An episode as the renderers need it: every simulation frame, and per
// policy step the decision (action, where it came from, predicted risk,
// scene text) and its outcome (reward, speed, crash).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "policy/policy.h"
#include "sim/top_down.h"
#include "sim/highway_env.h"

namespace sarad::render {

// A policy step: the decision, taken at the state of frame (step index) x
// frames_per_step, and its outcome.
struct StepNote : policy::Decision {
  StepNote() = default;
  explicit StepNote(policy::Decision decision) : Decision(std::move(decision)) {}
  std::string scene_text;  // the LLM expert's description of the state; may be empty
  // The action as shown when it is not a DiscreteMetaAction id (a
  // DiscreteAction id, ContinuousAction values: action_label); empty: the
  // name of Decision::action.
  std::string action_label;
  // the outcome (EpisodeRecorder::end_step fills these from the env)
  double reward = 0;
  double speed = 0;  // [m/s] ego after the step
  bool crashed = false;
};

struct Recording {
  std::string title;
  std::shared_ptr<const sim::RoadNetwork> road;  // the road the frames are on
  sim::ViewOptions view;                              // the env's own (its config's screen keys)
  int simulation_frequency = 15;  // [Hz]
  int frames_per_step = 15;       // simulation frames per policy step
  std::vector<sim::Frame> frames;      // frames[0]: the state at reset; then one per simulation sub-step
  std::vector<StepNote> steps;

  double total_reward() const;
};

// Records an episode from an env that has just been reset: frame 0 now,
// every later simulation frame through the env's frame observer (which it
// takes over until destroyed), and a StepNote after every step.
class EpisodeRecorder {
 public:
  EpisodeRecorder(sim::HighwayEnv* env, std::string title);
  ~EpisodeRecorder();
  EpisodeRecorder(const EpisodeRecorder&) = delete;
  EpisodeRecorder& operator=(const EpisodeRecorder&) = delete;

  // For callers that install their own frame observer: forward the states here.
  void add_frame(const sim::EnvState& state) { recording_.frames.push_back(sim::frame_of(state)); }
  // After env.step(note.action): fills the outcome from the env's last step.
  void end_step(StepNote note);
  const Recording& recording() const { return recording_; }

 private:
  sim::HighwayEnv* env_;
  Recording recording_;
};

// A DiscreteAction id as text ("7"), or ContinuousAction values ("[0.31, -0.2]", 3 significant digits).
std::string action_label(int id);
std::string action_label(const sim::ContinuousValues& values);

// The scene text of a state, for the notes of record_episode; may be empty.
using Describe = std::function<std::string(const sim::HighwayEnv&)>;

// Resets `env` to reset(seed) and drives it with `policy` to termination or
// truncation (at most `max_steps` steps when >= 0); each note holds the
// policy's decision and, with `describe`, the state's scene text.
Recording record_episode(sim::HighwayEnv* env, uint64_t seed, policy::Policy& policy, const std::string& title,
                         int max_steps = -1, const Describe& describe = {});

}  // namespace sarad::render
