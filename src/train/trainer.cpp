#include "train/trainer.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "base/files.h"
#include "base/rng.h"
#include "base/thread_pool.h"
#include "expert/rule_expert.h"
#include "imitation/discriminator.h"
#include "rl/dqn.h"
#include "rl/replay_buffer.h"
#include "sim/highway_env.h"
#include "sim/state_io.h"
#include "train/metrics.h"

namespace sarad::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCheckpointMagic = "SARADCKPT";
std::atomic<bool> g_stop{false};

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename Rng>
std::string rng_text(const Rng& rng) {
  std::ostringstream out;
  out << rng;
  return out.str();
}

template <typename Rng>
void rng_from_text(const std::string& text, Rng* rng) {
  std::istringstream in(text);
  in >> *rng;
  if (!in) throw CorruptData("random generator state");
}

json summary_json(const Summary& s) {
  return {{"episodes", s.episodes},           {"from_step", s.from_step},
          {"mean_steps", s.mean_steps},       {"mean_reward_per_step", s.mean_reward_per_step},
          {"mean_total_reward", s.mean_total_reward}, {"collision_rate", s.collision_rate},
          {"mean_speed", s.mean_speed}};
}

// Linear decay from the initial rate to `final_eps` over the first
// `exploration_fraction` of the run (SB3's schedule).
double decayed(const AgentConfig& a, double final_eps, int64_t step, int64_t total) {
  const double span = a.exploration_fraction * static_cast<double>(total);
  const double progress = span > 0 ? std::min(1.0, static_cast<double>(step) / span) : 1.0;
  return a.exploration_initial_eps + progress * (final_eps - a.exploration_initial_eps);
}

double epsilon_at(const AgentConfig& a, int64_t step, int64_t total) {
  return decayed(a, a.exploration_final_eps, step, total);
}

// The imitation part of a run: the expert's pairs and the discriminator.
struct Imitation {
  Imitation(const TrainConfig& c, int obs_dim)
      : pairs(c.agent.buffer_size, obs_dim),
        discriminator(c.agent.discriminator_options, c.env.observation.vehicles_count,
                      static_cast<int>(c.env.observation.features.size()), sim::kNumActions,
                      stream_seed(c.run.seed, kStreamTorch) + 1) {}
  rl::ReplayBuffer pairs;  // (state, expert action); next_obs unused
  imitation::Discriminator discriminator;
  rl::Batch expert_batch, agent_batch;
  double reward_sum = 0;  // imitation rewards of the DQN batches
  int64_t reward_count = 0;
  double accuracy_sum = 0;  // discriminator accuracy per training step
  int64_t steps = 0;
};

// One training run: env, agent, replay, random streams, counters.
class Trainer {
 public:
  Trainer(const TrainConfig& config, std::string run_dir)
      : config_(config),
        run_dir_(std::move(run_dir)),
        env_(config.env),
        agent_(config.agent.dqn, obs_dim(), sim::kNumActions, stream_seed(config.run.seed, kStreamTorch)),
        replay_(config.agent.buffer_size, obs_dim()),
        learners_(config.agent.discriminator ? config.run.learner_threads : 1),
        explore_rng_(stream_seed(config.run.seed, kStreamExploration)),
        replay_rng_(stream_seed(config.run.seed, kStreamReplay)) {
    rl::set_torch_threads(config.run.torch_threads);
    if (config.agent.expert_exploration) expert_ = std::make_unique<expert::RuleExpert>(config.expert.rule);
    if (config.agent.discriminator) imitation_ = std::make_unique<Imitation>(config, obs_dim());
  }

  void start_fresh() {
    env_.reset(config_.run.seed);
    tracker_.start(0, 1, env_.state().vehicles.front().lane, now_seconds());
  }

  TrainOutcome run();
  void save_checkpoint() const;
  void load_checkpoint(const std::string& path);
  int64_t step() const { return step_; }

 private:
  int obs_dim() const { return config_.env.observation.vehicles_count * static_cast<int>(config_.env.observation.features.size()); }
  bool has_files() const { return !run_dir_.empty(); }
  void choose_action(double epsilon, int* action, rl::ActionSource* source);
  int expert_action();
  std::vector<float> imitation_bonus(bool* train_discriminator);
  void train_discriminator();
  void learn();
  void log(const std::string& line) const;
  void append_episode(const EpisodeRecord& r) const;
  void write_summary(bool interrupted, double seconds) const;

