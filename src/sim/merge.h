// The road and scenes of highway-env's merge-v0 and merge-generic-v0
// (envs/merge_env.py: MergeEnv and MergeGenericEnv; docs/spec/merge.md s.2,
// s.3, s.11): `lanes` highway lanes a -> b -> c -> d and a ramp j -> k -> b
// (straight, then a sine lane converging onto the highway) that becomes the
// last, forbidden lane of b -> c, closed at its end by an obstacle. The
// sections' lengths are the layout's; merge-v0 is the layout kMergeV0.
#pragma once

#include <memory>
#include <vector>

#include "sim/numpy_random.h"
#include "sim/road_network.h"
#include "sim/scenario.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// The merge road's numbers (MergeGenericEnv's config keys).
struct MergeLayout {
  int lanes = 2;  // highway lanes (lanes_count)
  // [m] the sections: the highway a -> b is before + converge long, the ramp
  // j -> k before; k -> b converges along converge; b -> c, where the ramp
  // runs beside the highway, is parallel long; c -> d after
  double before = 150, converge = 80, parallel = 80, after = 150;
  double speed_limit = 30;  // [m/s] of every lane
  // the lines are MergeEnv's own (merge-v0: the merge section's outer line
  // striped) rather than straight_road_network's; rendering only
  bool merge_env_lines = false;

  // MergeGenericEnv.end_position: the episode ends once the ego is past this x [m].
  double end_x() const { return before + converge + parallel + after - 90; }
};

// MergeEnv._make_road's numbers: two lanes, 150, 80, 80 and 150 m, StraightLane's
// default speed limit (20 m/s) and its own lines. Its end_x() is 370 m.
inline constexpr MergeLayout kMergeV0 = {2, 150, 80, 80, 150, 20, true};

struct MergeRoad {
  RoadNetwork network;  // lanes in highway-env's graph order (nodes a, b, c, j, k)
  Vec2 obstacle;        // [m] centre of the Obstacle at the end of (b, c, lanes)
  // ("b", "c", 2), the lane MergeEnv's merging_speed term watches (the ramp
  // on two lanes, a highway lane on more); -1 when there is none (one lane)
  LaneId merge_lane = -1;
};

MergeRoad merge_road(const MergeLayout& layout);

// MergeEnv._make_vehicles (docs/spec/merge.md s.3), in road order: the ego
// (MDPVehicle of `target_speeds`, 30 m/s) 30 m along (a, b, 1); three IDM
// vehicles on a random lane of a -> b near 90, 70 and 5 m at about 29, 31 and
// 31.5 m/s; the merging vehicle 110 m along the ramp (j, k, 0) at 20 m/s,
// targeting 30; then the obstacle. Draws integers(2), uniform, uniform per
// IDM vehicle from `rng`.
// `drivers`: the other vehicles' class (set_driver_class).
std::vector<Vehicle> merge_scene(const MergeRoad& road, const std::vector<double>& target_speeds,
                                 NumpyGenerator* rng, DriverClass drivers = DriverClass::kIdm);

// MergeGenericEnv._make_vehicles (docs/spec/merge.md s.3, s.11), in road order: the
// ego 30 m along (a, b, lanes - 1) at 30 m/s; up to `vehicles_count` IDM
// vehicles, each placed at the first of 10 tries (integers(lanes),
// uniform(0, before + converge + parallel)) more than 15 m along its lane from
// every vehicle placed on that lane, at 30 + uniform(-2, 2) m/s; the merging
// vehicle 60 m along the ramp at 20 m/s, targeting 30; then the obstacle.
std::vector<Vehicle> merge_generic_scene(const MergeRoad& road, const MergeLayout& layout, int vehicles_count,
                                         const std::vector<double>& target_speeds, NumpyGenerator* rng,
                                         DriverClass drivers = DriverClass::kIdm);

// MergeEnv's rules (docs/spec/merge.md s.7) on merge_road(kMergeV0) with
// merge_scene, or, for Scenario::kMergeGeneric, MergeGenericEnv's: the same
// rules on the road of the config's layout (lanes_count and the four
// *_merge_length keys) with merge_generic_scene.
std::unique_ptr<const ScenarioRules> make_merge_rules(const EnvConfig& config);

}  // namespace sarad::sim
