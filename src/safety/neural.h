// The neural collision predictor: attention of the ego over the other
// vehicle rows of the observation, then an MLP over the ego, the attended
// context and the engineered features (which include the one-hot action).
// Inputs are standardised with the training split's mean and spread.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "safety/dataset.h"
#include "safety/predictor.h"

namespace sarad::safety {

// Throws InputError when this build has no neural predictor (no LibTorch:
// the Python extension), naming what to use instead.
void require_neural_predictor();

struct NeuralOptions {
  int epochs = 20;
  int batch_size = 256;
  double learning_rate = 1e-3;
  uint64_t seed = 0;
};

class NeuralPredictor : public Predictor {
 public:
  ~NeuralPredictor() override;
  // Trains on `train_rows`, keeping the epoch of lowest loss on `validation_rows`.
  static std::unique_ptr<NeuralPredictor> fit(const Dataset& d, const std::vector<size_t>& train_rows,
                                              const std::vector<size_t>& validation_rows, const sim::EnvConfig& config,
                                              const NeuralOptions& options, double base_rate);
  // Throws CorruptData on malformed bytes.
  static std::unique_ptr<NeuralPredictor> from_section(const std::string& network, const sim::EnvConfig& config);
  std::string section() const;  // the "network" section of its file

  PredictorKind kind() const override { return PredictorKind::kNeural; }
  double risk_of_features(const float* x) override;

 private:
  explicit NeuralPredictor(const sim::EnvConfig& config);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sarad::safety
