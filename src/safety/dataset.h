// The collision dataset: (state, action) pairs labelled by what followed.
//
// Risky (label 1): the pairs of the `horizon` policy steps up to and
// including a step whose outcome is a collision. Safe (label 0): pairs with
// no collision in that step and the next horizon - 1 (kept at random with
// probability safe_keep, so they spread over the episodes). Both classes are
// cut to per_class and shuffled; the split into train / validation / test is
// by episode, so no episode feeds two splits. Test rows keep their full
// simulator state (for the label oracle and the scene text).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "policy/policy.h"
#include "sim/config.h"
#include "sim/highway_env.h"

namespace sarad::safety {

enum class Split : uint8_t { kTrain = 0, kValidation = 1, kTest = 2 };
const char* split_name(Split s);

struct CollectOptions {
  int per_class = 20000;
  std::string policy = "mixed";  // recorded in the manifest
  uint64_t seed = 0;
  int horizon = 3;               // policy steps
  double safe_keep = 0.25;       // chance a safe pair is kept
  double validation_share = 0.15, test_share = 0.15;  // of the episodes
  int threads = 2;               // results do not depend on it
  bool keep_scene_text = false;  // the scene text of every row (LLaMA-Factory export)
};

struct Dataset {
  int feature_count = 0;
  std::vector<float> x;           // rows x feature_count
  std::vector<uint8_t> label, action;
  std::vector<Split> split;
  std::vector<int64_t> episode;
  std::vector<int32_t> state_index;   // per row: index into states, -1 = not kept
  std::vector<sim::EnvState> states;  // test rows
  std::vector<std::string> scene_text;  // per row, when kept
  std::string manifest_json;       // counts, policy, seed, env config, feature version, base rate
  size_t size() const { return label.size(); }
  const float* row(size_t i) const { return x.data() + i * static_cast<size_t>(feature_count); }
  // The rows of one split.
  std::vector<size_t> rows_of(Split s) const;
};

// The labels of an episode's `steps` policy steps (1 = risky), which ended
// in a crash at its last step when `crashed`.
std::vector<uint8_t> label_steps(int steps, bool crashed, int horizon);
// The split of an episode (a hash of seed and episode: no leakage).
Split split_of(uint64_t seed, int64_t episode, double validation_share, double test_share);

// Runs episodes until both classes have per_class pairs, each env driven by
// an instance of `policy` drawing from that env's generator (the one the
// collector's own draws come from). `progress` (may be empty) gets (risky,
// safe) after every round.
Dataset collect(const sim::EnvConfig& config, const CollectOptions& options, const policy::Factory& policy,
                const std::function<void(int64_t, int64_t)>& progress = {});

// The layout of dataset.bin; bumped whenever it changes.
inline constexpr int kDatasetFormat = 1;

// Everything that decides a collected dataset's rows, as one JSON object:
// the env, the policy and every option that changes the output (not the
// thread count), the dataset format, the feature and scene-text versions.
// Caches of datasets key on it.
std::string collect_identity_json(const sim::EnvConfig& config, const CollectOptions& options);

// dir/dataset.bin (checksummed sections), dir/manifest.json, dir/samples.csv.
void save_dataset(const Dataset& d, const std::string& dir);
// Throws InputError naming the file when it is missing, corrupt or of
// another feature version.
Dataset load_dataset(const std::string& dir);
// LLaMA-Factory's alpaca JSONL + dataset_info.json + a LoRA SFT YAML with the
// paper's settings. REQUIRES: the dataset kept its scene texts.
void export_llama_factory(const Dataset& d, const std::string& dir);

// The LLM predictor's fixed yes/no question, its system turn and its input
// (identical in the LLaMA-Factory export and at query time).
extern const char* const kCollisionQuestion;
const char* predictor_system();
std::string collision_query(const std::string& scene_text, int action);

}  // namespace sarad::safety
