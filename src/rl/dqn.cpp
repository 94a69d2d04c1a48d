#include "rl/dqn.h"

#include <algorithm>
#include <cmath>
#include <dlfcn.h>
#include <torch/torch.h>

#include "base/binary_io.h"
#include "rl/torch_io.h"

namespace sarad::rl {
namespace {

// The Q-network: ReLU hidden layers, then either one linear output of Q or
// (dueling) a value and an advantage head combined as V + A - mean(A).
struct QNetworkImpl : torch::nn::Module {
  QNetworkImpl(int in, const std::vector<int>& hidden, int out, bool dueling) {
    int width = in;
    for (size_t k = 0; k < hidden.size(); ++k) {
      layers.push_back(register_module("fc" + std::to_string(k), torch::nn::Linear(width, hidden[k])));
      width = hidden[k];
    }
    if (dueling) {
      value = register_module("value", torch::nn::Linear(width, 1));
      advantage = register_module("advantage", torch::nn::Linear(width, out));
    } else {
      q = register_module("out", torch::nn::Linear(width, out));
    }
  }
  torch::Tensor features(torch::Tensor x) {
    for (auto& layer : layers) x = torch::relu(layer->forward(x));
    return x;
  }
  torch::Tensor forward(torch::Tensor x) {
    const torch::Tensor h = features(x);
    if (!value) return q->forward(h);
    const torch::Tensor a = advantage->forward(h);
    return value->forward(h) + a - a.mean(1, /*keepdim=*/true);
  }
  // V(s) of the dueling heads; max_a Q(s, a) otherwise. [batch]
  torch::Tensor state_value(torch::Tensor x) {
    if (!value) return std::get<0>(forward(x).max(1));
    return value->forward(features(x)).squeeze(1);
  }
  std::vector<torch::nn::Linear> layers;
  torch::nn::Linear q{nullptr}, value{nullptr}, advantage{nullptr};
};
TORCH_MODULE(QNetwork);

// The shape() entry that marks a dueling network (plain networks keep the
// shape older checkpoints wrote).
constexpr int32_t kDuelingTag = -1;

}  // namespace

struct DqnAgent::Impl {
  Impl(const DqnOptions& o, int obs_dim, int num_actions)
      : options(o),
        online(obs_dim, o.net_arch, num_actions, o.dueling),
        target(obs_dim, o.net_arch, num_actions, o.dueling),
        optimizer(online->parameters(), torch::optim::AdamOptions(o.learning_rate)) {}
  DqnOptions options;
  QNetwork online, target;
  torch::optim::Adam optimizer;
};

void set_torch_threads(int threads) {
  torch::set_num_threads(threads);
  // OpenBLAS (Debian's libblas.so.3 when libopenblas0-pthread is installed)
  // keeps its own thread pool, whose spinning threads halve the speed of
  // these small GEMMs; give it the same count. Absent with other BLASes.
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
}

DqnAgent::DqnAgent(const DqnOptions& options, int obs_dim, int num_actions, uint64_t seed)
    : obs_dim_(obs_dim), num_actions_(num_actions) {
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(options, obs_dim, num_actions);
  sync_target();
}

DqnAgent::~DqnAgent() = default;

std::vector<float> DqnAgent::q_values(const float* obs) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {1, obs_dim_});
  const torch::Tensor q = impl_->online->forward(x).contiguous();
  return std::vector<float>(q.data_ptr<float>(), q.data_ptr<float>() + num_actions_);
}

float DqnAgent::state_value(const float* obs) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {1, obs_dim_});
  return impl_->online->state_value(x).item<float>();
}

int DqnAgent::greedy_action(const float* obs) const {
  int action = 0;
  greedy_actions(obs, 1, &action);
  return action;
}

void DqnAgent::greedy_actions(const float* obs, int n, int* actions) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {n, obs_dim_});
  const torch::Tensor q = impl_->online->forward(x).contiguous();
  for (int i = 0; i < n; ++i) {
    const float* row = q.data_ptr<float>() + static_cast<size_t>(i) * num_actions_;
    actions[i] = static_cast<int>(std::max_element(row, row + num_actions_) - row);
  }
}

