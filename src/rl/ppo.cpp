#include "rl/ppo.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "base/binary_io.h"
#include "rl/torch_io.h"

namespace sarad::rl {
namespace {

// SB3's init: orthogonal weights with `gain`, zero biases.
void orthogonal(torch::nn::Linear& layer, double gain) {
  torch::NoGradGuard no_grad;
  torch::nn::init::orthogonal_(layer->weight, gain);
  torch::nn::init::zeros_(layer->bias);
}

// Linear + tanh layers of `hidden` widths (gain sqrt(2), as SB3's mlp_extractor).
torch::nn::Sequential tanh_mlp(int in, const std::vector<int>& hidden) {
  torch::nn::Sequential net;
  int width = in;
  for (int h : hidden) {
    torch::nn::Linear layer(width, h);
    orthogonal(layer, std::sqrt(2.0));
    net->push_back(layer);
    net->push_back(torch::nn::Tanh());
    width = h;
  }
  return net;
}

// The actor-critic: policy logits and state values, from two MLPs or one
// shared trunk; the action head's init gain 0.01, the value head's 1 (SB3).
struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(int in, const std::vector<int>& hidden, int num_actions, bool shared) {
    pi = register_module("pi", tanh_mlp(in, hidden));
    if (!shared) vf = register_module("vf", tanh_mlp(in, hidden));
    action = register_module("action", torch::nn::Linear(hidden.back(), num_actions));
    value = register_module("value", torch::nn::Linear(hidden.back(), 1));
    orthogonal(action, 0.01);
    orthogonal(value, 1.0);
  }
  // logits [n, num_actions] and values [n]
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x) {
    const torch::Tensor h = pi->forward(x);
    return {action->forward(h), value->forward(vf ? vf->forward(x) : h).squeeze(1)};
  }
  torch::nn::Sequential pi{nullptr}, vf{nullptr};
  torch::nn::Linear action{nullptr}, value{nullptr};
};
TORCH_MODULE(ActorCritic);

struct LossTensors {
  torch::Tensor total, policy, value, entropy, clip_fraction, approx_kl;
};

// SB3's PPO loss on one minibatch (ppo.py, train()).
LossTensors loss_terms(const torch::Tensor& log_prob, const torch::Tensor& old_log_prob, torch::Tensor advantage,
                       const torch::Tensor& value, const torch::Tensor& old_value, const torch::Tensor& returns,
                       const torch::Tensor& entropy, const PpoOptions& o) {
  if (o.normalize_advantage && advantage.size(0) > 1)
    advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8);
  // the clipped surrogate
  const torch::Tensor log_ratio = log_prob - old_log_prob;
  const torch::Tensor ratio = torch::exp(log_ratio);
  const double clip = o.clip_range;
  const torch::Tensor surrogate = torch::minimum(advantage * ratio, advantage * torch::clamp(ratio, 1 - clip, 1 + clip));
  LossTensors t;
  t.policy = -surrogate.mean();
  // the value loss, the prediction clipped around the rollout's value
  const torch::Tensor predicted =
      o.clip_range_vf ? old_value + torch::clamp(value - old_value, -*o.clip_range_vf, *o.clip_range_vf) : value;
  t.value = torch::mse_loss(returns, predicted);
  t.entropy = -entropy.mean();
  t.total = t.policy + o.ent_coef * t.entropy + o.vf_coef * t.value;
  t.clip_fraction = ((ratio - 1).abs() > clip).to(torch::kFloat32).mean();
  t.approx_kl = ((ratio - 1) - log_ratio).mean();
  return t;
}

torch::Tensor rows_of(const std::vector<float>& v) {
  return torch::from_blob(const_cast<float*>(v.data()), {static_cast<int64_t>(v.size())});
}

// 1 - Var(returns - values) / Var(returns) (SB3's explained_variance).
double explained_variance(const std::vector<float>& values, const std::vector<float>& returns) {
  const auto variance = [](const std::vector<double>& x) {
    const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
    double sum = 0;
    for (double v : x) sum += (v - mean) * (v - mean);
    return sum / static_cast<double>(x.size());
  };
  std::vector<double> y(returns.begin(), returns.end()), residual(returns.size());
  for (size_t k = 0; k < returns.size(); ++k) residual[k] = static_cast<double>(returns[k]) - values[k];
  const double var_y = variance(y);
  return var_y == 0 ? std::nan("") : 1 - variance(residual) / var_y;
}

}  // namespace

