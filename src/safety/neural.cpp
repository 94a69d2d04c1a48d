#include "safety/neural.h"

#include <torch/torch.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "base/binary_io.h"
#include "rl/torch_io.h"

namespace sarad::safety {
namespace {

constexpr int kEmbed = 32;
constexpr int kHidden = 64;

struct NetImpl : torch::nn::Module {
  NetImpl(int rows, int columns, int extra)
      : embed(register_module("embed", torch::nn::Linear(columns, kEmbed))),
        key(register_module("key", torch::nn::Linear(kEmbed, kEmbed))),
        value(register_module("value", torch::nn::Linear(kEmbed, kEmbed))),
        query(register_module("query", torch::nn::Linear(kEmbed, kEmbed))),
        hidden(register_module("hidden", torch::nn::Linear(2 * kEmbed + extra, kHidden))),
        out(register_module("out", torch::nn::Linear(kHidden, 1))),
        rows_(rows),
        columns_(columns) {}

  // x: n x features (standardised); the first rows x columns are the vehicle rows
  torch::Tensor forward(const torch::Tensor& x) {
    const int64_t n = x.size(0), obs = rows_ * columns_;
    const torch::Tensor vehicles = x.narrow(1, 0, obs).reshape({n, rows_, columns_});
    const torch::Tensor e = torch::relu(embed(vehicles));                // n x rows x E
    const torch::Tensor ego = e.select(1, 0);                            // n x E
    const torch::Tensor others = e.narrow(1, 1, rows_ - 1);              // n x (rows-1) x E
    const torch::Tensor scores = torch::bmm(key(others), query(ego).unsqueeze(2)).squeeze(2) / std::sqrt(double(kEmbed));
    const torch::Tensor context = torch::bmm(torch::softmax(scores, 1).unsqueeze(1), value(others)).squeeze(1);
    const torch::Tensor rest = x.narrow(1, obs, x.size(1) - obs);
    return out(torch::relu(hidden(torch::cat({ego, context, rest}, 1)))).squeeze(1);
  }

  torch::nn::Linear embed, key, value, query, hidden, out;
  int rows_, columns_;
};
TORCH_MODULE(Net);

}  // namespace

struct NeuralPredictor::Impl {
  explicit Impl(const sim::EnvConfig& c)
      : rows(c.observation.vehicles_count),
        columns(static_cast<int>(c.observation.features.size())),
        features(feature_count(c)),
        net(rows, columns, features - rows * columns),
        mean(static_cast<size_t>(features), 0.0f),
        scale(static_cast<size_t>(features), 1.0f) {}
  int rows, columns, features;
  Net net;
  std::vector<float> mean, scale;  // standardisation: (x - mean) * scale