UpdateStats DqnAgent::update(const Batch& batch, const std::vector<float>& reward_bonus) {
  const int n = batch.size;
  const DqnOptions& o = impl_->options;
  auto blob = [&](const auto& v, std::initializer_list<int64_t> shape, torch::Dtype type) {
    return torch::from_blob(const_cast<void*>(static_cast<const void*>(v.data())), shape, type);
  };
  const torch::Tensor obs = blob(batch.obs, {n, obs_dim_}, torch::kFloat32);
  const torch::Tensor next_obs = blob(batch.next_obs, {n, obs_dim_}, torch::kFloat32);
  const torch::Tensor action = blob(batch.action, {n, 1}, torch::kInt64);
  torch::Tensor reward = blob(batch.reward, {n}, torch::kFloat32);
  if (!reward_bonus.empty()) reward = reward + blob(reward_bonus, {n}, torch::kFloat32);
  const torch::Tensor terminated = blob(batch.terminated, {n}, torch::kFloat32);
  std::vector<float> discount(static_cast<size_t>(n), static_cast<float>(o.gamma));
  for (int k = 0; k < n && !batch.steps.empty(); ++k) discount[k] = static_cast<float>(std::pow(o.gamma, batch.steps[k]));

  torch::Tensor target_q;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor next_q = impl_->target->forward(next_obs);
    torch::Tensor next_value;
    if (o.double_q) {
      const torch::Tensor best = impl_->online->forward(next_obs).argmax(1, /*keepdim=*/true);
      next_value = next_q.gather(1, best).squeeze(1);
    } else {
      next_value = std::get<0>(next_q.max(1));
    }
    target_q = reward + (1 - terminated) * blob(discount, {n}, torch::kFloat32) * next_value;
  }
  const torch::Tensor all_q = impl_->online->forward(obs);
  const torch::Tensor q = all_q.gather(1, action).squeeze(1);
  torch::Tensor loss = batch.weight.empty()
                           ? torch::smooth_l1_loss(q, target_q)
                           : (torch::smooth_l1_loss(q, target_q, torch::Reduction::None) * blob(batch.weight, {n}, torch::kFloat32)).mean();
  UpdateStats stats;
  if (o.margin_weight > 0 && !batch.expert.empty()) {
    const torch::Tensor expert = blob(batch.expert, {n}, torch::kFloat32);
    const double expert_rows = expert.sum().item<double>();
    if (expert_rows > 0) {
      const torch::Tensor margins = (1 - torch::one_hot(action.squeeze(1), num_actions_).to(torch::kFloat32)) * static_cast<float>(o.margin);
      const torch::Tensor violation = std::get<0>((all_q + margins).max(1)) - q;
      const torch::Tensor margin_loss = (violation * expert).sum() / expert_rows;
      stats.margin_loss = margin_loss.item<double>();
      loss = loss + static_cast<float>(o.margin_weight) * margin_loss;
    }
  }
  {
    const torch::Tensor error = (target_q - q).abs().detach().contiguous();
    stats.td_error.assign(error.data_ptr<float>(), error.data_ptr<float>() + n);
  }
  impl_->optimizer.zero_grad();
  loss.backward();
  torch::nn::utils::clip_grad_norm_(impl_->online->parameters(), o.max_grad_norm);
  impl_->optimizer.step();
  stats.loss = loss.item<double>();
  stats.mean_q = q.mean().item<double>();
  return stats;
}

void DqnAgent::sync_target() {
  torch::NoGradGuard no_grad;
  const auto from = impl_->online->parameters();
  auto to = impl_->target->parameters();
  for (size_t k = 0; k < from.size(); ++k) to[k].copy_(from[k]);
}

// The shape goes first: LibTorch would load weights of another shape silently.
std::vector<int32_t> DqnAgent::shape() const {
  std::vector<int32_t> shape = {obs_dim_, num_actions_};
  shape.insert(shape.end(), impl_->options.net_arch.begin(), impl_->options.net_arch.end());
  if (impl_->options.dueling) shape.push_back(kDuelingTag);
  return shape;
}

void DqnAgent::save(std::ostream& out) const {
  write_vector(out, shape());
  save_module(*impl_->online, out);
  save_module(*impl_->target, out);
  save_optimizer(impl_->optimizer, out);
}

void DqnAgent::load(std::istream& in) {
  if (read_vector<int32_t>(in, 1024) != shape()) throw CorruptData("network of another shape");
  load_module(*impl_->online, in);
  load_module(*impl_->target, in);
  load_optimizer(impl_->optimizer, in);
}

}  // namespace sarad::rl