  const TrainConfig config_;
  const std::string run_dir_;
  sim::HighwayEnv env_;
  rl::DqnAgent agent_;
  rl::ReplayBuffer replay_;
  std::unique_ptr<expert::Expert> expert_;
  std::unique_ptr<Imitation> imitation_;
  ThreadPool learners_;  // runs the Q-network and discriminator updates side by side
  std::mt19937_64 explore_rng_, replay_rng_;
  rl::Batch batch_;
  EpisodeTracker tracker_;
  int64_t step_ = 0, episodes_ = 0, grad_steps_ = 0;
  double recent_reward_ = 0, recent_collision_ = 0;  // exponential averages over episodes
  double prior_seconds_ = 0;   // wall time of the run before this session (resume)
  double session_start_ = 0;   // steady-clock time this session started
};

void Trainer::choose_action(double epsilon, int* action, rl::ActionSource* source) {
  const AgentConfig& a = config_.agent;
  std::uniform_real_distribution<double> unit(0, 1);
  std::uniform_int_distribution<int> uniform_action(0, sim::kNumActions - 1);
  const bool warmup = step_ < a.learning_starts;
  const double u = unit(explore_rng_);
  const double expert_share =
      a.expert_exploration
          ? (a.expert_final_eps ? decayed(a, *a.expert_final_eps, step_, config_.run.total_timesteps) : epsilon)
          : 0;
  if (a.expert_exploration && (warmup || u < expert_share)) {
    *action = expert_action();
    *source = rl::ActionSource::kExpert;
  } else if (warmup || u < epsilon) {
    *action = uniform_action(explore_rng_);
    *source = rl::ActionSource::kRandom;
  } else {
    *action = agent_.greedy_action(env_.observation().data());
    *source = rl::ActionSource::kAgent;
  }
}

int Trainer::expert_action() {
  const int action = expert_->decide(expert::context_of(env_, step_)).action;
  if (imitation_) {
    const float* obs = env_.observation().data();
    imitation_->pairs.add(obs, action, 0, obs, false, rl::ActionSource::kExpert);
  }
  return action;
}

// beta * R_imit of the DQN batch under the current discriminator (empty
// without one), and the pairs of its next training step.
std::vector<float> Trainer::imitation_bonus(bool* train_discriminator) {
  *train_discriminator = false;
  if (!imitation_) return {};
  Imitation& im = *imitation_;
  std::vector<float> bonus = im.discriminator.imitation_reward({batch_.obs.data(), batch_.action.data(), batch_.size});
  for (float& b : bonus) {
    im.reward_sum += b;
    b *= static_cast<float>(config_.agent.beta);
  }
  im.reward_count += batch_.size;
  const int n = config_.agent.batch_size;
  if (im.pairs.size() > 0 && replay_.sample_from(rl::ActionSource::kAgent, n, &replay_rng_, &im.agent_batch)) {
    im.pairs.sample(n, &replay_rng_, &im.expert_batch);
    *train_discriminator = true;
  }
  return bonus;
}

void Trainer::train_discriminator() {
  Imitation& im = *imitation_;
  const int n = config_.agent.batch_size;
  const imitation::DiscriminatorStats stats = im.discriminator.train_step(
      {im.expert_batch.obs.data(), im.expert_batch.action.data(), n}, {im.agent_batch.obs.data(), im.agent_batch.action.data(), n});
  im.accuracy_sum += stats.accuracy;
  ++im.steps;
}

void Trainer::learn() {
  const AgentConfig& a = config_.agent;
  if (step_ > a.learning_starts && step_ % a.train_freq == 0) {
    for (int g = 0; g < a.gradient_steps; ++g) {
      replay_.sample(a.batch_size, &replay_rng_, &batch_);
      bool discriminator_step = false;
      const std::vector<float> bonus = imitation_bonus(&discriminator_step);
      // the two learners share nothing: the Q-network and the discriminator
      // train at once on the learner threads (the results do not depend on it)
      learners_.run(discriminator_step ? 2 : 1, [&](int learner) {
        if (learner == 0) {
          agent_.update(batch_, bonus);
        } else {
          train_discriminator();
        }
      });
      ++grad_steps_;
    }
  }
  if (step_ % a.target_update_interval == 0) agent_.sync_target();
}

