// Embedders (module scene): a scene as a unit vector for retrieval. One
// memory never mixes embedders (their name and dimension are stored with it).
//
// "scene-v1" (embedded default, 18 values before normalisation): per lane
// offset -1 / 0 / +1 of the ego's target lane: exists (0/1), gap ahead / 100 m
// (1 when free, capped at 1), (lead speed - ego speed) / 10 m/s (clipped to
// +-2), gap behind / 100 m, (rear speed - ego speed) / 10 m/s; then ego speed
// / 30 m/s, lane / (lanes - 1), and a constant 0.5 (no scene is the zero
// vector). "openai" (expert/openai_embedder.h): an /embeddings model over
// the scene text.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/config.h"
#include "sim/vehicle.h"

namespace sarad::scene {

struct EmbedInput {
  const sim::EnvConfig* config = nullptr;
  const sim::EnvState* state = nullptr;
  std::string scene_text;
};

class Embedder {
 public:
  virtual ~Embedder() = default;
  virtual std::string name() const = 0;  // stored with the memory
  virtual int dimension() const = 0;
  // Unit vectors, one per input.
  virtual std::vector<std::vector<float>> embed(const std::vector<EmbedInput>& inputs) = 0;
};

std::unique_ptr<Embedder> make_scene_embedder();

// Scales `v` to unit length (a zero vector stays zero).
void normalise(std::vector<float>* v);

}  // namespace sarad::scene
