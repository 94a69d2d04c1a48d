#include "imitation/discriminator.h"

#include <torch/torch.h>

#include <cmath>

#include "base/binary_io.h"
#include "rl/torch_io.h"

namespace sarad::imitation {
namespace {

constexpr int kConvChannels = 32;
constexpr int kSqueeze = 8;
constexpr int kHidden = 256;

struct NetImpl : torch::nn::Module {
  NetImpl(int rows, int channels, int num_actions)
      : conv1(register_module("conv1", torch::nn::Conv1d(torch::nn::Conv1dOptions(channels, kConvChannels, 3)))),
        conv2(register_module("conv2", torch::nn::Conv1d(torch::nn::Conv1dOptions(kConvChannels, kConvChannels, 3)))),
        squeeze(register_module("se_squeeze", torch::nn::Linear(kConvChannels, kSqueeze))),
        excite(register_module("se_excite", torch::nn::Linear(kSqueeze, kConvChannels))),
        fc(register_module("fc", torch::nn::Linear(kConvChannels * (rows - 4) + num_actions, kHidden))),
        out(register_module("out", torch::nn::Linear(kHidden, 1))),
        rows_(rows),
        channels_(channels),
        num_actions_(num_actions) {}

  // obs: n x rows x channels -> features n x 32 x (rows - 4) and SE weights n x 32
  std::pair<torch::Tensor, torch::Tensor> features(const torch::Tensor& obs) {
    torch::Tensor h = obs.transpose(1, 2);  // n x channels x rows
    h = torch::relu(conv2(torch::relu(conv1(h))));
    const torch::Tensor weights = torch::sigmoid(excite(torch::relu(squeeze(h.mean(2)))));
    return {h * weights.unsqueeze(2), weights};
  }
  // logits of D(s, a)
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& actions) {
    const torch::Tensor h = features(obs).first.flatten(1);
    const torch::Tensor one_hot = torch::one_hot(actions, num_actions_).to(torch::kFloat32);
    return out(torch::relu(fc(torch::cat({h, one_hot}, 1)))).squeeze(1);
  }

  torch::nn::Conv1d conv1, conv2;
  torch::nn::Linear squeeze, excite, fc, out;
  int rows_, channels_, num_actions_;
};
TORCH_MODULE(Net);

}  // namespace

struct Discriminator::Impl {
  Impl(const DiscriminatorOptions& o, int rows, int channels, int num_actions)
      : options(o), net(rows, channels, num_actions), optimizer(net->parameters(), torch::optim::AdamOptions(o.learning_rate)) {}
  DiscriminatorOptions options;
  Net net;
  torch::optim::Adam optimizer;
};

double imitation_reward(double d, double eta) { return -std::log(1 - d + eta); }

Discriminator::Discriminator(const DiscriminatorOptions& options, int rows, int channels, int num_actions,
                             uint64_t seed)
    : rows_(rows), channels_(channels), num_actions_(num_actions) {
  if (rows < 5) throw std::invalid_argument("Discriminator needs at least 5 vehicle rows");
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(options, rows, channels, num_actions);
}

Discriminator::~Discriminator() = default;

namespace {
torch::Tensor obs_tensor(const float* obs, int n, int rows, int channels) {
  return torch::from_blob(const_cast<float*>(obs), {n, rows, channels});
}
torch::Tensor action_tensor(const int64_t* actions, int n) {
  return torch::from_blob(const_cast<int64_t*>(actions), {n}, torch::kInt64);
}
std::vector<float> to_vector(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}
}  // namespace

std::vector<float> Discriminator::probability(const Pairs& p) const {
  torch::NoGradGuard no_grad;
  return to_vector(torch::sigmoid(impl_->net->forward(obs_tensor(p.obs, p.n, rows_, channels_), action_tensor(p.actions, p.n))));
}

namespace {
torch::Tensor reward_of_logits(const torch::Tensor& logits, double eta) {
  return -torch::log(1 - torch::sigmoid(logits) + static_cast<float>(eta));
}
}  // namespace

std::vector<float> Discriminator::imitation_reward(const Pairs& p) const {
  torch::NoGradGuard no_grad;
  return to_vector(reward_of_logits(impl_->net->forward(obs_tensor(p.obs, p.n, rows_, channels_), action_tensor(p.actions, p.n)),
                                    impl_->options.eta));
}

DiscriminatorStats Discriminator::train_step(const Pairs& expert, const Pairs& agent) {
  const torch::Tensor obs = torch::cat({obs_tensor(expert.obs, expert.n, rows_, channels_),
                                        obs_tensor(agent.obs, agent.n, rows_, channels_)});
  const torch::Tensor actions = torch::cat({action_tensor(expert.actions, expert.n), action_tensor(agent.actions, agent.n)});
  const torch::Tensor labels = torch::cat({torch::ones({expert.n}), torch::zeros({agent.n})});
  const torch::Tensor logits = impl_->net->forward(obs, actions);
  const torch::Tensor loss = torch::binary_cross_entropy_with_logits(logits, labels);
  impl_->optimizer.zero_grad();
  loss.backward();
  impl_->optimizer.step();
  torch::NoGradGuard no_grad;
  const double accuracy = ((logits > 0).to(torch::kFloat32) == labels).to(torch::kFloat32).mean().item<double>();
  return {loss.item<double>(), accuracy};
}

std::vector<float> Discriminator::attention_weights(const float* obs, int n) const {
  torch::NoGradGuard no_grad;
  return to_vector(impl_->net->features(obs_tensor(obs, n, rows_, channels_)).second);
}

void Discriminator::save(std::ostream& out) const {
  write_vector(out, std::vector<int32_t>{rows_, channels_, num_actions_});
  rl::save_module(*impl_->net, out);
  rl::save_optimizer(impl_->optimizer, out);
}

void Discriminator::load(std::istream& in) {
  if (read_vector<int32_t>(in, 16) != std::vector<int32_t>{rows_, channels_, num_actions_})
    throw CorruptData("discriminator of another shape");
  rl::load_module(*impl_->net, in);
  rl::load_optimizer(impl_->optimizer, in);
}

}  // namespace sarad::imitation
