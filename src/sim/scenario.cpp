#include "sim/scenario.h"

#include "sim/exit.h"
#include "sim/highway.h"
#include "sim/intersection.h"
#include "sim/lane_keeping.h"
#include "sim/merge.h"
#include "sim/parking.h"
#include "sim/racetrack.h"
#include "sim/roundabout.h"
#include "sim/two_way.h"
#include "sim/u_turn.h"

namespace sarad::sim {

std::unique_ptr<const ScenarioRules> make_scenario_rules(const EnvConfig& config) {
  switch (config.scenario) {
    case Scenario::kMerge:
    case Scenario::kMergeGeneric: return make_merge_rules(config);
    case Scenario::kTwoWay: return make_two_way_rules(config);
    case Scenario::kUTurn: return make_u_turn_rules(config);
    case Scenario::kRoundabout:
    case Scenario::kRoundaboutGeneric: return make_roundabout_rules(config);
    case Scenario::kExit: return make_exit_rules(config);
    case Scenario::kIntersection: return make_intersection_rules(config);
    case Scenario::kParking: return make_parking_rules(config);
    case Scenario::kRacetrack:
    case Scenario::kRacetrackLarge:
    case Scenario::kRacetrackOval: return make_racetrack_rules(config);
    case Scenario::kLaneKeeping: return make_lane_keeping_rules(config);
    case Scenario::kHighway: break;
  }
  return make_highway_rules(config);
}

}  // namespace sarad::sim