  torch::Tensor standardised(const float* x, int64_t n) const {
    torch::Tensor t = torch::from_blob(const_cast<float*>(x), {n, features}, torch::kFloat32).clone();
    const torch::Tensor m = torch::from_blob(const_cast<float*>(mean.data()), {1, features}, torch::kFloat32);
    const torch::Tensor s = torch::from_blob(const_cast<float*>(scale.data()), {1, features}, torch::kFloat32);
    return (t - m) * s;
  }
};

NeuralPredictor::NeuralPredictor(const sim::EnvConfig& config) : impl_(std::make_unique<Impl>(config)) {}
void require_neural_predictor() {}

NeuralPredictor::~NeuralPredictor() = default;

std::unique_ptr<NeuralPredictor> NeuralPredictor::fit(const Dataset& d, const std::vector<size_t>& train_rows,
                                                      const std::vector<size_t>& validation_rows,
                                                      const sim::EnvConfig& config, const NeuralOptions& o,
                                                      double base_rate) {
  torch::manual_seed(o.seed);
  std::unique_ptr<NeuralPredictor> p(new NeuralPredictor(config));
  Impl& m = *p->impl_;
  p->calibration_w_ = base_rate > 0 && base_rate < 1 ? base_rate / (1 - base_rate) : 1;
  const auto gather = [&](const std::vector<size_t>& rows, std::vector<float>* x, std::vector<float>* y) {
    for (size_t r : rows) {
      x->insert(x->end(), d.row(r), d.row(r) + d.feature_count);
      y->push_back(static_cast<float>(d.label[r]));
    }
  };
  std::vector<float> train_x, train_y, val_x, val_y;
  gather(train_rows, &train_x, &train_y);
  gather(validation_rows, &val_x, &val_y);
  for (int k = 0; k < m.features; ++k) {
    double sum = 0, square = 0;
    for (size_t i = 0; i < train_rows.size(); ++i) {
      const double v = train_x[i * static_cast<size_t>(m.features) + static_cast<size_t>(k)];
      sum += v;
      square += v * v;
    }
    const double n = static_cast<double>(std::max<size_t>(train_rows.size(), 1));
    const double mean = sum / n, sd = std::sqrt(std::max(square / n - mean * mean, 0.0));
    m.mean[static_cast<size_t>(k)] = static_cast<float>(mean);
    m.scale[static_cast<size_t>(k)] = sd > 1e-6 ? static_cast<float>(1 / sd) : 1.0f;
  }
  const torch::Tensor x = m.standardised(train_x.data(), static_cast<int64_t>(train_rows.size()));
  const torch::Tensor y = torch::from_blob(train_y.data(), {static_cast<int64_t>(train_y.size())}, torch::kFloat32).clone();
  const torch::Tensor vx = m.standardised(val_x.data(), static_cast<int64_t>(validation_rows.size()));
  const torch::Tensor vy = torch::from_blob(val_y.data(), {static_cast<int64_t>(val_y.size())}, torch::kFloat32).clone();
  torch::optim::Adam optimizer(m.net->parameters(), torch::optim::AdamOptions(o.learning_rate));
  std::mt19937_64 rng(o.seed);
  std::vector<int64_t> order(train_rows.size());
  std::iota(order.begin(), order.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  std::string best_state;
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    m.net->train();
    for (size_t first = 0; first < order.size(); first += static_cast<size_t>(o.batch_size)) {
      const size_t n = std::min(order.size() - first, static_cast<size_t>(o.batch_size));
      const torch::Tensor index = torch::from_blob(order.data() + first, {static_cast<int64_t>(n)}, torch::kInt64);
      const torch::Tensor loss =
          torch::binary_cross_entropy_with_logits(m.net->forward(x.index_select(0, index)), y.index_select(0, index));
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
    }
    m.net->eval();
    torch::NoGradGuard no_grad;
    const double validation_loss =
        validation_rows.empty() ? 0.0 : torch::binary_cross_entropy_with_logits(m.net->forward(vx), vy).item<double>();
    if (validation_rows.empty() || validation_loss < best) {
      best = validation_loss;
      std::ostringstream state;
      rl::save_module(*m.net, state);
      best_state = state.str();
    }
  }
  std::istringstream state(best_state);
  rl::load_module(*m.net, state);
  m.net->eval();
  return p;
}

std::string NeuralPredictor::section() const {
  std::ostringstream out;
  write_vector(out, impl_->mean);
  write_vector(out, impl_->scale);
  rl::save_module(*impl_->net, out);
  return out.str();
}

std::unique_ptr<NeuralPredictor> NeuralPredictor::from_section(const std::string& network, const sim::EnvConfig& config) {
  std::unique_ptr<NeuralPredictor> p(new NeuralPredictor(config));
  std::istringstream in(network);
  p->impl_->mean = read_vector<float>(in, 1 << 20);
  p->impl_->scale = read_vector<float>(in, 1 << 20);
  if (static_cast<int>(p->impl_->mean.size()) != p->impl_->features || p->impl_->scale.size() != p->impl_->mean.size())
    throw CorruptData("standardisation of another feature layout");
  rl::load_module(*p->impl_->net, in);
  p->impl_->net->eval();
  return p;
}

double NeuralPredictor::risk_of_features(const float* x) {
  torch::NoGradGuard no_grad;
  return torch::sigmoid(impl_->net->forward(impl_->standardised(x, 1))).item<double>();
}

}  // namespace sarad::safety
