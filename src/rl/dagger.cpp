#include "rl/dagger.h"

#include <torch/torch.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "base/binary_io.h"
#include "rl/torch_io.h"

namespace sarad::rl {
namespace {

// The student: Linear + ReLU layers of `hidden` widths, then the logits.
torch::nn::Sequential student_net(int in, const std::vector<int>& hidden, int num_actions) {
  torch::nn::Sequential net;
  int width = in;
  for (int h : hidden) {
    net->push_back(torch::nn::Linear(width, h));
    net->push_back(torch::nn::ReLU());
    width = h;
  }
  net->push_back(torch::nn::Linear(width, num_actions));
  return net;
}

// The network's shape goes first: LibTorch would load weights of another shape silently.
std::vector<int32_t> network_shape(const DaggerOptions& o, int obs_dim, int num_actions) {
  std::vector<int32_t> shape = {obs_dim, num_actions};
  shape.insert(shape.end(), o.net_arch.begin(), o.net_arch.end());
  return shape;
}

}  // namespace

double dagger_beta(const DaggerOptions& o, int64_t step, int64_t total_steps) {
  const double span = o.beta_fraction * static_cast<double>(total_steps);
  if (span <= 0) return o.beta_end;
  const double progress = std::min(1.0, static_cast<double>(step) / span);
  return o.beta_start + (o.beta_end - o.beta_start) * progress;
}

struct DaggerLearner::Impl {
  Impl(const DaggerOptions& o, int obs_dim, int num_actions)
      : net(student_net(obs_dim, o.net_arch, num_actions)),
        optimizer(net->parameters(), torch::optim::AdamOptions(o.learning_rate)) {}
  torch::nn::Sequential net;
  torch::optim::Adam optimizer;
};

DaggerLearner::DaggerLearner(const DaggerOptions& options, int obs_dim, int num_actions, int64_t total_steps,
                             uint64_t torch_seed, uint64_t sample_seed)
    : options_(options), obs_dim_(obs_dim), num_actions_(num_actions), total_steps_(total_steps), rng_(sample_seed) {
  const auto share = [](double v) { return v >= 0 && v <= 1; };
  if (!share(options.beta_start) || !share(options.beta_end) || !share(options.beta_fraction))
    throw std::invalid_argument("DAgger: beta_start, beta_end and beta_fraction must be within [0, 1]");
  if (options.buffer_size < 1 || options.batch_size < 1 || options.train_freq < 1 || options.gradient_steps < 1 ||
      options.learning_starts < 0)
    throw std::invalid_argument("DAgger: buffer_size, batch_size, train_freq and gradient_steps must be >= 1");
  if (options.net_arch.empty()) throw std::invalid_argument("DAgger: net_arch needs at least one layer");
  if (!(options.regret_weight >= 0)) throw std::invalid_argument("DAgger: regret_weight must be >= 0");
  torch::manual_seed(torch_seed);
  impl_ = std::make_unique<Impl>(options, obs_dim, num_actions);
  obs_.resize(static_cast<size_t>(options.buffer_size) * obs_dim);
  label_.resize(static_cast<size_t>(options.buffer_size));
  if (options.regret_weight > 0) regret_.resize(static_cast<size_t>(options.buffer_size) * num_actions);
  next_update_ = options.train_freq;
}

DaggerLearner::~DaggerLearner() = default;

void DaggerLearner::act(const float* obs, int n, int64_t first_step, Choice* out) {
  student_action_.resize(static_cast<size_t>(n));
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor best =
        impl_->net->forward(torch::from_blob(const_cast<float*>(obs), {n, obs_dim_})).argmax(1).contiguous();
    for (int i = 0; i < n; ++i) student_action_[static_cast<size_t>(i)] = static_cast<int>(best.data_ptr<int64_t>()[i]);
  }
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int i = 0; i < n; ++i) {
    const double beta = dagger_beta(options_, first_step + i, total_steps_);
    const bool teacher = uniform(rng_) < beta;
    out[i] = {student_action_[static_cast<size_t>(i)], teacher ? ActionSource::kExpert : ActionSource::kAgent, beta};
    out[i].label = true;
  }
}

void DaggerLearner::observe(const Transition& t) {
  if (t.penalty || t.teacher_action < 0) return;
  const size_t slot = static_cast<size_t>(written_ % options_.buffer_size);
  std::copy(t.obs, t.obs + obs_dim_, obs_.begin() + slot * obs_dim_);
  label_[slot] = static_cast<uint8_t>(t.teacher_action);
  if (!regret_.empty()) {
    if (t.teacher_values == nullptr)
      throw std::invalid_argument("DAgger: regret_weight > 0 needs a teacher with action values (the planner)");
    const double best = *std::max_element(t.teacher_values, t.teacher_values + num_actions_);
    for (int a = 0; a < num_actions_; ++a)
      regret_[slot * num_actions_ + a] = static_cast<float>(best - t.teacher_values[a]);
  }
  ++written_;
  ++stats_.labels;
  if (is_expert(t.source)) ++stats_.teacher_steps;
  if (t.source == ActionSource::kAgent && static_cast<size_t>(t.env) < student_action_.size()) {
    ++own_labels_;
    own_agreements_ += student_action_[static_cast<size_t>(t.env)] == t.teacher_action;
  }
}

