#include "safety/predictor.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "scene/scene_text.h"
#include "llm/client.h"
#include "llm/logprobs.h"
#include "safety/dataset.h"
#include "safety/gbdt_lr.h"
#include "safety/neural.h"

namespace sarad::safety {
namespace {

using nlohmann::json;

constexpr const char* kPredictorMagic = "SARADPRED";

std::vector<std::string> observation_feature_names(const sim::EnvConfig& config) {
  std::vector<std::string> names;
  for (sim::Feature f : config.observation.features) names.push_back(sim::feature_name(f));
  return names;
}

json layout_of(const sim::EnvConfig& config) {
  return {{"feature_version", kFeatureVersion},
          {"feature_count", feature_count(config)},
          {"vehicles_count", config.observation.vehicles_count},
          {"observation_features", observation_feature_names(config)}};
}

// P(yes) of the served collision model; the feature model answers when the
// server fails or the answer has no yes/no (counted).
class LlmPredictor : public Predictor {
 public:
  static constexpr int kAlternatives = 20;  // alternatives asked for per token (OpenAI's maximum)
  LlmPredictor(const llm::Settings& settings, std::unique_ptr<Predictor> fallback)
      : client_(settings), model_(settings.predictor_model.empty() ? settings.model : settings.predictor_model),
        fallback_(std::move(fallback)) {
    calibration_w_ = fallback_->calibration_w();
    threshold_ = fallback_->threshold();
  }
  PredictorKind kind() const override { return PredictorKind::kLlm; }
  double risk(const Situation& s, int action) override {
    const std::string user = std::string(kCollisionQuestion) + "\n" +
                             collision_query(scene::scene_text(*s.config, *s.state, s.available), action);
    try {
      const llm::Completion c = llm::ask_yes_no(client_, predictor_system(), user, model_, kAlternatives);
      if (const std::optional<llm::YesNo> p = llm::yes_probability(c)) return p->p_yes;
    } catch (const llm::Failure& f) {
      if (llm::is_fatal(f.kind())) throw;
    }
    ++fallbacks_;
    return fallback_->risk(s, action);
  }
  double risk_of_features(const float* x) override { return fallback_->risk_of_features(x); }

 private:
  llm::Client client_;
  std::string model_;
  std::unique_ptr<Predictor> fallback_;
};

}  // namespace

double Predictor::risk(const Situation& s, int action) {
  scratch_.resize(static_cast<size_t>(feature_count(*s.config)));
  features(s, action, scratch_.data());
  return risk_of_features(scratch_.data());
}

void save_predictor(const std::string& path, PredictorKind kind, const sim::EnvConfig& config,
                    double calibration_w, double threshold, std::map<std::string, std::string> sections) {
  json meta = layout_of(config);
  meta["kind"] = predictor_kind_name(kind);
  meta["calibration_w"] = calibration_w;
  meta["threshold"] = threshold;
  sections["meta"] = meta.dump();
  write_sections(path, kPredictorMagic, sections);
}

namespace {

// The kind a predictor file's meta names; throws InputError naming `path`
// when it is not a file's kind.
PredictorKind file_kind(const std::string& path, const std::string& text) {
  const std::optional<PredictorKind> kind = value_of(predictor_kind_names(), text);
  if (!kind || *kind == PredictorKind::kLlm) throw InputError(path + ": unknown predictor kind '" + text + "'");
  return *kind;
}

}  // namespace

PredictorKind predictor_file_kind(const std::string& path) {
  if (!std::filesystem::exists(path)) throw MissingFile(path + ": missing predictor");
  const Sections s = read_sections(path, kPredictorMagic);
  std::string text;
  try {
    text = json::parse(s.at("meta")).at("kind").get<std::string>();
  } catch (const std::exception& e) {
    throw InputError(path + ": corrupt predictor meta (" + e.what() + ")");
  }
  return file_kind(path, text);
}

std::unique_ptr<Predictor> load_predictor(const std::string& path, const sim::EnvConfig& config) {
  if (!std::filesystem::exists(path))
    throw MissingFile(path + ": missing predictor (fit one with: sarad fit-predictor --kind gbdt-lr --data DIR --out " + path + ")");
  const Sections s = read_sections(path, kPredictorMagic);
  try {
    if (!s.count("meta")) throw CorruptData("no meta section");
    const json meta = json::parse(s.at("meta"));
    const json expected = layout_of(config);
    for (const auto& [key, value] : expected.items()) {
      if (meta.value(key, json()) != value)
        throw InputError(path + ": made for " + key + " = " + meta.value(key, json()).dump() + ", this env has " + value.dump());
    }
    const PredictorKind kind = file_kind(path, meta.at("kind").get<std::string>());
    const auto section = [&](const char* name) -> const std::string& {
      if (!s.count(name)) throw CorruptData(std::string("no ") + name + " section");
      return s.at(name);
    };
    std::unique_ptr<Predictor> p;
    if (kind == PredictorKind::kGbdtLr) {
      p = std::make_unique<GbdtLr>(
          GbdtLr::from_sections(section("trees"), section("lr"), section("xgboost.json"), feature_count(config)));
    } else {
      p = NeuralPredictor::from_section(section("network"), config);
    }
    p->set_calibration_w(meta.at("calibration_w").get<double>());
    p->set_threshold(meta.at("threshold").get<double>());
    return p;
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt predictor (" + e.what() + ")");
  } catch (const json::exception& e) {
    throw InputError(path + ": corrupt predictor meta (" + e.what() + ")");
  }
}

std::unique_ptr<Predictor> make_llm_predictor(const llm::Settings& settings, const std::string& fallback_path,
                                              const sim::EnvConfig& config) {
  return std::make_unique<LlmPredictor>(settings, load_predictor(fallback_path, config));
}

}  // namespace sarad::safety