PpoLoss ppo_loss(const PpoMinibatch& b, const PpoOptions& options) {
  const LossTensors t = loss_terms(rows_of(b.log_prob), rows_of(b.old_log_prob), rows_of(b.advantage), rows_of(b.value),
                                   rows_of(b.old_value), rows_of(b.returns), rows_of(b.entropy), options);
  return {t.total.item<double>(), t.policy.item<double>(), t.value.item<double>(), t.entropy.item<double>(),
          t.clip_fraction.item<double>()};
}

struct PpoLearner::Impl {
  Impl(const PpoOptions& o, int obs_dim, int num_actions)
      : net(obs_dim, o.net_arch, num_actions, o.shared_network),
        optimizer(net->parameters(), torch::optim::AdamOptions(o.learning_rate).eps(1e-5)) {}
  ActorCritic net;
  torch::optim::Adam optimizer;
};

PpoLearner::PpoLearner(const PpoOptions& options, int obs_dim, int num_actions, int n_envs, int64_t total_timesteps,
                       uint64_t torch_seed, uint64_t sample_seed)
    : options_(options),
      obs_dim_(obs_dim),
      num_actions_(num_actions),
      n_envs_(n_envs),
      total_timesteps_(total_timesteps),
      rollout_(options.n_steps, n_envs, obs_dim),
      rng_(sample_seed),
      actions_(static_cast<size_t>(n_envs)),
      log_probs_(static_cast<size_t>(n_envs)),
      values_(static_cast<size_t>(n_envs)),
      greedy_(static_cast<size_t>(n_envs)),
      teacher_labels_(options.bc_coef > 0 ? static_cast<size_t>(rollout_.size()) : 0, -1) {
  if (options.net_arch.empty()) throw std::invalid_argument("PPO: net_arch needs at least one layer");
  if (rollout_.size() % options.batch_size != 0)
    throw std::invalid_argument("PPO: batch_size must divide n_steps * n_envs");
  torch::manual_seed(torch_seed);
  impl_ = std::make_unique<Impl>(options, obs_dim, num_actions);
}

PpoLearner::~PpoLearner() = default;

// One forward pass for the round: a sample of each row's categorical
// policy (one uniform draw each), its log-probability and the row's value.
void PpoLearner::act(const float* obs, int n, int64_t /*first_step*/, Choice* out) {
  if (n != n_envs_) throw std::logic_error("PpoLearner::act: a round steps every env");
  torch::NoGradGuard no_grad;
  const auto [logits, values] = impl_->net->forward(torch::from_blob(const_cast<float*>(obs), {n, obs_dim_}));
  const torch::Tensor log_p = torch::log_softmax(logits, 1).contiguous();
  const torch::Tensor v = values.contiguous();
  const float* lp = log_p.data_ptr<float>();
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int i = 0; i < n; ++i) {
    const float* row = lp + static_cast<size_t>(i) * num_actions_;
    const double u = uniform(rng_);
    int a = num_actions_ - 1;  // where rounding leaves the sum below u
    double mass = 0;
    for (int k = 0; k < num_actions_; ++k) {
      mass += std::exp(static_cast<double>(row[k]));
      if (u < mass) {
        a = k;
        break;
      }
    }
    actions_[i] = a;
    log_probs_[i] = row[a];
    values_[i] = v.data_ptr<float>()[i];
    greedy_[i] = static_cast<int>(std::max_element(row, row + num_actions_) - row);
    out[i] = {a, ActionSource::kAgent, 0, options_.bc_coef > 0};
  }
  rollout_.add_round(obs, actions_.data(), log_probs_.data(), values_.data());
}

void PpoLearner::observe(const Transition& t) {
  if (t.penalty) throw std::logic_error("PpoLearner::observe: PPO learns no penalty transitions");
  rollout_.add_outcome(t.env, t.reward, t.terminated, t.truncated, t.next_obs);
  if (options_.bc_coef > 0) {
    if (t.teacher_action < 0) throw std::logic_error("PpoLearner::observe: bc_coef > 0 needs the teacher's label of every step");
    teacher_labels_[static_cast<size_t>(rollout_.rounds() - 1) * n_envs_ + t.env] = t.teacher_action;
    teacher_agreed_ += greedy_[t.env] == t.teacher_action;
  }
}

int PpoLearner::update(int64_t step) {
  if (!rollout_.full()) return 0;
  train(step);
  return options_.n_epochs * (rollout_.size() / options_.batch_size);
}

