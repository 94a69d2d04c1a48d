#include "rl/dqn.h"

#include <dlfcn.h>
#include <torch/torch.h>


#include "base/binary_io.h"
#include "rl/torch_io.h"

namespace sarad::rl {
namespace {

struct MlpImpl : torch::nn::Module {
  MlpImpl(int in, const std::vector<int>& hidden, int out) {
    int width = in;
    for (size_t k = 0; k < hidden.size(); ++k) {
      layers.push_back(register_module("fc" + std::to_string(k), torch::nn::Linear(width, hidden[k])));
      width = hidden[k];
    }
    layers.push_back(register_module("out", torch::nn::Linear(width, out)));
  }
  torch::Tensor forward(torch::Tensor x) {
    for (size_t k = 0; k + 1 < layers.size(); ++k) x = torch::relu(layers[k]->forward(x));
    return layers.back()->forward(x);
  }
  std::vector<torch::nn::Linear> layers;
};
TORCH_MODULE(Mlp);

}  // namespace

struct DqnAgent::Impl {
  Impl(const DqnOptions& o, int obs_dim, int num_actions)
      : options(o),
        online(obs_dim, o.net_arch, num_actions),
        target(obs_dim, o.net_arch, num_actions),
        optimizer(online->parameters(), torch::optim::AdamOptions(o.learning_rate)) {}
  DqnOptions options;
  Mlp online, target;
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

int DqnAgent::greedy_action(const float* obs) const {
  const std::vector<float> q = q_values(obs);
  return static_cast<int>(std::max_element(q.begin(), q.end()) - q.begin());
}

UpdateStats DqnAgent::update(const Batch& batch, const std::vector<float>& reward_bonus) {
  const int n = batch.size;
  auto blob = [&](const auto& v, std::initializer_list<int64_t> shape, torch::Dtype type) {
    return torch::from_blob(const_cast<void*>(static_cast<const void*>(v.data())), shape, type);
  };
  const torch::Tensor obs = blob(batch.obs, {n, obs_dim_}, torch::kFloat32);
  const torch::Tensor next_obs = blob(batch.next_obs, {n, obs_dim_}, torch::kFloat32);
  const torch::Tensor action = blob(batch.action, {n, 1}, torch::kInt64);
  torch::Tensor reward = blob(batch.reward, {n}, torch::kFloat32);
  if (!reward_bonus.empty()) reward = reward + blob(reward_bonus, {n}, torch::kFloat32);
  const torch::Tensor terminated = blob(batch.terminated, {n}, torch::kFloat32);

  torch::Tensor target_q;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor next_q = impl_->target->forward(next_obs);
    torch::Tensor next_value;
    if (impl_->options.double_q) {
      const torch::Tensor best = impl_->online->forward(next_obs).argmax(1, /*keepdim=*/true);
      next_value = next_q.gather(1, best).squeeze(1);
    } else {
      next_value = std::get<0>(next_q.max(1));
    }
    target_q = reward + (1 - terminated) * static_cast<float>(impl_->options.gamma) * next_value;
  }
  const torch::Tensor q = impl_->online->forward(obs).gather(1, action).squeeze(1);
  const torch::Tensor loss = torch::smooth_l1_loss(q, target_q);
  impl_->optimizer.zero_grad();
  loss.backward();
  torch::nn::utils::clip_grad_norm_(impl_->online->parameters(), impl_->options.max_grad_norm);
  impl_->optimizer.step();
  return {loss.item<double>(), q.mean().item<double>()};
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