// A line for train.log and stderr (runs with a directory only).
void Trainer::log(const std::string& line) const {
  if (!has_files()) return;
  std::ofstream(run_dir_ + "/train.log", std::ios::app) << line << "\n";
  std::fprintf(stderr, "%s%s\n", ::isatty(2) ? "\r\033[K" : "", line.c_str());
}

void Trainer::append_episode(const EpisodeRecord& r) const {
  if (!has_files()) return;
  std::ofstream out(run_dir_ + "/episodes.csv", std::ios::app);
  out << episodes_csv_row(r) << "\n";
  out.flush();
}

TrainOutcome Trainer::run() {
  const int64_t total = config_.run.total_timesteps;
  session_start_ = now_seconds();
  const double session_start = session_start_;
  const int64_t session_first_step = step_, session_first_grad = grad_steps_;
  double last_progress = 0;
  bool interrupted = false;
  std::vector<float> obs(static_cast<size_t>(obs_dim()));
  while (step_ < total) {
    if (g_stop.load()) {
      interrupted = true;
      break;
    }
    const double epsilon = epsilon_at(config_.agent, step_, total);
    int action = sim::kIdle;
    rl::ActionSource source = rl::ActionSource::kRandom;
    choose_action(epsilon, &action, &source);
    std::copy(env_.observation().begin(), env_.observation().end(), obs.begin());
    const sim::StepResult& r = env_.step(action);
    ++step_;
    replay_.add(obs.data(), action, static_cast<float>(r.reward), r.observation->data(), r.terminated, source);
    const sim::Vehicle& ego = env_.state().vehicles.front();
    tracker_.add_step(r.reward, ego.speed * std::cos(ego.heading), ego.lane, source);
    learn();
    if (r.terminated || r.truncated) {
      const EpisodeRecord record = tracker_.finish(r.crashed, epsilon, step_, now_seconds());
      append_episode(record);
      recent_reward_ = episodes_ == 0 ? record.total_reward : 0.95 * recent_reward_ + 0.05 * record.total_reward;
      recent_collision_ = episodes_ == 0 ? record.collision : 0.95 * recent_collision_ + 0.05 * record.collision;
      ++episodes_;
      env_.reset();
      tracker_.start(episodes_, step_ + 1, env_.state().vehicles.front().lane, now_seconds());
    }
    const bool checkpoint_due = has_files() && step_ % config_.run.checkpoint_interval == 0 && step_ < total;
    if (checkpoint_due) save_checkpoint();
    const double now = now_seconds();
    const bool log_due = step_ % config_.run.log_interval == 0;
    if (log_due || (::isatty(2) && has_files() && now - last_progress > 0.5)) {
      last_progress = now;
      const double rate = (step_ - session_first_step) / std::max(now - session_start, 1e-9);
      char line[256];
      std::snprintf(line, sizeof line,
                    "step %lld/%lld  eps %.3f  episodes %lld  reward %.2f  collisions %.2f  %.0f steps/s  ETA %.0f s",
                    static_cast<long long>(step_), static_cast<long long>(total), epsilon,
                    static_cast<long long>(episodes_), recent_reward_, recent_collision_, rate,
                    (total - step_) / std::max(rate, 1e-9));
      if (log_due) {
        log(line);
      } else if (::isatty(2)) {
        std::fprintf(stderr, "\r%s\033[K", line);
      }
    }
  }
  const double seconds = now_seconds() - session_start;
  TrainOutcome out;
  out.steps = step_;
  out.grad_steps = grad_steps_;
  out.interrupted = interrupted;
  out.env_steps_per_s = (step_ - session_first_step) / std::max(seconds, 1e-9);
  out.grad_steps_per_s = (grad_steps_ - session_first_grad) / std::max(seconds, 1e-9);
  if (has_files()) {
    save_checkpoint();
    write_summary(interrupted, seconds);
    log(std::string(interrupted ? "interrupted" : "finished") + " at step " + std::to_string(step_) +
        "; checkpoint " + latest_checkpoint(run_dir_));
  }
  return out;
}