// SB3's train(): the bootstrap values in one batch, GAE, then n_epochs
// passes over shuffled minibatches (each with the teacher's cross-entropy
// when bc_coef > 0).
void PpoLearner::train(int64_t step) {
  const PpoOptions& o = options_;
  torch::nn::Module& net = *impl_->net;
  {
    torch::NoGradGuard no_grad;
    std::vector<float> obs = rollout_.bootstrap_observations();
    const int64_t rows = static_cast<int64_t>(obs.size()) / obs_dim_;
    const torch::Tensor v = impl_->net->forward(torch::from_blob(obs.data(), {rows, obs_dim_})).second.contiguous();
    rollout_.finish(std::vector<float>(v.data_ptr<float>(), v.data_ptr<float>() + rows), o.gamma, o.gae_lambda);
  }
  const double progress_remaining = 1.0 - static_cast<double>(step) / static_cast<double>(std::max<int64_t>(total_timesteps_, 1));
  const double lr = o.linear_schedule ? o.learning_rate * std::max(0.0, progress_remaining) : o.learning_rate;
  for (auto& group : impl_->optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  const double bc_coef =
      o.bc_linear_schedule ? o.bc_coef_final + (o.bc_coef - o.bc_coef_final) * std::max(0.0, progress_remaining) : o.bc_coef;
  const double bc_scale = o.bc_coef > 0 ? bc_coef / o.bc_coef : 0.0;  // the schedule's factor, for bc_label_coef
  const bool cloning = o.bc_coef > 0;

  const int64_t rows = rollout_.size();
  const torch::Tensor obs = torch::from_blob(const_cast<float*>(rollout_.obs().data()), {rows, obs_dim_});
  const torch::Tensor actions = torch::from_blob(const_cast<int64_t*>(rollout_.actions().data()), {rows, 1}, torch::kInt64);
  const torch::Tensor old_log_prob = rows_of(rollout_.log_probs()), old_value = rows_of(rollout_.values());
  const torch::Tensor advantage = rows_of(rollout_.advantages()), returns = rows_of(rollout_.returns());
  const torch::Tensor labels =
      cloning ? torch::from_blob(teacher_labels_.data(), {rows, 1}, torch::kInt64) : torch::Tensor();
  std::vector<int64_t> order(static_cast<size_t>(rows));
  double sums[6] = {0, 0, 0, 0, 0, 0};  // policy, value, entropy, clip fraction, approx kl, bc
  int minibatches = 0;
  for (int epoch = 0; epoch < o.n_epochs; ++epoch) {
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng_);
    const torch::Tensor index = torch::from_blob(order.data(), {rows}, torch::kInt64);
    for (int64_t start = 0; start < rows; start += o.batch_size) {
      const torch::Tensor idx = index.slice(0, start, start + o.batch_size);
      const auto [logits, value] = impl_->net->forward(obs.index_select(0, idx));
      const torch::Tensor log_all = torch::log_softmax(logits, 1);
      const torch::Tensor log_prob = log_all.gather(1, actions.index_select(0, idx)).squeeze(1);
      const torch::Tensor entropy = -(log_all.exp() * log_all).sum(1);
      const LossTensors t = loss_terms(log_prob, old_log_prob.index_select(0, idx), advantage.index_select(0, idx), value,
                                       old_value.index_select(0, idx), returns.index_select(0, idx), entropy, o);
      const torch::Tensor bc_rows = cloning ? -log_all.gather(1, labels.index_select(0, idx)) : torch::Tensor();
      const torch::Tensor bc = cloning ? bc_rows.mean() : torch::zeros({}, torch::kFloat32);
      impl_->optimizer.zero_grad();
      if (!cloning) {
        t.total.backward();
      } else if (!o.bc_label) {
        (t.total + bc_coef * bc).backward();
      } else {  // per row: bc_label_coef where the label is bc_label, else bc_coef
        const torch::Tensor marked = labels.index_select(0, idx).eq(*o.bc_label).to(torch::kFloat32);
        const torch::Tensor weight = (bc_coef + (o.bc_label_coef * bc_scale - bc_coef) * marked);
        (t.total + (weight * bc_rows).mean()).backward();
      }
      torch::nn::utils::clip_grad_norm_(net.parameters(), o.max_grad_norm);
      impl_->optimizer.step();
      const torch::Tensor terms = torch::stack({t.policy, t.value, t.entropy, t.clip_fraction, t.approx_kl, bc}).detach();
      const float* values = terms.data_ptr<float>();
      for (int k = 0; k < 6; ++k) sums[k] += values[k];
      ++minibatches;
    }
  }
  ++stats_.updates;
  stats_.learning_rate = lr;
  stats_.policy_loss = sums[0] / minibatches;
  stats_.value_loss = sums[1] / minibatches;
  stats_.entropy_loss = sums[2] / minibatches;
  stats_.clip_fraction = sums[3] / minibatches;
  stats_.approx_kl = sums[4] / minibatches;
  stats_.explained_variance = explained_variance(rollout_.values(), rollout_.returns());
  if (cloning) {
    stats_.bc_coef = bc_coef;
    stats_.bc_loss = sums[5] / minibatches;
    stats_.teacher_agreement = static_cast<double>(teacher_agreed_) / static_cast<double>(rows);
    std::fill(teacher_labels_.begin(), teacher_labels_.end(), -1);
    teacher_agreed_ = 0;
  }
  rollout_.clear();
}

