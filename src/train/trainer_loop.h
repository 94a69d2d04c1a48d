// The training loop (module train, internal: train/trainer.h is the API):
// one run's parts (train/part.h), driven in lockstep rounds, and the
// checkpoint as one loop over them.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "train/part.h"
#include "train/trainer.h"

namespace sarad::train {

class CrashReflection;
class EnvDriver;
class ExpertStage;
class ImitationLearner;
class Learner;
class LlmClientPart;
class MemoryWriter;
class ProgressReport;
class RiskShaping;
class RunRecord;
class ShieldStage;

// [s] the steady clock.
double steady_seconds();

class Trainer {
 public:
  // The parts run.config asks for (throws InputError as train() does).
  // `clock` serves every time the run records (tests fix it).
  Trainer(const TrainConfig& config, RunDirectory dir, const VariantName& variant = {},
          std::function<double()> clock = steady_seconds);
  ~Trainer();

  // Env i starts from seed + i.
  void start_fresh();
  // Trains to run.total_timesteps (or a stop request), with checkpoints
  // and, with files, the final checkpoint and summary.json.
  TrainOutcome run();

  // Every part's sections and the format's.
  Sections checkpoint();
  // Restores every part from `sections` (read from `path`). Throws
  // InputError naming `path` and, for a missing or malformed section, it.
  void load_checkpoint(const std::string& path, const Sections& sections);

  int64_t step() const { return run_.counts.step; }
  // The parts in the order the loop drives them.
  const std::vector<Part*>& parts() const { return parts_; }

 private:
  void step_round(size_t n);
  void train_rounds();
  void end_session();
  void save_checkpoint();
  void write_summary() const;

  const TrainConfig config_;
  const RunDirectory dir_;
  Run run_;
  // the parts, built in this order (and destroyed in reverse)
  std::unique_ptr<RunRecord> record_;
  std::unique_ptr<EnvDriver> driver_;
  std::unique_ptr<ShieldStage> shield_;  // the first optional one: a bad predictor stops the run before a memory is created
  std::unique_ptr<LlmClientPart> llm_;
  std::unique_ptr<MemoryWriter> memory_;
  std::unique_ptr<ExpertStage> expert_;
  std::unique_ptr<ImitationLearner> imitation_;  // the DQN learner's companion: built before it
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<RiskShaping> shaping_;
  std::unique_ptr<CrashReflection> reflection_;
  std::unique_ptr<ProgressReport> progress_;
  std::vector<Part*> parts_;
  Round round_;
};

}  // namespace sarad::train
