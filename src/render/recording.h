// An episode as the renderers need it: every simulation frame, and per
// policy step the decision (action, where it came from, predicted risk,
// scene text) and its outcome (reward, speed, crash).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "render/frame.h"
#include "sim/highway_env.h"

namespace sarad::render {

struct StepNote {
  // the decision, taken at the state of frame (step index) x frames_per_step
  int action = sim::kIdle;   // executed
  int proposed = -1;         // the policy's own action when the shield replaced it, else -1
  std::string source;        // "agent", "expert", "memory", "shield", "random", "scripted", ...
  double risk = std::numeric_limits<double>::quiet_NaN();  // predicted P(collision) of `proposed` (or `action`); NaN: none
  std::string note;          // the shield's reason, the expert's rationale; may be empty
  std::string scene_text;    // the LLM expert's description of the state; may be empty
  // the outcome (EpisodeRecorder::end_step fills these from the env)
  double reward = 0;
  double speed = 0;  // [m/s] ego after the step
  bool crashed = false;
};

struct Recording {
  std::string title;
  int lanes = 4;
  int simulation_frequency = 15;  // [Hz]
  int frames_per_step = 15;       // simulation frames per policy step
  std::vector<Frame> frames;      // frames[0]: the state at reset; then one per simulation sub-step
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
  void add_frame(const sim::EnvState& state) { recording_.frames.push_back(frame_of(state)); }
  // After env.step(note.action): fills the outcome from the env's last step.
  void end_step(StepNote note);
  const Recording& recording() const { return recording_; }

 private:
  sim::HighwayEnv* env_;
  Recording recording_;
};

// A decision maker for record_episode: the note's decision fields for the
// env's current state.
using Decide = std::function<StepNote(const sim::HighwayEnv&)>;

// Resets `env` to reset(seed) and drives it with `decide` to termination or
// truncation (at most `max_steps` steps when >= 0).
Recording record_episode(sim::HighwayEnv* env, uint64_t seed, const Decide& decide, const std::string& title,
                         int max_steps = -1);

}  // namespace sarad::render