int PpoLearner::greedy_action(const float* obs) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor logits = impl_->net->forward(torch::from_blob(const_cast<float*>(obs), {1, obs_dim_})).first;
  return static_cast<int>(logits.argmax(1).item<int64_t>());
}

namespace {
// The network's shape goes first: LibTorch would load weights of another shape silently.
std::vector<int32_t> network_shape(const PpoOptions& o, int obs_dim, int num_actions) {
  std::vector<int32_t> shape = {obs_dim, num_actions, o.shared_network ? 1 : 0};
  shape.insert(shape.end(), o.net_arch.begin(), o.net_arch.end());
  return shape;
}
}  // namespace

void PpoLearner::save(Sections* s) const {
  std::ostringstream net, rollout, rng;
  write_vector(net, network_shape(options_, obs_dim_, num_actions_));
  save_module(*impl_->net, net);
  save_optimizer(impl_->optimizer, net);
  rollout_.save(rollout);
  rng << rng_;
  (*s)["ppo.v1.network"] = net.str();
  (*s)["ppo.v1.rollout"] = rollout.str();
  (*s)["ppo.v1.rng"] = rng.str();
  (*s)["ppo.v2.stats"] = pod_section(stats_);
  if (options_.bc_coef > 0) {
    std::ostringstream teacher;
    write_vector(teacher, teacher_labels_);
    write_pod<int64_t>(teacher, teacher_agreed_);
    (*s)["ppo.v1.teacher"] = teacher.str();
  }
}

void PpoLearner::load(const Sections& s) {
  std::istringstream net(section_of(s, "ppo.v1.network")), rollout(section_of(s, "ppo.v1.rollout")),
      rng(section_of(s, "ppo.v1.rng"));
  if (read_vector<int32_t>(net, 1024) != network_shape(options_, obs_dim_, num_actions_))
    throw CorruptData("a PPO network of another shape");
  load_module(*impl_->net, net);
  load_optimizer(impl_->optimizer, net);
  rollout_.load(rollout);
  rng >> rng_;
  if (!rng) throw CorruptData("PPO random generator state");
  stats_ = read_pod_section<PpoStats>(s, "ppo.v2.stats");
  if (options_.bc_coef > 0) {
    std::istringstream teacher(section_of(s, "ppo.v1.teacher"));
    teacher_labels_ = read_vector<int64_t>(teacher, teacher_labels_.size());
    teacher_agreed_ = read_pod<int64_t>(teacher);
    if (!teacher || teacher_labels_.size() != static_cast<size_t>(rollout_.size()))
      throw CorruptData("PPO teacher labels of another rollout");
  }
}

std::string PpoLearner::summary_json() const {
  const auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  return nlohmann::json{{"updates", stats_.updates},
                        {"learning_rate", stats_.learning_rate},
                        {"policy_loss", finite(stats_.policy_loss)},
                        {"value_loss", finite(stats_.value_loss)},
                        {"entropy_loss", finite(stats_.entropy_loss)},
                        {"clip_fraction", finite(stats_.clip_fraction)},
                        {"approx_kl", finite(stats_.approx_kl)},
                        {"explained_variance", finite(stats_.explained_variance)},
                        {"bc_coef", stats_.bc_coef},
                        {"bc_loss", finite(stats_.bc_loss)},
                        {"teacher_agreement", finite(stats_.teacher_agreement)}}
      .dump();
}

}  // namespace sarad::rl
