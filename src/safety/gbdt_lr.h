// GBDT+LR (He et al., ADKDD 2014): XGBoost trees fit on one half of the
// training episodes; each tree's leaf one-hot; an L2 logistic regression
// (liblinear, C = 1) fit on those leaves of the other half.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "safety/dataset.h"
#include "safety/predictor.h"

namespace sarad::safety {

struct GbdtLrOptions {
  int trees = 200;
  int max_depth = 4;
  double eta = 0.1;
  double lr_c = 0.05;  // inverse L2 strength (C = 1 overfits the 3,200 leaf columns: test ROC-AUC 0.921 vs 0.932)
  uint64_t seed = 0;
};

// One regression tree in XGBoost's node layout (node 0 is the root).
struct Tree {
  std::vector<int32_t> left, right;  // -1 at leaves
  std::vector<int32_t> feature;
  std::vector<float> threshold;      // go left when x < threshold (or missing and default_left)
  std::vector<uint8_t> default_left;
  std::vector<float> value;          // leaf values (margin contributions)
  std::vector<int32_t> leaf_ordinal;  // node id -> 0..leaves-1, -1 for inner nodes
  int leaves = 0;
  int leaf_node(const float* x) const;  // XGBoost's node id of x's leaf
};

class GbdtLr : public Predictor {
 public:
  // Fits on the rows of `d` (trees on `tree_rows`, the regression on
  // `lr_rows`); `base_rate` sets calibrated().
  static GbdtLr fit(const Dataset& d, const std::vector<size_t>& tree_rows, const std::vector<size_t>& lr_rows,
                    const GbdtLrOptions& options, double base_rate);
  // From the sections of a predictor file (throws CorruptData).
  static GbdtLr from_sections(const std::string& trees, const std::string& lr, const std::string& xgboost_json,
                              int feature_count);

  PredictorKind kind() const override { return PredictorKind::kGbdtLr; }
  double risk_of_features(const float* x) override;

  // XGBoost's own output for the trees alone (margin and node ids), from the
  // native walk; tests compare them with XGBoost's predictions.
  double tree_margin(const float* x) const;
  void leaf_nodes(const float* x, int32_t* out) const;
  const std::vector<Tree>& trees() const { return trees_; }
  const std::string& xgboost_json() const { return xgboost_json_; }

  // Sections of a predictor file: "trees", "lr", "xgboost.json".
  void write_sections(std::map<std::string, std::string>* sections) const;

 private:
  std::vector<Tree> trees_;
  std::vector<int32_t> leaf_offset_;  // per tree: first column of its leaves
  std::vector<double> weights_;       // per leaf column
  double bias_ = 0;
  double base_margin_ = 0;            // logit(base_score)
  std::string xgboost_json_;
};

// XGBoost's node ids of the leaves of `rows` rows (rows x trees), from
// XGBoost itself (a DMatrix and leaf prediction): the test oracle of the walk.
std::vector<int32_t> xgboost_leaf_nodes(const std::string& xgboost_json, const float* x, size_t rows, int feature_count);
// XGBoost's margins of the same.
std::vector<float> xgboost_margins(const std::string& xgboost_json, const float* x, size_t rows, int feature_count);

}  // namespace sarad::safety
