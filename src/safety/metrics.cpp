#include "safety/metrics.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <numeric>

namespace sarad::safety {
namespace {

std::vector<size_t> by_score_descending(const std::vector<double>& scores) {
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] > scores[b]; });
  return order;
}

}  // namespace

double roc_auc(const std::vector<double>& scores, const std::vector<uint8_t>& labels) {
  // Mann-Whitney U over rank groups of equal scores
  std::vector<size_t> order = by_score_descending(scores);
  double positives = 0, negatives = 0, area = 0;
  size_t i = 0;
  while (i < order.size()) {
    size_t j = i;
    double group_pos = 0, group_neg = 0;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) {
      (labels[order[j]] ? group_pos : group_neg) += 1;
      ++j;
    }
    area += group_neg * (positives + 0.5 * group_pos);
    positives += group_pos;
    negatives += group_neg;
    i = j;
  }
  return positives > 0 && negatives > 0 ? area / (positives * negatives) : 0.5;
}

double average_precision(const std::vector<double>& scores, const std::vector<uint8_t>& labels) {
  std::vector<size_t> order = by_score_descending(scores);
  const double positives = static_cast<double>(std::count(labels.begin(), labels.end(), 1));
  if (positives == 0) return 0;
  double tp = 0, seen = 0, ap = 0;
  size_t i = 0;
  while (i < order.size()) {
    size_t j = i;
    double group_tp = 0;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) {
      group_tp += labels[order[j]];
      ++j;
    }
    tp += group_tp;
    seen += static_cast<double>(j - i);
    ap += group_tp / positives * (tp / seen);
    i = j;
  }
  return ap;
}

double threshold_at_fpr(const std::vector<double>& scores, const std::vector<uint8_t>& labels, double fpr) {
  std::vector<double> negative;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!labels[i]) negative.push_back(scores[i]);
  }
  if (negative.empty()) return 0;
  std::sort(negative.begin(), negative.end(), std::greater<>());
  // at most floor(fpr * n) negatives may lie above the threshold
  const size_t allowed = static_cast<size_t>(fpr * static_cast<double>(negative.size()));
  return allowed < negative.size() ? negative[allowed] : negative.back() - 1;
}

double recall_above(const std::vector<double>& scores, const std::vector<uint8_t>& labels, double threshold) {
  double positives = 0, caught = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!labels[i]) continue;
    positives += 1;
    caught += scores[i] > threshold;
  }
  return positives > 0 ? caught / positives : 0;
}

double brier(const std::vector<double>& p, const std::vector<uint8_t>& labels) {
  double sum = 0;
  for (size_t i = 0; i < p.size(); ++i) sum += (p[i] - labels[i]) * (p[i] - labels[i]);
  return p.empty() ? 0 : sum / static_cast<double>(p.size());
}

std::string metrics_json(const std::vector<double>& scores, const std::vector<uint8_t>& labels, double threshold,
                         bool probabilities) {
  const double t1 = threshold_at_fpr(scores, labels, 0.01), t5 = threshold_at_fpr(scores, labels, 0.05);
  double false_positives = 0, negatives = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (labels[i]) continue;
    negatives += 1;
    false_positives += scores[i] > threshold;
  }
  nlohmann::json j = {{"rows", scores.size()},
                      {"positives", std::count(labels.begin(), labels.end(), 1)},
                      {"roc_auc", roc_auc(scores, labels)},
                      {"pr_auc", average_precision(scores, labels)},
                      {"recall_at_1pct_fpr", recall_above(scores, labels, t1)},
                      {"recall_at_5pct_fpr", recall_above(scores, labels, t5)},
                      {"threshold", threshold},
                      {"recall_at_threshold", recall_above(scores, labels, threshold)},
                      {"fpr_at_threshold", negatives > 0 ? false_positives / negatives : 0.0}};
  if (probabilities) j["brier"] = brier(scores, labels);
  return j.dump();
}

}  // namespace sarad::safety
