#include "policy/basic.h"

#include <utility>

#include "base/error.h"

namespace sarad::policy {
namespace {

Decision chosen(int action, const char* source) {
  Decision d;
  d.action = action;
  d.source = source;
  return d;
}

// One of the env's action ids (5, or 3 without longitudinal or lateral actions).
int uniform_action(const sim::HighwayEnv& env, std::mt19937_64* rng) {
  return static_cast<int>((*rng)() % static_cast<uint64_t>(env.action_set().count));
}

}  // namespace

Decision RandomPolicy::decide(const sim::HighwayEnv& env) { return chosen(uniform_action(env, rng_), "random"); }

Decision IdlePolicy::decide(const sim::HighwayEnv&) { return chosen(sim::kIdle, "idle"); }

MixedPolicy::MixedPolicy(std::unique_ptr<Policy> inner, std::mt19937_64* rng, double random_below, double idle_below)
    : inner_(std::move(inner)), rng_(rng), random_below_(random_below), idle_below_(idle_below) {}

MixedPolicy::MixedPolicy(std::unique_ptr<Policy> inner, uint64_t seed, double random_below, double idle_below)
    : MixedPolicy(std::move(inner), nullptr, random_below, idle_below) {
  own_ = std::make_unique<std::mt19937_64>(seed);
  rng_ = own_.get();
}

Decision MixedPolicy::decide(const sim::HighwayEnv& env) {
  const double u = std::uniform_real_distribution<double>(0, 1)(*rng_);
  if (u < random_below_) return chosen(uniform_action(env, rng_), "random");
  if (u < idle_below_) return chosen(sim::kIdle, "idle");
  return inner_->decide(env);
}

std::unique_ptr<Policy> make_basic_policy(const std::string& name, uint64_t seed) {
  if (name == "random") return std::make_unique<RandomPolicy>(seed);
  if (name == "idle") return std::make_unique<IdlePolicy>();
  throw InputError("--policy: unknown policy '" + name + "'; policies here: random, idle (sarad eval drives the others)");
}

}  // namespace sarad::policy
