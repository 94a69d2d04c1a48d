// The traffic view's closeness rule (sim::too_close), which the planner's
// margin plans with: bumper to bumper along the road, within the lane band.
#include <gtest/gtest.h>

#include "sim/traffic_view.h"

namespace sarad::sim {
namespace {

EnvState two_vehicles(double dx, double dy) {
  EnvState state;
  Vehicle ego, other;
  ego.x = 100;
  ego.y = 4;
  other.x = ego.x + dx;
  other.y = ego.y + dy;
  state.vehicles = {ego, other};
  return state;
}

TEST(TrafficViewTest, TooCloseMeansBumperGapUnderTheMarginInTheLaneBand) {
  // 5 m long vehicles: centres 12 m apart leave a 7 m gap
  EXPECT_TRUE(too_close(two_vehicles(12, 0), 8));
  EXPECT_FALSE(too_close(two_vehicles(12, 0), 7));
  EXPECT_TRUE(too_close(two_vehicles(-12, 0), 8));    // behind counts too
  EXPECT_TRUE(too_close(two_vehicles(12, 2.9), 8));   // changing into the lane
  EXPECT_FALSE(too_close(two_vehicles(12, 4), 8));    // on the next lane
  EXPECT_FALSE(too_close(two_vehicles(12, 0), 0));    // no margin: never
  EnvState obstacle = two_vehicles(6, 0);
  obstacle.vehicles[1].is_obstacle = true;
  EXPECT_FALSE(too_close(obstacle, 8));  // road objects are not vehicles
}

}  // namespace
}  // namespace sarad::sim
