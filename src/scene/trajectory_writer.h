// The reference trajectory format (module scene): JSON lines, a header, the
// reset, then one line per policy step, as tests/data/highway-env/README.md
// describes it and highway-env's own recordings have it; optionally every
// simulation frame of a step and the scene text the LLM expert would read.
// `sarad sim --out` writes it, render::read_trajectory reads it back (not
// yet a MultiAgentAction env's: its action, reward and observation per agent).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/highway_env.h"

namespace sarad::scene {

struct TrajectoryOptions {
  std::string env_name;          // the preset, as the header names it
  std::optional<uint64_t> seed;  // reset(seed), or
  std::string init;              // the scene file it started from
  std::vector<int> actions;      // the scripted action ids (DiscreteMetaAction, DiscreteAction), or
  std::vector<sim::ContinuousValues> continuous_actions;  // a ContinuousAction env's scripted values, or
  std::vector<std::vector<int>> agent_actions;  // a MultiAgentAction env's: one id per agent a step
  bool frames = false;           // every simulation frame of each step
  bool scene_text = false;       // the scene text of each line
};

class TrajectoryWriter {
 public:
  // Writes the header and the reset line of `env` (just reset).
  TrajectoryWriter(const sim::HighwayEnv& env, TrajectoryOptions options);
  ~TrajectoryWriter();

  // A simulation frame of the step under way (the env's frame observer).
  void add_frame(const sim::EnvState& state);
  // The step `t` (1-based) that executed `action` and returned `r`.
  void add_step(int t, int action, const sim::StepResult& r);
  void add_step(int t, const sim::ContinuousValues& action, const sim::StepResult& r);
  void add_step(int t, const std::vector<int>& agent_actions, const sim::StepResult& r);
  // The whole file so far.
  const std::string& text() const { return text_; }

 private:
  struct Frames;
  // The step line, of `action` (an id, values, or a list of ids per agent).
  void write_step(int t, const nlohmann::json& action, const sim::StepResult& r);
  const sim::HighwayEnv& env_;
  TrajectoryOptions options_;
  std::unique_ptr<Frames> frames_;  // of the step under way
  std::string text_;
};

}  // namespace sarad::scene
