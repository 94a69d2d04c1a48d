// Policies that need nothing but the env: uniform random, always IDLE, and
// the mixed behaviour of the collision dataset.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "policy/policy.h"

namespace sarad::policy {

// A uniform action id, (*rng)() % the env's action count (5 on highway), source "random".
class RandomPolicy final : public Policy {
 public:
  explicit RandomPolicy(std::mt19937_64* rng) : rng_(rng) {}
  explicit RandomPolicy(uint64_t seed) : own_(std::make_unique<std::mt19937_64>(seed)), rng_(own_.get()) {}
  Decision decide(const sim::HighwayEnv& env) override;

 private:
  std::unique_ptr<std::mt19937_64> own_;
  std::mt19937_64* rng_;
};

// IDLE at every step, source "idle".
class IdlePolicy final : public Policy {
 public:
  Decision decide(const sim::HighwayEnv& env) override;
};

// Per step a uniform u from `rng`: below `random_below` a uniform action
// (source "random"), else below `idle_below` IDLE (source "idle"), else the
// inner policy's decision. The collision dataset's "mixed" is the rule
// expert with (0.4, 0.6); epsilon-greedy is (epsilon, epsilon).
class MixedPolicy final : public Policy {
 public:
  MixedPolicy(std::unique_ptr<Policy> inner, std::mt19937_64* rng, double random_below, double idle_below);
  // With a generator of its own.
  MixedPolicy(std::unique_ptr<Policy> inner, uint64_t seed, double random_below, double idle_below);
  Decision decide(const sim::HighwayEnv& env) override;
  std::string report() const override { return inner_->report(); }

 private:
  std::unique_ptr<Policy> inner_;
  std::unique_ptr<std::mt19937_64> own_;
  std::mt19937_64* rng_;
  double random_below_, idle_below_;
};

// "random" (a RandomPolicy of `seed`) or "idle"; throws InputError naming
// the others.
std::unique_ptr<Policy> make_basic_policy(const std::string& name, uint64_t seed);

}  // namespace sarad::policy
