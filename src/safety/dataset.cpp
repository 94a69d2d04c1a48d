#include "safety/dataset.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/binary_io.h"
#include "base/blob_file.h"
#include "base/error.h"
#include "base/files.h"
#include "base/rng.h"
#include "scene/scene_text.h"
#include "safety/features.h"
#include "sim/state_io.h"
#include "sim/vec_env.h"

namespace sarad::safety {
namespace {

using nlohmann::json;

constexpr const char* kDatasetMagic = "SARADDATA";
constexpr int kShards = 8;              // fixed: results do not depend on the thread count
constexpr int kEpisodesPerRound = 8;    // per shard
constexpr int64_t kMaxEpisodes = 2000000;
constexpr const char* kPredictorSystem =
    "You judge the safety of a driving action on a highway. Answer yes or no only.";

struct Row {
  std::vector<float> x;
  uint8_t label = 0, action = 0;
  int64_t episode = 0;
  Split split = Split::kTrain;
  bool has_state = false;
  sim::EnvState state;
  std::string text;
};

// What one env of the collection keeps besides the env: its generator of
// actions, policy and this round's rows.
struct Shard {
  std::mt19937_64 rng;
  std::unique_ptr<policy::Policy> policy;  // draws from rng
  std::vector<Row> risky, safe;  // this round's
  int64_t steps = 0, risky_candidates = 0;
};

void run_episode(const CollectOptions& o, int64_t episode, sim::HighwayEnv& env, Shard* shard) {
  env.reset(stream_seed(o.seed, 1000000 + static_cast<uint64_t>(episode)));
  const Split split = split_of(o.seed, episode, o.validation_share, o.test_share);
  const int n_features = feature_count(env.config());
  std::vector<Row> rows;
  bool crashed = false;
  for (;;) {
    const Situation s = situation_of(env);
    const int action = shard->policy->decide(env).action;
    Row row;
    row.x.resize(static_cast<size_t>(n_features));
    features(s, action, row.x.data());
    row.action = static_cast<uint8_t>(action);
    row.episode = episode;
    row.split = split;
    if (split == Split::kTest) {
      row.has_state = true;
      row.state = env.state();
    }
    if (o.keep_scene_text) row.text = collision_query(scene::scene_text(env.config(), env.state(), s.available), action);
    rows.push_back(std::move(row));
    const sim::StepResult& r = env.step(action);
    if (r.terminated || r.truncated) {
      crashed = r.crashed;
      break;
    }
  }
  const std::vector<uint8_t> labels = label_steps(static_cast<int>(rows.size()), crashed, o.horizon);
  std::uniform_real_distribution<double> unit(0, 1);
  shard->steps += static_cast<int64_t>(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    rows[i].label = labels[i];
    if (labels[i]) {
      ++shard->risky_candidates;
      shard->risky.push_back(std::move(rows[i]));
    } else if (unit(shard->rng) < o.safe_keep) {
      shard->safe.push_back(std::move(rows[i]));
    }
  }
}

void write_csv(const Dataset& d, const std::vector<std::string>& names, const std::string& path) {
  std::ostringstream out;
  out << "episode,split,label,action";
  for (const std::string& n : names) out << ',' << n;
  out << '\n';
  char number[32];
  for (size_t i = 0; i < d.size(); ++i) {
    out << d.episode[i] << ',' << split_name(d.split[i]) << ',' << int(d.label[i]) << ',' << int(d.action[i]);
    const float* x = d.row(i);
    for (int k = 0; k < d.feature_count; ++k) {
      std::snprintf(number, sizeof number, ",%.7g", static_cast<double>(x[k]));
      out << number;
    }
    out << '\n';
  }
  write_file_atomic(path, out.str());
}

}  // namespace

const char* const kCollisionQuestion =
    "Will the ego vehicle collide within the next 3 seconds if it takes the proposed action? Answer yes or no.";

std::string collision_query(const std::string& scene_text, int action) {
  return scene_text + "Proposed action: " + sim::action_name(action) + " (Action_id: " + std::to_string(action) + ")";
}

const char* split_name(Split s) {
  switch (s) {
    case Split::kTrain: return "train";
    case Split::kValidation: return "validation";
    case Split::kTest: return "test";
  }
  return "?";
}

std::vector<size_t> Dataset::rows_of(Split s) const {
  std::vector<size_t> rows;
  for (size_t i = 0; i < size(); ++i) {
    if (split[i] == s) rows.push_back(i);
  }
  return rows;
}

std::vector<uint8_t> label_steps(int steps, bool crashed, int horizon) {
  std::vector<uint8_t> labels(static_cast<size_t>(std::max(steps, 0)), 0);
  if (crashed) {
    for (int k = std::max(0, steps - horizon); k < steps; ++k) labels[static_cast<size_t>(k)] = 1;
  }
  return labels;
}

Split split_of(uint64_t seed, int64_t episode, double validation_share, double test_share) {
  const double u = static_cast<double>(stream_seed(seed ^ 0x5eed5b1175ULL, static_cast<uint64_t>(episode)) >> 11) * 0x1.0p-53;
  if (u < test_share) return Split::kTest;
  if (u < test_share + validation_share) return Split::kValidation;
  return Split::kTrain;
}

Dataset collect(const sim::EnvConfig& config, const CollectOptions& o, const policy::Factory& policy,
                const std::function<void(int64_t, int64_t)>& progress) {
  if (o.per_class < 1) throw InputError("--per-class: must be >= 1");
  std::vector<Shard> shards(kShards);
  for (int s = 0; s < kShards; ++s) {
    shards[s].rng.seed(stream_seed(o.seed, 100 + static_cast<uint64_t>(s)));
    shards[s].policy = policy(&shards[s].rng);
  }
  sim::VecEnv envs(config, kShards, 0, std::max(1, o.threads));
  std::vector<Row> risky, safe;
  int64_t round = 0, episodes = 0;
  while (static_cast<int>(risky.size()) < o.per_class || static_cast<int>(safe.size()) < o.per_class) {
    if (episodes >= kMaxEpisodes)
      throw InputError("--policy " + o.policy + ": only " + std::to_string(risky.size()) + " risky pairs in " +
                       std::to_string(episodes) + " episodes; use a policy that crashes more (mixed, random) or a smaller --per-class");
    envs.run([&](int s, sim::HighwayEnv& env) {
      for (int e = 0; e < kEpisodesPerRound; ++e)
        run_episode(o, (round * kShards + s) * kEpisodesPerRound + e, env, &shards[static_cast<size_t>(s)]);
    });
    for (Shard& shard : shards) {
      for (Row& r : shard.risky) risky.push_back(std::move(r));
      for (Row& r : shard.safe) safe.push_back(std::move(r));
      shard.risky.clear();
      shard.safe.clear();
    }
    ++round;
    episodes += kShards * kEpisodesPerRound;
    if (progress) progress(static_cast<int64_t>(risky.size()), static_cast<int64_t>(safe.size()));
  }
  std::mt19937_64 rng(stream_seed(o.seed, 77));
  std::shuffle(risky.begin(), risky.end(), rng);
  std::shuffle(safe.begin(), safe.end(), rng);
  risky.resize(static_cast<size_t>(o.per_class));
  safe.resize(static_cast<size_t>(o.per_class));
  std::vector<Row> rows;
  rows.reserve(2 * static_cast<size_t>(o.per_class));
  for (Row& r : risky) rows.push_back(std::move(r));
  for (Row& r : safe) rows.push_back(std::move(r));
  std::shuffle(rows.begin(), rows.end(), rng);

  Dataset d;
  d.feature_count = feature_count(config);
  int64_t steps = 0, candidates = 0;
  for (const Shard& s : shards) {
    steps += s.steps;
    candidates += s.risky_candidates;
  }
  json splits = json::object();
  for (const Row& r : rows) {
    d.x.insert(d.x.end(), r.x.begin(), r.x.end());
    d.label.push_back(r.label);
    d.action.push_back(r.action);
    d.split.push_back(r.split);
    d.episode.push_back(r.episode);
    d.state_index.push_back(r.has_state ? static_cast<int32_t>(d.states.size()) : -1);
    if (r.has_state) d.states.push_back(r.state);
    if (o.keep_scene_text) d.scene_text.push_back(r.text);
    json& c = splits[split_name(r.split)];
    if (!c.is_object()) c = {{"risky", 0}, {"safe", 0}};
    c[r.label ? "risky" : "safe"] = c[r.label ? "risky" : "safe"].get<int64_t>() + 1;
  }
  d.manifest_json = json{{"feature_version", kFeatureVersion},
                         {"features", feature_names(config)},
                         {"per_class", o.per_class},
                         {"rows", rows.size()},
                         {"policy", o.policy},
                         {"seed", o.seed},
                         {"horizon", o.horizon},
                         {"safe_keep", o.safe_keep},
                         {"episodes", episodes},
                         {"steps", steps},
                         {"risky_candidates", candidates},
                         {"base_rate", steps > 0 ? static_cast<double>(candidates) / static_cast<double>(steps) : 0.0},
                         {"splits", splits},
                         {"scene_text_version", scene::kSceneTextVersion},
                         {"env", json::parse(sim::config_to_json(config))}}
                        .dump(2);
  return d;
}

std::string collect_identity_json(const sim::EnvConfig& config, const CollectOptions& o) {
  return json{{"env", json::parse(sim::config_to_json(config))},
              {"per_class", o.per_class},
              {"policy", o.policy},
              {"seed", o.seed},
              {"horizon", o.horizon},
              {"safe_keep", o.safe_keep},
              {"validation_share", o.validation_share},
              {"test_share", o.test_share},
              {"keep_scene_text", o.keep_scene_text},
              {"dataset_format", kDatasetFormat},
              {"feature_version", kFeatureVersion},
              {"scene_text_version", scene::kSceneTextVersion}}
      .dump();
}

void save_dataset(const Dataset& d, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create (" + ec.message() + ")");
  Sections s;
  s["manifest"] = d.manifest_json;
  std::ostringstream x, label, action, split, episode, index, states, texts;
  write_pod(x, static_cast<int32_t>(d.feature_count));
  write_vector(x, d.x);
  write_vector(label, d.label);
  write_vector(action, d.action);
  std::vector<uint8_t> splits;
  for (Split v : d.split) splits.push_back(static_cast<uint8_t>(v));
  write_vector(split, splits);
  write_vector(episode, d.episode);
  write_vector(index, d.state_index);
  write_pod(states, static_cast<uint64_t>(d.states.size()));
  for (const sim::EnvState& st : d.states) sim::write_state(states, st);
  s["x"] = x.str();
  s["label"] = label.str();
  s["action"] = action.str();
  s["split"] = split.str();
  s["episode"] = episode.str();
  s["state_index"] = index.str();
  s["states"] = states.str();
  if (!d.scene_text.empty()) {
    write_pod(texts, static_cast<uint64_t>(d.scene_text.size()));
    for (const std::string& t : d.scene_text) write_string(texts, t);
    s["scene_text"] = texts.str();
  }
  write_sections(dir + "/dataset.bin", kDatasetMagic, s);
  write_file_atomic(dir + "/manifest.json", d.manifest_json + "\n");
  const json manifest = json::parse(d.manifest_json);
  write_csv(d, manifest["features"].get<std::vector<std::string>>(), dir + "/samples.csv");
}

Dataset load_dataset(const std::string& dir) {
  const std::string path = dir + "/dataset.bin";
  if (!std::filesystem::exists(path)) throw InputError(path + ": missing (collect one with: sarad collect --out " + dir + ")");
  const Sections s = read_sections(path, kDatasetMagic);
  Dataset d;
  try {
    for (const char* name : {"manifest", "x", "label", "action", "split", "episode", "state_index", "states"}) {
      if (!s.count(name)) throw CorruptData(std::string("no ") + name + " section");
    }
    d.manifest_json = s.at("manifest");
    const json manifest = json::parse(d.manifest_json);
    if (manifest.value("feature_version", "") != kFeatureVersion)
      throw InputError(path + ": features of version " + manifest.value("feature_version", "?") + ", this sarad computes " +
                       kFeatureVersion + "; collect the dataset again");
    constexpr uint64_t kMax = uint64_t{1} << 32;
    std::istringstream x(s.at("x")), label(s.at("label")), action(s.at("action")), split(s.at("split")),
        episode(s.at("episode")), index(s.at("state_index")), states(s.at("states"));
    d.feature_count = read_pod<int32_t>(x);
    d.x = read_vector<float>(x, kMax);
    d.label = read_vector<uint8_t>(label, kMax);
    d.action = read_vector<uint8_t>(action, kMax);
    for (uint8_t v : read_vector<uint8_t>(split, kMax)) {
      if (v > 2) throw CorruptData("bad split value");
      d.split.push_back(static_cast<Split>(v));
    }
    d.episode = read_vector<int64_t>(episode, kMax);
    d.state_index = read_vector<int32_t>(index, kMax);
    const auto n_states = read_pod<uint64_t>(states);
    if (n_states > d.label.size()) throw CorruptData("implausible state count");
    for (uint64_t k = 0; k < n_states; ++k) d.states.push_back(sim::read_state(states));
    if (s.count("scene_text")) {
      std::istringstream texts(s.at("scene_text"));
      const auto n = read_pod<uint64_t>(texts);
      if (n != d.label.size()) throw CorruptData("scene text count");
      for (uint64_t k = 0; k < n; ++k) d.scene_text.push_back(read_string(texts));
    }
    const size_t n = d.label.size();
    if (d.feature_count <= 0 || d.x.size() != n * static_cast<size_t>(d.feature_count) || d.action.size() != n ||
        d.split.size() != n || d.episode.size() != n || d.state_index.size() != n)
      throw CorruptData("section sizes disagree");
    for (int32_t i : d.state_index) {
      if (i >= static_cast<int32_t>(d.states.size())) throw CorruptData("bad state index");
    }
  } catch (const CorruptData& e) {
    throw InputError(path + ": corrupt (" + e.what() + ")");
  } catch (const json::exception& e) {
    throw InputError(path + ": corrupt manifest (" + e.what() + ")");
  }
  return d;
}

void export_llama_factory(const Dataset& d, const std::string& dir) {
  if (d.scene_text.size() != d.size()) throw InputError("--export llama-factory: the dataset has no scene texts");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create (" + ec.message() + ")");
  std::string train, validation;
  for (size_t i = 0; i < d.size(); ++i) {
    if (d.split[i] == Split::kTest) continue;
    const std::string line = json{{"instruction", kCollisionQuestion},
                                  {"input", d.scene_text[i]},
                                  {"output", d.label[i] ? "yes" : "no"},
                                  {"system", kPredictorSystem}}
                                 .dump() + "\n";
    (d.split[i] == Split::kTrain ? train : validation) += line;
  }
  write_file_atomic(dir + "/sarad_collision_train.jsonl", train);
  write_file_atomic(dir + "/sarad_collision_val.jsonl", validation);
  const json columns = {{"prompt", "instruction"}, {"query", "input"}, {"response", "output"}, {"system", "system"}};
  const json info = {{"sarad_collision", {{"file_name", "sarad_collision_train.jsonl"}, {"formatting", "alpaca"}, {"columns", columns}}},
                     {"sarad_collision_val", {{"file_name", "sarad_collision_val.jsonl"}, {"formatting", "alpaca"}, {"columns", columns}}}};
  write_file_atomic(dir + "/dataset_info.json", info.dump(2) + "\n");
  write_file_atomic(dir + "/lora_sft.yaml",
                    "# sarad collision predictor: LoRA SFT of Qwen3-0.6B with the paper's settings.\n"
                    "# Run from this directory: llamafactory-cli train lora_sft.yaml\n"
                    "model_name_or_path: Qwen/Qwen3-0.6B\n"
                    "stage: sft\n"
                    "do_train: true\n"
                    "finetuning_type: lora\n"
                    "lora_rank: 8\n"
                    "lora_target: all\n"
                    "dataset_dir: .\n"
                    "dataset: sarad_collision\n"
                    "eval_dataset: sarad_collision_val\n"
                    "template: qwen3_nothink\n"
                    "cutoff_len: 2048\n"
                    "per_device_train_batch_size: 8\n"
                    "gradient_accumulation_steps: 2\n"
                    "learning_rate: 5.0e-5\n"
                    "lr_scheduler_type: cosine\n"
                    "warmup_ratio: 0.1\n"
                    "num_train_epochs: 5.0\n"
                    "fp16: true\n"
                    "logging_steps: 10\n"
                    "save_steps: 500\n"
                    "output_dir: saves/qwen3-0.6b-sarad-collision-lora\n");
}

// The system turn of the LLM predictor (the same at training and query time).
const char* predictor_system() { return kPredictorSystem; }

}  // namespace sarad::safety