void Trainer::write_summary(bool interrupted, double seconds) const {
  const std::vector<EpisodeRecord> episodes = read_episodes_csv(run_dir_ + "/episodes.csv");
  const int64_t total = step_;
  const int64_t window = std::min(config_.run.summary_window, total / 2);
  const double all_seconds = prior_seconds_ + seconds;
  const json summary = {
      {"total_timesteps", config_.run.total_timesteps},
      {"steps", step_},
      {"grad_steps", grad_steps_},
      {"episodes", episodes.size()},
      {"interrupted", interrupted},
      {"whole_run", summary_json(summarize(episodes, 1))},
      {"last_window", summary_json(summarize(episodes, total - window + 1))},
      {"window_steps", window},
      {"wall_seconds", all_seconds},
      {"env_steps_per_s", step_ / std::max(all_seconds, 1e-9)},
      {"grad_steps_per_s", grad_steps_ / std::max(all_seconds, 1e-9)},
      {"exploration", config_.agent.expert_exploration ? "expert" : "random"},
  };
  json out = summary;
  if (imitation_) {
    const Imitation& im = *imitation_;
    out["imitation"] = {{"mean_imitation_reward", im.reward_count ? im.reward_sum / im.reward_count : 0.0},
                        {"discriminator_accuracy", im.steps ? im.accuracy_sum / im.steps : 0.0},
                        {"discriminator_steps", im.steps},
                        {"expert_pairs", im.pairs.size()}};
  }
  write_file_atomic(run_dir_ + "/summary.json", out.dump(2) + "\n");
}

void Trainer::save_checkpoint() const {
  Sections s;
  s["config"] = to_toml(config_);
  {
    std::ostringstream c;
    write_pod(c, step_);
    write_pod(c, episodes_);
    write_pod(c, grad_steps_);
    write_pod(c, recent_reward_);
    write_pod(c, recent_collision_);
    const double now = now_seconds();
    write_pod(c, tracker_.with_flipped_clock(now));
    write_pod(c, prior_seconds_ + (now - session_start_));
    s["counters"] = c.str();
  }
  s["rng.explore"] = rng_text(explore_rng_);
  s["rng.replay"] = rng_text(replay_rng_);
  {
    std::ostringstream e;
    sim::write_state(e, env_.state());
    s["env"] = e.str();
  }
  {
    std::ostringstream a;
    agent_.save(a);
    s["agent"] = a.str();
  }
  {
    std::ostringstream r;
    replay_.save(r);
    s["replay"] = r.str();
  }
  if (imitation_) {
    std::ostringstream d, p, c;
    imitation_->discriminator.save(d);
    imitation_->pairs.save(p);
    write_pod(c, imitation_->reward_sum);
    write_pod(c, imitation_->reward_count);
    write_pod(c, imitation_->accuracy_sum);
    write_pod(c, imitation_->steps);
    s["imitation.discriminator"] = d.str();
    s["imitation.pairs"] = p.str();
    s["imitation.counters"] = c.str();
  }
  fs::create_directories(run_dir_ + "/checkpoints");
  write_sections(latest_checkpoint(run_dir_), kCheckpointMagic, s);
}

void Trainer::load_checkpoint(const std::string& path) {
  const Sections s = read_sections(path, kCheckpointMagic);
  for (const char* name : {"counters", "rng.explore", "rng.replay", "env", "agent", "replay"}) {
    if (!s.count(name)) throw InputError(path + ": corrupt (no " + name + " section)");
  }
  try {
    std::istringstream c(s.at("counters"));
    step_ = read_pod<int64_t>(c);
    episodes_ = read_pod<int64_t>(c);
    grad_steps_ = read_pod<int64_t>(c);
    recent_reward_ = read_pod<double>(c);
    recent_collision_ = read_pod<double>(c);
    tracker_ = read_pod<EpisodeTracker>(c);
    prior_seconds_ = read_pod<double>(c);
    rng_from_text(s.at("rng.explore"), &explore_rng_);
    rng_from_text(s.at("rng.replay"), &replay_rng_);
    std::istringstream e(s.at("env"));
    env_.restore(sim::read_state(e));
    std::istringstream a(s.at("agent"));
    agent_.load(a);
    std::istringstream r(s.at("replay"));
    replay_.load(r);
    if (imitation_) {
      for (const char* name : {"imitation.discriminator", "imitation.pairs", "imitation.counters"}) {
        if (!s.count(name)) throw CorruptData(std::string("no ") + name + " section");
      }
      std::istringstream d(s.at("imitation.discriminator")), p(s.at("imitation.pairs")), c(s.at("imitation.counters"));
      imitation_->discriminator.load(d);
      imitation_->pairs.load(p);
      imitation_->reward_sum = read_pod<double>(c);
      imitation_->reward_count = read_pod<int64_t>(c);
      imitation_->accuracy_sum = read_pod<double>(c);
      imitation_->steps = read_pod<int64_t>(c);
    }
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  }
  tracker_ = tracker_.with_flipped_clock(now_seconds());
}