int DaggerLearner::update(int64_t step) {
  if (step < next_update_ || written_ < std::max(options_.learning_starts, 1)) return 0;
  while (next_update_ <= step) next_update_ += options_.train_freq;
  const int64_t kept = std::min<int64_t>(written_, options_.buffer_size);
  std::uniform_int_distribution<int64_t> row(0, kept - 1);
  const int64_t b = options_.batch_size;
  std::vector<float> x(static_cast<size_t>(b) * obs_dim_);
  std::vector<int64_t> y(static_cast<size_t>(b));
  std::vector<float> regrets(regret_.empty() ? 0 : static_cast<size_t>(b) * num_actions_);
  double loss_sum = 0, agree_sum = 0;
  for (int g = 0; g < options_.gradient_steps; ++g) {
    for (int64_t k = 0; k < b; ++k) {
      const size_t r = static_cast<size_t>(row(rng_));
      std::copy(obs_.begin() + r * obs_dim_, obs_.begin() + (r + 1) * obs_dim_, x.begin() + k * obs_dim_);
      y[static_cast<size_t>(k)] = label_[r];
      if (!regrets.empty())
        std::copy(regret_.begin() + r * num_actions_, regret_.begin() + (r + 1) * num_actions_,
                  regrets.begin() + k * num_actions_);
    }
    const torch::Tensor logits = impl_->net->forward(torch::from_blob(x.data(), {b, obs_dim_}));
    const torch::Tensor labels = torch::from_blob(y.data(), {b}, torch::kInt64);
    torch::Tensor loss = torch::nn::functional::cross_entropy(logits, labels);
    if (!regrets.empty()) {
      const torch::Tensor regret = torch::from_blob(regrets.data(), {b, num_actions_});
      loss = loss + options_.regret_weight * (logits.softmax(1) * regret).sum(1).mean();
    }
    impl_->optimizer.zero_grad();
    loss.backward();
    impl_->optimizer.step();
    loss_sum += loss.item<double>();
    agree_sum += logits.argmax(1).eq(labels).to(torch::kFloat64).mean().item<double>();
  }
  ++stats_.updates;
  stats_.loss = loss_sum / options_.gradient_steps;
  stats_.agreement = agree_sum / options_.gradient_steps;
  if (own_labels_ > 0) stats_.on_policy_agreement = static_cast<double>(own_agreements_) / static_cast<double>(own_labels_);
  own_labels_ = own_agreements_ = 0;
  return options_.gradient_steps;
}

int DaggerLearner::greedy_action(const float* obs) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor logits = impl_->net->forward(torch::from_blob(const_cast<float*>(obs), {1, obs_dim_}));
  return static_cast<int>(logits.argmax(1).item<int64_t>());
}

void DaggerLearner::save(Sections* s) const {
  std::ostringstream net, data, rng;
  write_vector(net, network_shape(options_, obs_dim_, num_actions_));
  save_module(*impl_->net, net);
  save_optimizer(impl_->optimizer, net);
  const size_t kept = static_cast<size_t>(std::min<int64_t>(written_, options_.buffer_size));
  write_pod(data, written_);
  write_pod(data, next_update_);
  write_pod(data, own_labels_);
  write_pod(data, own_agreements_);
  write_vector(data, std::vector<float>(obs_.begin(), obs_.begin() + kept * obs_dim_));
  write_vector(data, std::vector<uint8_t>(label_.begin(), label_.begin() + kept));
  rng << rng_;
  if (!regret_.empty()) {
    std::ostringstream regrets;
    write_vector(regrets, std::vector<float>(regret_.begin(), regret_.begin() + kept * num_actions_));
    (*s)["dagger.v1.regrets"] = regrets.str();
  }
  (*s)["dagger.v1.network"] = net.str();
  (*s)["dagger.v1.labels"] = data.str();
  (*s)["dagger.v1.rng"] = rng.str();
  (*s)["dagger.v1.stats"] = pod_section(stats_);
}

void DaggerLearner::load(const Sections& s) {
  std::istringstream net(section_of(s, "dagger.v1.network")), data(section_of(s, "dagger.v1.labels")),
      rng(section_of(s, "dagger.v1.rng"));
  if (read_vector<int32_t>(net, 1024) != network_shape(options_, obs_dim_, num_actions_))
    throw CorruptData("a DAgger network of another shape");
  load_module(*impl_->net, net);
  load_optimizer(impl_->optimizer, net);
  written_ = read_pod<int64_t>(data);
  next_update_ = read_pod<int64_t>(data);
  own_labels_ = read_pod<int64_t>(data);
  own_agreements_ = read_pod<int64_t>(data);
  const uint64_t kept = static_cast<uint64_t>(std::min<int64_t>(written_, options_.buffer_size));
  const std::vector<float> obs = read_vector<float>(data, kept * obs_dim_);
  const std::vector<uint8_t> labels = read_vector<uint8_t>(data, kept);
  if (obs.size() != kept * obs_dim_ || labels.size() != kept) throw CorruptData("DAgger labels of another size");
  std::copy(obs.begin(), obs.end(), obs_.begin());
  std::copy(labels.begin(), labels.end(), label_.begin());
  if (!regret_.empty()) {
    std::istringstream in(section_of(s, "dagger.v1.regrets"));
    const std::vector<float> regrets = read_vector<float>(in, kept * num_actions_);
    if (regrets.size() != kept * num_actions_) throw CorruptData("DAgger regrets of another size");
    std::copy(regrets.begin(), regrets.end(), regret_.begin());
  }
  rng >> rng_;
  if (!rng) throw CorruptData("DAgger generator state");
  stats_ = read_pod_section<DaggerStats>(s, "dagger.v1.stats");
}

std::string DaggerLearner::summary_json() const {
  return nlohmann::json{{"dagger",
                         {{"labels", stats_.labels},
                          {"teacher_steps", stats_.teacher_steps},
                          {"updates", stats_.updates},
                          {"loss", stats_.loss},
                          {"agreement", stats_.agreement},
                          {"on_policy_agreement", stats_.on_policy_agreement}}}}
      .dump();
}

}  // namespace sarad::rl
