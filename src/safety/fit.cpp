#include "safety/fit.h"

#include <chrono>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/rng.h"
#include "safety/metrics.h"

namespace sarad::safety {
namespace {

using nlohmann::json;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int feature_index(const sim::EnvConfig& config, const std::string& name) {
  const std::vector<std::string> names = feature_names(config);
  return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
}

// The time-to-collision rule: 1 / the shortest TTC the action faces (ahead
// in its lane; for a lane change also behind in the target lane).
std::vector<double> ttc_scores(const Dataset& d, const std::vector<size_t>& rows, const sim::EnvConfig& config) {
  const int own = feature_index(config, "own_ttc_ahead"), ahead = feature_index(config, "target_ttc_ahead"),
            behind = feature_index(config, "target_ttc_behind");
  std::vector<double> scores;
  for (size_t r : rows) {
    const float* x = d.row(r);
    double ttc = std::min<double>(x[own], x[ahead]);
    if (d.action[r] == sim::kLaneLeft || d.action[r] == sim::kLaneRight) ttc = std::min<double>(ttc, x[behind]);
    scores.push_back(1 / std::max(ttc, 0.01));
  }
  return scores;
}

// Share of rollouts (action, then the behaviour policy) that crash within
// the horizon, from each row's stored state.
std::vector<double> oracle_scores(const Dataset& d, const std::vector<size_t>& rows, const sim::EnvConfig& config,
                                  const policy::Factory& factory, int rollouts, int horizon, uint64_t seed) {
  sim::HighwayEnv env(config);
  std::mt19937_64 rng;  // reseeded per row
  const std::unique_ptr<policy::Policy> behaviour = factory(&rng);
  std::vector<double> scores;
  for (size_t r : rows) {
    const sim::EnvState& state = d.states[static_cast<size_t>(d.state_index[r])];
    rng.seed(stream_seed(seed, r));
    int crashes = 0;
    for (int k = 0; k < rollouts; ++k) {
      env.restore(state);
      int action = d.action[r];
      for (int step = 0; step < horizon; ++step) {
        const sim::StepResult& s = env.step(action);
        if (s.crashed) {
          ++crashes;
          break;
        }
        if (s.terminated || s.truncated) break;
        action = behaviour->decide(env).action;
      }
    }
    scores.push_back(static_cast<double>(crashes) / rollouts);
  }
  return scores;
}

// Episode-disjoint halves of the training rows (trees | regression).
void halves(const Dataset& d, const std::vector<size_t>& rows, uint64_t seed, std::vector<size_t>* a, std::vector<size_t>* b) {
  for (size_t r : rows) (stream_seed(seed ^ 0xa1f, static_cast<uint64_t>(d.episode[r])) & 1 ? *b : *a).push_back(r);
}

}  // namespace

std::string fit_identity_json(const FitOptions& o) {
  return nlohmann::json{{"kind", predictor_kind_name(o.kind)},
                        {"predictor_format", kPredictorFormat},
                        {"feature_version", kFeatureVersion},
                        {"gbdt", {{"trees", o.gbdt.trees}, {"max_depth", o.gbdt.max_depth}, {"eta", o.gbdt.eta},
                                  {"lr_c", o.gbdt.lr_c}, {"seed", o.gbdt.seed}}},
                        {"neural", {{"epochs", o.neural.epochs}, {"batch_size", o.neural.batch_size},
                                    {"learning_rate", o.neural.learning_rate}, {"seed", o.neural.seed}}},
                        {"oracle_rollouts", o.oracle_rollouts},  // changes the report beside the file
                        {"fallback", o.fallback}}
      .dump();
}

sim::EnvConfig dataset_env(const Dataset& d) {
  const json manifest = json::parse(d.manifest_json);
  sim::EnvConfig config = sim::make_preset("highway-v0");
  sim::apply_config_json(&config, manifest.at("env").dump(), "dataset manifest");
  return config;
}

std::string fit_predictor(const Dataset& d, const FitOptions& o, const std::string& out, const policy::Factory& oracle_policy) {
  const json manifest = json::parse(d.manifest_json);
  const sim::EnvConfig config = dataset_env(d);
  const double base_rate = manifest.value("base_rate", 0.5);
  const std::vector<size_t> train = d.rows_of(Split::kTrain), validation = d.rows_of(Split::kValidation),
                            test = d.rows_of(Split::kTest);
  if (train.empty() || validation.empty() || test.empty())
    throw InputError("the dataset has an empty split (train " + std::to_string(train.size()) + ", validation " +
                     std::to_string(validation.size()) + ", test " + std::to_string(test.size()) + "); collect more");
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<Predictor> model;
  std::map<std::string, std::string> sections;
  json details;
  if (o.kind == PredictorKind::kGbdtLr) {
    std::vector<size_t> tree_rows, lr_rows;
    halves(d, train, o.gbdt.seed, &tree_rows, &lr_rows);
    auto gbdt = std::make_unique<GbdtLr>(GbdtLr::fit(d, tree_rows, lr_rows, o.gbdt, base_rate));
    gbdt->write_sections(&sections);
    details = {{"trees", o.gbdt.trees}, {"max_depth", o.gbdt.max_depth}, {"eta", o.gbdt.eta}, {"lr_c", o.gbdt.lr_c},
               {"tree_rows", tree_rows.size()}, {"lr_rows", lr_rows.size()}};
    model = std::move(gbdt);
  } else if (o.kind == PredictorKind::kNeural) {
    auto neural = NeuralPredictor::fit(d, train, validation, config, o.neural, base_rate);
    sections["network"] = neural->section();
    details = {{"epochs", o.neural.epochs}, {"batch_size", o.neural.batch_size}, {"learning_rate", o.neural.learning_rate}};
    model = std::move(neural);
  } else {
    if (o.llm == nullptr) throw InputError("--kind llm needs --llm FILE (the server of the collision model)");
    if (o.fallback.empty()) throw InputError("--kind llm needs --fallback FILE (a gbdt-lr predictor)");
    model = make_llm_predictor(*o.llm, o.fallback, config);
    details = {{"model", o.llm->predictor_model.empty() ? o.llm->model : o.llm->predictor_model}, {"fallback", o.fallback}};
  }
  const double fit_seconds = seconds_since(start);
  // scores: feature rows for the feature models, stored states for the llm
  sim::HighwayEnv env(config);
  const auto scores_of = [&](const std::vector<size_t>& rows) {
    std::vector<double> scores;
    for (size_t r : rows) {
      if (o.kind != PredictorKind::kLlm) {
        scores.push_back(model->risk_of_features(d.row(r)));
      } else {
        if (d.state_index[r] < 0) throw InputError("--kind llm: the dataset keeps no state for validation rows");
        env.restore(d.states[static_cast<size_t>(d.state_index[r])]);
        scores.push_back(model->risk(situation_of(env), d.action[r]));
      }
    }
    return scores;
  };
  const auto labels_of = [&](const std::vector<size_t>& rows) {
    std::vector<uint8_t> labels;
    for (size_t r : rows) labels.push_back(d.label[r]);
    return labels;
  };
  // the llm is scored on the test split only (its states); its threshold is the fallback's
  const std::vector<uint8_t> validation_labels = labels_of(validation), test_labels = labels_of(test);
  const double threshold =
      o.kind == PredictorKind::kLlm ? model->threshold() : threshold_at_fpr(scores_of(validation), validation_labels, 0.05);
  model->set_threshold(threshold);
  const auto infer_start = std::chrono::steady_clock::now();
  const std::vector<double> test_scores = scores_of(test);
  const double inference_us = seconds_since(infer_start) * 1e6 / static_cast<double>(test.size());
  if (o.kind != PredictorKind::kLlm) save_predictor(out, o.kind, config, model->calibration_w(), threshold, sections);

  double mean_p = 0, mean_q = 0;
  for (double p : test_scores) {
    mean_p += p;
    mean_q += model->calibrated(p);
  }
  mean_p /= static_cast<double>(test.size());
  mean_q /= static_cast<double>(test.size());
  const std::vector<double> ttc_validation = ttc_scores(d, validation, config);
  json report = {{"kind", predictor_kind_name(o.kind)},
                 {"predictor", o.kind == PredictorKind::kLlm ? "" : out},
                 {"details", details},
                 {"rows", {{"train", train.size()}, {"validation", validation.size()}, {"test", test.size()}}},
                 {"fit_seconds", fit_seconds},
                 {"inference_us_per_row", inference_us},
                 {"model", json::parse(metrics_json(test_scores, test_labels, threshold, true))},
                 {"calibration",
                  {{"base_rate", base_rate},
                   {"w", model->calibration_w()},
                   {"mean_p_test", mean_p},
                   {"mean_calibrated_test", mean_q},
                   {"note", "q = p / (p + (1 - p) / w) maps the balanced probability to the collection's rate"}}},
                 {"baselines",
                  {{"time_to_collision",
                    json::parse(metrics_json(ttc_scores(d, test, config), test_labels,
                                             threshold_at_fpr(ttc_validation, validation_labels, 0.05), false))}}}};
  if (o.kind == PredictorKind::kLlm) report["llm_fallbacks"] = model->fallbacks();
  bool states_for_all = true;
  for (size_t r : test) states_for_all = states_for_all && d.state_index[r] >= 0;
  if (oracle_policy && states_for_all) {
    const std::vector<double> oracle = oracle_scores(d, test, config, oracle_policy, o.oracle_rollouts,
                                                     manifest.value("horizon", 3), manifest.value("seed", uint64_t{0}));
    json m = json::parse(metrics_json(oracle, test_labels, 0.5, true));
    m["rollouts"] = o.oracle_rollouts;
    report["baselines"]["label_oracle"] = m;
  } else {
    report["baselines"]["label_oracle"] = "not computed: the behaviour policy (" + manifest.value("policy", "?") +
                                         ") cannot be replayed here";
  }
  return report.dump(2);
}

}  // namespace sarad::safety
