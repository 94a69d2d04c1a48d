// Crash reflection of a training run (module train, a part: train/part.h):
// after a crash the expert reflects on the env's last policy steps (the env
// driver's history) and names the action it should have taken; the
// reflection is a line of reflections.jsonl and, with a memory, a corrected
// memory entry. Its section: "expert.v1.counts" (ExpertCounts).
#pragma once

#include <cstddef>

#include "expert/expert.h"
#include "train/counts.h"
#include "train/env_driver.h"
#include "train/part.h"

namespace sarad::train {

class MemoryWriter;

class CrashReflection : public Part {
 public:
  static constexpr size_t kFrames = 3;  // policy steps a reflection looks back on

  // `memory` may be null; `expert` and `memory` must outlive this part.
  CrashReflection(const Run& run, const EnvDriver& envs, expert::Expert& expert, MemoryWriter* memory);

  // Reflects when env `env`'s step ended its episode in a crash (in runs
  // that keep the reflection: with files or a memory).
  void after_step(Round* round, size_t env) override;
  void save(Sections* sections) override;
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;  // "expert": "reflections", "reflection_fallbacks"

 private:
  const Run& run_;
  const EnvDriver& envs_;
  expert::Expert& expert_;
  MemoryWriter* memory_;
  ExpertCounts counts_;
};

}  // namespace sarad::train
