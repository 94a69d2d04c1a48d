#include "scene/embedder.h"

#include <algorithm>
#include <cmath>

#include "sim/traffic_view.h"

namespace sarad::scene {
namespace {

constexpr int kSceneDimension = 18;

class SceneEmbedder : public Embedder {
 public:
  std::string name() const override { return "scene-v1"; }
  int dimension() const override { return kSceneDimension; }
  std::vector<std::vector<float>> embed(const std::vector<EmbedInput>& inputs) override {
    std::vector<std::vector<float>> out;
    out.reserve(inputs.size());
    for (const EmbedInput& in : inputs) {
      const sim::TrafficView view = sim::view_of(*in.config, *in.state);
      std::vector<float> v;
      v.reserve(kSceneDimension);
      const auto gap = [](double g) { return static_cast<float>(std::min(g / 100.0, 1.0)); };
      const auto dv = [](double d) { return static_cast<float>(std::clamp(d / 10.0, -2.0, 2.0)); };
      for (const sim::LaneGaps& g : view.lanes) {
        v.push_back(g.exists ? 1.0f : 0.0f);
        v.push_back(g.exists ? gap(g.gap_ahead) : 0.0f);
        v.push_back(g.exists && g.gap_ahead < 1e8 ? dv(g.lead_speed - view.speed) : 0.0f);
        v.push_back(g.exists ? gap(g.gap_behind) : 0.0f);
        v.push_back(g.exists && g.gap_behind < 1e8 ? dv(g.rear_speed - view.speed) : 0.0f);
      }
      const int lanes = in.config->lanes_count;
      v.push_back(static_cast<float>(view.speed / 30.0));
      v.push_back(lanes > 1 ? static_cast<float>(view.lane) / static_cast<float>(lanes - 1) : 0.0f);
      v.push_back(0.5f);
      normalise(&v);
      out.push_back(std::move(v));
    }
    return out;
  }
};

}  // namespace

void normalise(std::vector<float>* v) {
  double norm = 0;
  for (float x : *v) norm += static_cast<double>(x) * x;
  norm = std::sqrt(norm);
  if (norm == 0) return;
  for (float& x : *v) x = static_cast<float>(x / norm);
}

std::unique_ptr<Embedder> make_scene_embedder() { return std::make_unique<SceneEmbedder>(); }

}  // namespace sarad::scene
