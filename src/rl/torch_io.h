// Length-prefixed LibTorch state in our binary streams (internal: include
// only from .cpp files that use LibTorch anyway).
#pragma once

#include <torch/torch.h>

#include <istream>
#include <ostream>

namespace sarad::rl {

void save_module(const torch::nn::Module& module, std::ostream& out);
void save_optimizer(const torch::optim::Optimizer& optimizer, std::ostream& out);
// Throw CorruptData on malformed bytes.
void load_module(torch::nn::Module& module, std::istream& in);
void load_optimizer(torch::optim::Optimizer& optimizer, std::istream& in);

}  // namespace sarad::rl
