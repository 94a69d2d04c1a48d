// Scores of a binary risk predictor (spec llm-rag-safety.md s.4.3).
// `scores`: higher = riskier; `labels`: 1 = collision within the horizon.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sarad::safety {

double roc_auc(const std::vector<double>& scores, const std::vector<uint8_t>& labels);  // ties count half
double average_precision(const std::vector<double>& scores, const std::vector<uint8_t>& labels);  // PR-AUC, non-interpolated
// The smallest threshold t whose false-positive rate (score > t) is at most `fpr`.
double threshold_at_fpr(const std::vector<double>& scores, const std::vector<uint8_t>& labels, double fpr);
// The share of positives scored above `threshold`.
double recall_above(const std::vector<double>& scores, const std::vector<uint8_t>& labels, double threshold);
// Mean squared error of probabilities.
double brier(const std::vector<double>& probabilities, const std::vector<uint8_t>& labels);

// All of the above as a JSON object; `threshold` is the operating point
// (brier only when `probabilities` says the scores are probabilities).
std::string metrics_json(const std::vector<double>& scores, const std::vector<uint8_t>& labels, double threshold,
                         bool probabilities);

}  // namespace sarad::safety