void prepare_new_run_dir(const std::string& run_dir) {
  if (fs::exists(run_dir) && !fs::is_directory(run_dir)) throw InputError(run_dir + ": exists and is not a directory");
  if (fs::exists(run_dir + "/config.toml") || fs::exists(run_dir + "/episodes.csv"))
    throw InputError(run_dir + ": already holds a run; use --resume " + run_dir + " or another --out");
  std::error_code ec;
  fs::create_directories(run_dir + "/checkpoints", ec);
  if (ec) throw InputError(run_dir + ": cannot create (" + ec.message() + ")");
}

}  // namespace

void request_stop() { g_stop.store(true); }

std::string latest_checkpoint(const std::string& run_dir) { return run_dir + "/checkpoints/latest.ckpt"; }

TrainOutcome train(const TrainConfig& config, const std::string& run_dir) {
  prepare_new_run_dir(run_dir);
  write_file_atomic(run_dir + "/config.toml", to_toml(config));
  write_file_atomic(run_dir + "/episodes.csv", episodes_csv_header() + "\n");
  Trainer trainer(config, run_dir);
  trainer.start_fresh();
  return trainer.run();
}

TrainOutcome resume(const std::string& run_dir, std::optional<int64_t> total_timesteps) {
  const std::string config_path = run_dir + "/config.toml";
  if (!fs::exists(config_path) || !fs::exists(run_dir + "/episodes.csv"))
    throw InputError(run_dir + ": not a run directory (no config.toml / episodes.csv)");
  const std::string checkpoint = latest_checkpoint(run_dir);
  if (!fs::exists(checkpoint)) throw InputError(checkpoint + ": missing; the run has no checkpoint to resume from");
  TrainConfig config = load_train_config(config_path, {});
  if (total_timesteps) config.run.total_timesteps = *total_timesteps;
  Trainer trainer(config, run_dir);
  trainer.load_checkpoint(checkpoint);
  if (config.run.total_timesteps < trainer.step())
    throw InputError("--steps " + std::to_string(config.run.total_timesteps) + " is below the checkpoint's step " +
                     std::to_string(trainer.step()));
  // episodes finished after the checkpoint (a killed run) are replayed: drop their rows
  std::vector<EpisodeRecord> rows = read_episodes_csv(run_dir + "/episodes.csv");
  std::string csv = episodes_csv_header() + "\n";
  for (const EpisodeRecord& r : rows) {
    if (r.last_step <= trainer.step()) csv += episodes_csv_row(r) + "\n";
  }
  write_file_atomic(run_dir + "/episodes.csv", csv);
  if (total_timesteps) write_file_atomic(config_path, to_toml(config));
  std::ofstream(run_dir + "/train.log", std::ios::app) << "resumed at step " << trainer.step() << "\n";
  return trainer.run();
}

TrainOutcome train_in_memory(const TrainConfig& config) {
  Trainer trainer(config, "");
  trainer.start_fresh();
  return trainer.run();
}

std::unique_ptr<rl::DqnAgent> load_checkpoint_agent(const std::string& path, const TrainConfig& config) {
  const Sections s = read_sections(path, kCheckpointMagic);
  if (!s.count("agent")) throw InputError(path + ": corrupt (no agent section)");
  const int obs_dim = config.env.observation.vehicles_count * static_cast<int>(config.env.observation.features.size());
  auto agent = std::make_unique<rl::DqnAgent>(config.agent.dqn, obs_dim, sim::kNumActions, 0);
  std::istringstream a(s.at("agent"));
  try {
    agent->load(a);
  } catch (const CorruptData& e) {
    throw InputError(path + ": " + e.what());
  }
  return agent;
}

}  // namespace sarad::train
