// Observation types other than Kinematics (HighwayEnv::observe holds that
// one): highway-env's TimeToCollisionObservation
// (envs/common/observation.py, envs/common/finite_mdp.py: compute_ttc_grid;
// docs/spec/road-network.md s.12), on any road, and parking's
// KinematicsGoalObservation.
#pragma once

#include <vector>

#include "sim/config.h"
#include "sim/vehicle.h"

namespace sarad::sim {

// The grid's time bins: int(horizon / (1 / policy_frequency)).
int ttc_time_bins(const EnvConfig& config);

// The observation's shape: 3 ego speeds (its speed index - 1, itself, + 1,
// the edge speed repeated beyond the ends) x 3 lanes (its lane id - 1,
// itself, + 1 on its road; 1 beyond the road) x ttc_time_bins(config).
inline constexpr int kTtcSpeeds = 3, kTtcLanes = 3;

// TimeToCollisionObservation.observe for the ego (state.vehicles[0]): for
// each of those speeds and lanes, the cost in {0, 0.5, 1} of meeting a
// vehicle in each time bin of 1 / policy_frequency s: 1 for its centre,
// 0.5 for its ends (+-5 m), at constant speeds along the ego's lane, for
// the vehicles on its road or a road connected to it within 3 roads (on a
// road with another lane count: every lane). Road objects are not counted.
// Writes kTtcSpeeds x kTtcLanes x ttc_time_bins floats, row-major, to `out`.
// `grid` is scratch storage.
void observe_time_to_collision(const EnvState& state, const EnvConfig& config, std::vector<double>* grid,
                               float* out);

// KinematicsGoalObservation.observe (docs/spec/parking.md s.4) as
// kGoalObservationRows rows of the configured features: observation and
// achieved_goal (both the ego's features over `scales`), then desired_goal
// (its goal landmark's: RoadObject.to_dict, so vx = vy = 0). Writes
// 3 x features floats, row-major, to `out`.
// REQUIRES: state.vehicles holds a landmark (parking's goal).
inline constexpr int kGoalObservationRows = 3;
// Feature f of Vehicle.to_dict (vx, vy = speed (cos, sin) heading) or, for
// a road object, of RoadObject.to_dict (vx = vy = 0). REQUIRES: f is one
// RoadObject.to_dict has (presence, x, y, vx, vy, cos_h, sin_h).
double goal_feature(const Vehicle& v, Feature f);
void observe_kinematics_goal(const EnvState& state, const ObservationConfig& observation, float* out);

}  // namespace sarad::sim
