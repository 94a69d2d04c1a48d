// Collision predictors: P(collision within the horizon | state, action).
//
// Kinds: "gbdt-lr" (XGBoost trees, their leaves one-hot, an L2 logistic
// regression; walked natively at run time), "neural" (an attention
// classifier over the vehicle rows, LibTorch), "llm" (P(yes) from the
// logprobs of an OpenAI-compatible model, falling back to a gbdt-lr model).
// Probabilities are those of the balanced training set; calibrated()
// turns them into the real-world rate (q = p / (p + (1 - p) / w)).
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "base/key_table.h"
#include "safety/features.h"
#include "sim/highway_env.h"

namespace sarad::llm {
struct Settings;
}

namespace sarad::safety {

// The kinds above; kGbdtLr and kNeural are predictor files (fit-predictor).
enum class PredictorKind { kGbdtLr, kNeural, kLlm };
inline const Names<PredictorKind>& predictor_kind_names() {
  static const Names<PredictorKind> names = {{"gbdt-lr", PredictorKind::kGbdtLr}, {"neural", PredictorKind::kNeural}, {"llm", PredictorKind::kLlm}};
  return names;
}
inline const char* predictor_kind_name(PredictorKind kind) { return name_of(predictor_kind_names(), kind); }
// nlohmann::json writes a PredictorKind by its name (found by
// argument-dependent lookup).
template <typename Json>
void to_json(Json& j, const PredictorKind& kind) {
  j = predictor_kind_name(kind);
}

class Predictor {
 public:
  virtual ~Predictor() = default;
  virtual PredictorKind kind() const = 0;
  // P(collision | s, a) on the balanced scale, in [0, 1]. The default
  // computes the features and asks risk_of_features().
  virtual double risk(const Situation& s, int action);
  // From feature rows (what the dataset holds); REQUIRES a feature-based kind.
  virtual double risk_of_features(const float* features) = 0;
  // The real-world rate: w = base_rate / (1 - base_rate) of the collection.
  double calibrated(double p) const { return p / (p + (1 - p) / calibration_w_); }
  double calibration_w() const { return calibration_w_; }
  double threshold() const { return threshold_; }  // chosen on the validation split (5 % FPR)
  void set_threshold(double t) { threshold_ = t; }
  void set_calibration_w(double w) { calibration_w_ = w; }
  int64_t fallbacks() const { return fallbacks_; }  // llm: calls answered by the fallback model

 protected:
  double calibration_w_ = 1;
  double threshold_ = 0.5;
  int64_t fallbacks_ = 0;

 private:
  std::vector<float> scratch_;  // the features of one query
};

// Writes a predictor file: a "meta" section (kind, feature layout,
// calibration, threshold) and the kind's own sections.
void save_predictor(const std::string& path, PredictorKind kind, const sim::EnvConfig& config,
                    double calibration_w, double threshold, std::map<std::string, std::string> sections);

// A predictor file written by fit-predictor. Throws InputError naming the
// file when it is missing, corrupt, of an unknown kind or of another
// feature layout than `config`'s.
std::unique_ptr<Predictor> load_predictor(const std::string& path, const sim::EnvConfig& config);
// The kind a predictor file holds (kGbdtLr or kNeural). Throws InputError.
PredictorKind predictor_file_kind(const std::string& path);
// The LLM predictor: asks `settings.predictor_model` (or `model`), falls back
// to the feature model at `fallback_path`.
std::unique_ptr<Predictor> make_llm_predictor(const llm::Settings& settings, const std::string& fallback_path,
                                              const sim::EnvConfig& config);

}  // namespace sarad::safety
