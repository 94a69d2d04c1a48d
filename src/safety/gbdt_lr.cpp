#include "safety/gbdt_lr.h"

#include <linear.h>
#include <xgboost/c_api.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "base/binary_io.h"

namespace sarad::safety {
namespace {

using nlohmann::json;

void check(int status) {
  if (status != 0) throw std::runtime_error(std::string("XGBoost: ") + XGBGetLastError());
}

// Owning handles of the C API.
struct Matrix {
  DMatrixHandle h = nullptr;
  Matrix(const float* x, size_t rows, int columns) {
    check(XGDMatrixCreateFromMat(x, rows, static_cast<bst_ulong>(columns), std::nanf(""), &h));
  }
  ~Matrix() { XGDMatrixFree(h); }
};
struct Booster {
  BoosterHandle h = nullptr;
  explicit Booster(Matrix* train) { check(XGBoosterCreate(train ? &train->h : nullptr, train ? 1 : 0, &h)); }
  ~Booster() { XGBoosterFree(h); }
};

std::vector<float> gather(const Dataset& d, const std::vector<size_t>& rows) {
  std::vector<float> x;
  x.reserve(rows.size() * static_cast<size_t>(d.feature_count));
  for (size_t r : rows) x.insert(x.end(), d.row(r), d.row(r) + d.feature_count);
  return x;
}

// The trees and base score of an XGBoost JSON model.
void parse_model(const std::string& text, std::vector<Tree>* trees, double* base_margin) {
  const json j = json::parse(text);
  const json& learner = j.at("learner");
  const double base_score = std::stod(learner.at("learner_model_param").at("base_score").get<std::string>());
  *base_margin = std::log(base_score / (1 - base_score));
  for (const json& t : learner.at("gradient_booster").at("model").at("trees")) {
    Tree tree;
    tree.left = t.at("left_children").get<std::vector<int32_t>>();
    tree.right = t.at("right_children").get<std::vector<int32_t>>();
    tree.feature = t.at("split_indices").get<std::vector<int32_t>>();
    tree.threshold = t.at("split_conditions").get<std::vector<float>>();
    for (const json& v : t.at("default_left")) tree.default_left.push_back(static_cast<uint8_t>(v.get<int>()));
    const size_t n = tree.left.size();
    if (tree.right.size() != n || tree.feature.size() != n || tree.threshold.size() != n || tree.default_left.size() != n)
      throw std::runtime_error("XGBoost model: inconsistent tree arrays");
    tree.value = tree.threshold;  // a leaf's "split condition" is its value
    tree.leaf_ordinal.assign(n, -1);
    for (size_t node = 0; node < n; ++node) {
      if (tree.left[node] == -1) tree.leaf_ordinal[node] = tree.leaves++;
    }
    trees->push_back(std::move(tree));
  }
}

void quiet(const char*) {}

}  // namespace

int Tree::leaf_node(const float* x) const {
  int node = 0;
  while (left[static_cast<size_t>(node)] != -1) {
    const size_t k = static_cast<size_t>(node);
    const float v = x[feature[k]];
    const bool go_left = std::isnan(v) ? default_left[k] != 0 : v < threshold[k];
    node = go_left ? left[k] : right[k];
  }
  return node;
}

GbdtLr GbdtLr::fit(const Dataset& d, const std::vector<size_t>& tree_rows, const std::vector<size_t>& lr_rows,
                   const GbdtLrOptions& o, double base_rate) {
  GbdtLr model;
  model.calibration_w_ = base_rate > 0 && base_rate < 1 ? base_rate / (1 - base_rate) : 1;
  {
    const std::vector<float> x = gather(d, tree_rows);
    std::vector<float> y;
    for (size_t r : tree_rows) y.push_back(static_cast<float>(d.label[r]));
    Matrix train(x.data(), tree_rows.size(), d.feature_count);
    check(XGDMatrixSetFloatInfo(train.h, "label", y.data(), y.size()));
    Booster booster(&train);
    const std::vector<std::pair<std::string, std::string>> params = {
        {"objective", "binary:logistic"}, {"tree_method", "hist"},  {"max_depth", std::to_string(o.max_depth)},
        {"eta", std::to_string(o.eta)},   {"nthread", "1"},         {"seed", std::to_string(o.seed)},
        {"base_score", "0.5"},            {"verbosity", "0"}};
    for (const auto& [k, v] : params) check(XGBoosterSetParam(booster.h, k.c_str(), v.c_str()));
    for (int i = 0; i < o.trees; ++i) check(XGBoosterUpdateOneIter(booster.h, i, train.h));
    bst_ulong length = 0;
    const char* buffer = nullptr;
    check(XGBoosterSaveModelToBuffer(booster.h, R"({"format": "json"})", &length, &buffer));
    model.xgboost_json_.assign(buffer, length);
  }
  parse_model(model.xgboost_json_, &model.trees_, &model.base_margin_);
  int columns = 0;
  for (const Tree& t : model.trees_) {
    model.leaf_offset_.push_back(columns);
    columns += t.leaves;
  }
  // the regression on the other half: one active leaf column per tree
  const size_t n_trees = model.trees_.size();
  std::vector<feature_node> nodes(lr_rows.size() * (n_trees + 2));
  std::vector<feature_node*> rows(lr_rows.size());
  std::vector<double> y(lr_rows.size());
  for (size_t i = 0; i < lr_rows.size(); ++i) {
    feature_node* row = &nodes[i * (n_trees + 2)];
    rows[i] = row;
    const float* x = d.row(lr_rows[i]);
    for (size_t t = 0; t < n_trees; ++t) {
      const Tree& tree = model.trees_[t];
      row[t] = {model.leaf_offset_[t] + tree.leaf_ordinal[static_cast<size_t>(tree.leaf_node(x))] + 1, 1.0};
    }
    row[n_trees] = {columns + 1, 1.0};  // the bias column
    row[n_trees + 1] = {-1, 0.0};
    y[i] = d.label[lr_rows[i]];
  }
  problem prob{};
  prob.l = static_cast<int>(lr_rows.size());
  prob.n = columns + 1;
  prob.y = y.data();
  prob.x = rows.data();
  prob.bias = -1;  // the bias is the explicit last column
  parameter param{};
  param.solver_type = L2R_LR;
  param.eps = 0.01;
  param.C = o.lr_c;
  set_print_string_function(&quiet);
  if (const char* error = check_parameter(&prob, &param)) throw std::runtime_error(std::string("liblinear: ") + error);
  struct model* lr = train(&prob, &param);
  int labels[2] = {0, 0};
  get_labels(lr, labels);
  const double sign = labels[0] == 1 ? 1 : -1;  // liblinear's w scores its first label
  model.weights_.resize(static_cast<size_t>(columns));
  for (int c = 0; c < columns; ++c) model.weights_[static_cast<size_t>(c)] = sign * lr->w[c];
  model.bias_ = sign * lr->w[columns];
  free_and_destroy_model(&lr);
  return model;
}

double GbdtLr::tree_margin(const float* x) const {
  double margin = base_margin_;
  for (const Tree& t : trees_) margin += t.value[static_cast<size_t>(t.leaf_node(x))];
  return margin;
}

void GbdtLr::leaf_nodes(const float* x, int32_t* out) const {
  for (size_t t = 0; t < trees_.size(); ++t) out[t] = trees_[t].leaf_node(x);
}

double GbdtLr::risk_of_features(const float* x) {
  double z = bias_;
  for (size_t t = 0; t < trees_.size(); ++t) {
    const Tree& tree = trees_[t];
    z += weights_[static_cast<size_t>(leaf_offset_[t] + tree.leaf_ordinal[static_cast<size_t>(tree.leaf_node(x))])];
  }
  return 1 / (1 + std::exp(-z));
}

void GbdtLr::write_sections(std::map<std::string, std::string>* sections) const {
  std::ostringstream trees, lr;
  write_pod(trees, static_cast<uint64_t>(trees_.size()));
  for (const Tree& t : trees_) {
    write_vector(trees, t.left);
    write_vector(trees, t.right);
    write_vector(trees, t.feature);
    write_vector(trees, t.threshold);
    write_vector(trees, t.default_left);
    write_vector(trees, t.value);
  }
  write_vector(lr, weights_);
  write_pod(lr, bias_);
  write_pod(lr, base_margin_);
  (*sections)["trees"] = trees.str();
  (*sections)["lr"] = lr.str();
  (*sections)["xgboost.json"] = xgboost_json_;
}

GbdtLr GbdtLr::from_sections(const std::string& trees_bytes, const std::string& lr_bytes, const std::string& xgboost_json,
                             int feature_count) {
  GbdtLr model;
  model.xgboost_json_ = xgboost_json;
  std::istringstream trees(trees_bytes), lr(lr_bytes);
  constexpr uint64_t kMaxNodes = 1 << 20;
  const auto n = read_pod<uint64_t>(trees);
  if (n > 100000) throw CorruptData("implausible tree count");
  int columns = 0;
  for (uint64_t k = 0; k < n; ++k) {
    Tree t;
    t.left = read_vector<int32_t>(trees, kMaxNodes);
    t.right = read_vector<int32_t>(trees, kMaxNodes);
    t.feature = read_vector<int32_t>(trees, kMaxNodes);
    t.threshold = read_vector<float>(trees, kMaxNodes);
    t.default_left = read_vector<uint8_t>(trees, kMaxNodes);
    t.value = read_vector<float>(trees, kMaxNodes);
    const size_t nodes = t.left.size();
    if (nodes == 0 || t.right.size() != nodes || t.feature.size() != nodes || t.threshold.size() != nodes ||
        t.default_left.size() != nodes || t.value.size() != nodes)
      throw CorruptData("inconsistent tree");
    t.leaf_ordinal.assign(nodes, -1);
    for (size_t node = 0; node < nodes; ++node) {
      const bool leaf = t.left[node] == -1;
      if (leaf) {
        t.leaf_ordinal[node] = t.leaves++;
      } else if (t.left[node] <= static_cast<int32_t>(node) || t.right[node] <= static_cast<int32_t>(node) ||
                 t.left[node] >= static_cast<int32_t>(nodes) || t.right[node] >= static_cast<int32_t>(nodes) ||
                 t.feature[node] < 0 || t.feature[node] >= feature_count) {
        throw CorruptData("bad tree node");
      }
    }
    model.leaf_offset_.push_back(columns);
    columns += t.leaves;
    model.trees_.push_back(std::move(t));
  }
  model.weights_ = read_vector<double>(lr, kMaxNodes * 64);
  model.bias_ = read_pod<double>(lr);
  model.base_margin_ = read_pod<double>(lr);
  if (static_cast<int>(model.weights_.size()) != columns) throw CorruptData("regression of another tree set");
  return model;
}

namespace {

// XGBoost's own prediction of `type` (1 = margin, 6 = leaf node ids).
std::vector<float> xgboost_predict(const std::string& xgboost_json, const float* x, size_t rows, int feature_count,
                                   int type) {
  Booster booster(nullptr);
  check(XGBoosterLoadModelFromBuffer(booster.h, xgboost_json.data(), xgboost_json.size()));
  Matrix m(x, rows, feature_count);
  const bst_ulong* shape = nullptr;
  bst_ulong dims = 0;
  const float* result = nullptr;
  const std::string config = R"({"type": )" + std::to_string(type) +
                             R"(, "training": false, "iteration_begin": 0, "iteration_end": 0, "strict_shape": false})";
  check(XGBoosterPredictFromDMatrix(booster.h, m.h, config.c_str(), &shape, &dims, &result));
  size_t count = 1;
  for (bst_ulong k = 0; k < dims; ++k) count *= shape[k];
  return std::vector<float>(result, result + count);  // copied before the booster goes
}

}  // namespace

std::vector<int32_t> xgboost_leaf_nodes(const std::string& xgboost_json, const float* x, size_t rows, int feature_count) {
  const std::vector<float> nodes = xgboost_predict(xgboost_json, x, rows, feature_count, 6);
  return std::vector<int32_t>(nodes.begin(), nodes.end());
}

std::vector<float> xgboost_margins(const std::string& xgboost_json, const float* x, size_t rows, int feature_count) {
  return xgboost_predict(xgboost_json, x, rows, feature_count, 1);
}

}  // namespace sarad::safety
