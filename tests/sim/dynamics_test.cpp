// Vehicle dynamics and driver models against spec/highway-env.md's checked
// figures (s.6-8), on small hand-made scenes.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/highway_env.h"
#include "sim/regulation.h"
#include "sim/roundabout.h"
#include "sim/traffic.h"

namespace sarad::sim {
namespace {

EnvConfig config_for(const char* preset) {
  EnvConfig c = make_preset(preset);
  c.lanes_count = 4;
  c.duration = 40;
  return c;
}

SceneVehicle car(double x, int lane, double speed) {
  SceneVehicle v;
  v.x = x;
  v.lane = lane;
  v.speed = speed;
  return v;
}

Scene ego_only(double speed, int lane = 1) {
  Scene s;
  s.ego = car(100, lane, speed);
  return s;
}

TEST(EgoTest, FasterResponseAt15Hz) {
  HighwayEnv env(config_for("highway-v0"));
  env.reset(ego_only(25));
  env.step(kFaster);
  EXPECT_NEAR(env.state().vehicles[0].speed, 30 - 5 * std::pow(8.0 / 9, 15), 1e-9);
  EXPECT_NEAR(env.state().vehicles[0].speed, 29.1456, 1e-4);
  EXPECT_EQ(env.state().vehicles[0].speed_index, 2);
}

TEST(EgoTest, FasterResponseAt5Hz) {
  HighwayEnv env(config_for("highway-fast-v0"));
  env.reset(ego_only(25));
  env.step(kFaster);
  EXPECT_NEAR(env.state().vehicles[0].speed, 30 - 5 * std::pow(2.0 / 3, 5), 1e-9);
}

TEST(EgoTest, SlowerDerivesIndexFromActualSpeed) {
  HighwayEnv env(config_for("highway-v0"));
  Scene s = ego_only(24);
  s.ego.target_speed = 30;  // target 30, actual 24 -> index of 24 is 1, minus 1 -> 20
  env.reset(s);
  env.step(kSlower);
  EXPECT_EQ(env.state().vehicles[0].speed_index, 0);
  EXPECT_EQ(env.state().vehicles[0].target_speed, 20);
}

TEST(EgoTest, SpeedIndexRoundsHalfToEven) {
  const std::vector<double> speeds = {20, 25, 30};
  EXPECT_EQ(speed_to_index(speeds, 22.5), 0);
  EXPECT_EQ(speed_to_index(speeds, 27.5), 2);
  EXPECT_EQ(speed_to_index(speeds, 22.6), 1);
}

TEST(EgoTest, LaneChangeFollowsCheckedCurveAt15Hz) {
  HighwayEnv env(config_for("highway-v0"));
  env.reset(ego_only(25, 1));
  std::vector<Vehicle> frames;
  env.set_frame_observer([&](const EnvState& s) { frames.push_back(s.vehicles[0]); });
  env.step(kLaneRight);
  ASSERT_EQ(frames.size(), 15u);
  EXPECT_NEAR(frames.back().y, 7.408, 1e-3);  // 85 % of the 4 m in 1 s
  int peak = 0;
  for (int k = 0; k < 15; ++k) {
    if (frames[k].heading > frames[peak].heading) peak = k;
  }
  EXPECT_EQ(peak, 4);  // after 5 sub-steps (0.33 s)
  EXPECT_NEAR(frames[peak].heading, 0.189, 1e-3);
  int switched = 0;
  while (frames[switched].lane == 1) ++switched;
  EXPECT_GT(frames[switched].y, 6.0);
  EXPECT_NEAR((switched + 1) / 15.0, 0.47, 0.04);
  env.step(kIdle);
  EXPECT_NEAR((env.state().vehicles[0].y - 4) / 4, 0.989, 1e-3);
}

TEST(EgoTest, LaneChangeAt5Hz) {
  HighwayEnv env(config_for("highway-fast-v0"));
  env.reset(ego_only(25, 1));
  env.step(kLaneRight);
  EXPECT_NEAR((env.state().vehicles[0].y - 4) / 4, 0.915, 1e-3);
}

TEST(EgoTest, LaneChangeCandidateComesFromTargetLane) {
  HighwayEnv env(config_for("highway-v0"));
  env.reset(ego_only(25, 0));
  env.step(kLaneLeft);  // already leftmost: the clip keeps lane 0
  EXPECT_EQ(env.state().vehicles[0].target_lane, 0);
  EXPECT_EQ(env.state().vehicles[0].y, 0);
}

TEST(IdmTest, FreeRoadAccelerationFormula) {
  const RoadNetwork road = RoadNetwork::straight_road(4);
  Vehicle v;
  v.speed = 20;
  v.target_speed = 25;
  v.delta = 4;
  EXPECT_NEAR(idm_acceleration(road, v, &v, nullptr), 3 * (1 - std::pow(20.0 / 25, 4)), 1e-12);
  v.target_speed = 40;  // clipped to the 30 m/s limit
  EXPECT_NEAR(idm_acceleration(road, v, &v, nullptr), 3 * (1 - std::pow(20.0 / 30, 4)), 1e-12);
  EXPECT_EQ(idm_acceleration(road, v, nullptr, &v), 0);
}

TEST(IdmTest, FreeRoadVehicleReachesItsTargetSpeed) {
  HighwayEnv env(config_for("highway-v0"));
  Scene s = ego_only(25, 0);
  SceneVehicle npc = car(300, 3, 18);
  npc.target_speed = 24;
  npc.timer = 0;
  s.others.push_back(npc);
  env.reset(s);
  for (int t = 0; t < 20; ++t) env.step(kIdle);
  const Vehicle& v = env.state().vehicles[1];
  EXPECT_NEAR(v.speed, 24, 0.05);
  EXPECT_LE(v.speed, 24);
  EXPECT_EQ(v.lane, 3);  // nobody to overtake: it keeps its lane
}

TEST(IdmTest, FollowerSettlesBehindSlowerLeader) {
  EnvConfig c = config_for("highway-v0");
  c.lanes_count = 1;  // no lane to change to
  HighwayEnv env(c);
  Scene s = ego_only(25, 0);
  s.ego.x = 1000;  // far ahead and faster than both: out of the way
  SceneVehicle leader = car(300, 0, 20), follower = car(250, 0, 24);
  leader.target_speed = 20;
  follower.target_speed = 24;
  s.others = {leader, follower};
  env.reset(s);
  double min_gap = 1e9;
  for (int t = 0; t < 30; ++t) {
    env.step(kIdle);
    const auto& vs = env.state().vehicles;
    min_gap = std::min(min_gap, vs[1].x - vs[2].x);
  }
  const auto& vs = env.state().vehicles;
  EXPECT_FALSE(vs[1].crashed || vs[2].crashed);
  EXPECT_GT(min_gap, Road::kVehicleLength + 10);
  EXPECT_NEAR(vs[2].speed, vs[1].speed, 0.1);  // matched the leader's speed
  // at equilibrium the IDM gap satisfies 3 (1 - (v/v0)^d) = 3 (d*/d)^2
  const double v = vs[2].speed, d_star = 10 + v * 1.5, ratio = v / 24;
  const double equilibrium = d_star / std::sqrt(1 - std::pow(ratio, vs[2].delta));
  EXPECT_NEAR(vs[1].x - vs[2].x, equilibrium, 1.0);
}

TEST(MobilTest, RightWinsWhenBothSidesPass) {
  HighwayEnv env(config_for("highway-v0"));
  Scene s = ego_only(25, 0);
  s.ego.x = 10;  // far behind, out of the way
  SceneVehicle slow = car(230, 2, 15), blocked = car(200, 2, 24);
  slow.target_speed = 15;
  slow.timer = 0;
  blocked.target_speed = 24;
  blocked.timer = 1.01;  // > 1 s: decides in its first act
  s.others = {slow, blocked};
  env.reset(s);
  std::vector<int> targets;
  env.set_frame_observer([&](const EnvState& st) { targets.push_back(st.vehicles[2].target_lane); });
  env.step(kIdle);
  ASSERT_FALSE(targets.empty());
  EXPECT_EQ(targets.front(), 3);  // both lanes 1 and 3 are free: the right one wins
}

TEST(CollisionTest, RearEndCrashFlaggedOneSubStepEarly) {
  HighwayEnv env(config_for("highway-v0"));
  Scene s;
  s.ego = car(100, 1, 30);
  s.ego.target_speed = 30;
  SceneVehicle slow = car(115, 1, 15);  // bumper gap 10 m, closing at 15 m/s = 1 m per sub-step
  slow.target_speed = 15;
  slow.timer = 0;
  s.others = {slow};
  env.reset(s);
  std::vector<std::pair<double, bool>> gaps;  // (bumper gap, ego crashed) per sub-step
  env.set_frame_observer([&](const EnvState& st) {
    gaps.emplace_back(st.vehicles[1].x - st.vehicles[0].x - Road::kVehicleLength, st.vehicles[0].crashed);
  });
  const StepResult& r = env.step(kIdle);
  EXPECT_TRUE(r.terminated);
  ASSERT_GE(gaps.size(), 10u);
  EXPECT_NEAR(gaps[8].first, 1.0, 1e-9);  // after 9 sub-steps: gap = dv dt, the sweep touches
  EXPECT_FALSE(gaps[8].second);
  EXPECT_TRUE(gaps[9].second);  // crashed in the next sub-step, not when overlapping
  EXPECT_NEAR(gaps[9].first, 0.0, 1e-9);
  EXPECT_TRUE(env.state().vehicles[1].crashed);
}

TEST(CollisionTest, CrashedSpeedDecaysGeometrically) {
  HighwayEnv env(config_for("highway-v0"));
  Scene s;
  s.ego = car(100, 1, 30);
  s.ego.target_speed = 30;
  SceneVehicle slow = car(110, 1, 15);
  slow.target_speed = 15;
  s.others = {slow};
  env.reset(s);
  env.step(kIdle);
  ASSERT_TRUE(env.state().vehicles[0].crashed);
  const double before = env.state().vehicles[0].speed;
  env.step(kIdle);
  EXPECT_NEAR(env.state().vehicles[0].speed, before * std::pow(14.0 / 15, 15), 1e-9);
}

TEST(CollisionTest, FastEnvIgnoresNpcPairs) {
  EnvConfig c = config_for("highway-fast-v0");
  HighwayEnv env(c);
  Scene s = ego_only(25, 0);
  SceneVehicle a = car(200, 2, 30), b = car(206, 2, 10);
  a.target_speed = 30;
  b.target_speed = 10;
  s.others = {a, b};
  env.reset(s);
  env.step(kIdle);
  EXPECT_FALSE(env.state().vehicles[1].crashed);
  EXPECT_FALSE(env.state().vehicles[2].crashed);
  c.npc_collisions = true;
  HighwayEnv checked(c);
  checked.reset(s);
  checked.step(kIdle);
  EXPECT_TRUE(checked.state().vehicles[1].crashed);
}

// Vehicle.predict_trajectory_constant_speed of a plain ego: 11 steps of 0.25 s of
// a copy at acceleration 0 with its steering; a pending impact moves the copy and
// makes it brake; the BicycleVehicle's copy is the same RK4 step as its own.
TEST(RegulationTest, PlainEgoPredictsACopyOfItself) {
  const RoadNetwork road = RoadNetwork::straight_road(4);
  Vehicle ego = make_vehicle(road, {100, 4}, 0, 10);
  ego.is_ego = true;
  make_plain_vehicle(&ego);
  ego.acceleration = 3;  // not held: the prediction runs at acceleration 0
  std::vector<Pose> out;
  predict_plain_vehicle(ego, PlainEgoMotion{}, &out);
  ASSERT_EQ(out.size(), 11u);
  double x = 100;
  for (const Pose& p : out) {
    x += 10 * 1.0 * 0.25;
    EXPECT_EQ(p.position.x, x);
    EXPECT_EQ(p.position.y, 4);
    EXPECT_EQ(p.heading, 0);
  }
  ego.has_impact = true;  // taken by the copy's first step, which then brakes by its speed
  ego.impact_x = 1;
  predict_plain_vehicle(ego, PlainEgoMotion{}, &out);
  EXPECT_EQ(out[0].position.x, 100 + 2.5 + 1);
  EXPECT_EQ(out[1].position.x, 100 + 2.5 + 1 + 2.5);  // moved, then braked to 10 - 10 * 0.25
  EXPECT_EQ(out[2].position.x, 100 + 2.5 + 1 + 2.5 + 7.5 * 0.25);
  ego.has_impact = false;
  ego.steering = 0.2;
  const BicycleState bicycle{0.5, 0.1};
  predict_plain_vehicle(ego, PlainEgoMotion{{}, &bicycle}, &out);
  Vehicle copy = ego;
  copy.acceleration = 0;
  BicycleState state = bicycle;
  bicycle_step(0.25, {}, &copy, &state);
  EXPECT_EQ(out[0].position.x, copy.x);
  EXPECT_EQ(out[0].position.y, copy.y);
  EXPECT_EQ(out[0].heading, copy.heading);
  EXPECT_NE(out[0].heading, 0);
}

TEST(RoadTest, ClosestLaneTiesGoToTheLowerId) {
  const RoadNetwork road = RoadNetwork::straight_road(4);
  auto closest_lane = [&](double y) { return road.closest_lane({100, y}, 0); };
  EXPECT_EQ(closest_lane(2.0), 0);
  EXPECT_EQ(closest_lane(6.0), 1);
  EXPECT_EQ(closest_lane(6.0001), 2);
  EXPECT_EQ(closest_lane(-3), 0);
  EXPECT_EQ(closest_lane(30), 3);
}

// The indexed neighbour search agrees with the plain scan (its oracle).
TEST(NeighbourTest, IndexedSearchMatchesScan) {
  NumpyGenerator g(11);
  const RoadNetwork road = RoadNetwork::straight_road(4);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Vehicle> vs(12);
    for (auto& v : vs) {
      v.x = std::floor(g.uniform(0, 60));  // integers: many exact ties
      v.y = g.choice(4) * 4.0 + (g.random() < 0.3 ? g.uniform(-2, 2) : 0);
      v.lane = road.closest_lane(v.position(), 0);
    }
    RoadOrder order;
    order.locate(road, &vs);
    for (int self = 0; self < 12; ++self) {
      for (int lane = 0; lane < 4; ++lane) {
        const Neighbours want = neighbour_vehicles(road, vs, self, lane);
        const Neighbours got = order.neighbours(road, vs, self, lane);
        ASSERT_EQ(want.front, got.front) << trial << " " << self << " " << lane;
        ASSERT_EQ(want.rear, got.rear) << trial << " " << self << " " << lane;
      }
    }
  }
}

// One RoadOrder kept across moves, as the step keeps it: its x order (the
// collision sweep's) is re-sorted whenever the vehicles overtake, and its
// lane lists still agree with the plain scan, ties and lane changes included.
TEST(NeighbourTest, IndexedSearchFollowsMovingVehicles) {
  NumpyGenerator g(13);
  const RoadNetwork road = RoadNetwork::straight_road(4);
  std::vector<Vehicle> vs(12);
  for (auto& v : vs) {
    v.x = std::floor(g.uniform(0, 60));
    v.y = g.choice(4) * 4.0;
    v.lane = road.closest_lane(v.position(), 0);
  }
  RoadOrder order;
  int reordered = 0;
  for (int move = 0; move < 300; ++move) {
    const std::vector<int> last_order = order.order();
    for (auto& v : vs) {
      v.x += std::floor(g.uniform(0, 3));  // whole metres: overtakes and exact ties
      if (g.random() < 0.1) v.y += g.uniform(-1.5, 1.5);
    }
    order.locate(road, &vs);
    reordered += order.order() != last_order;
    const std::vector<int>& by_x = order.order();
    ASSERT_EQ(by_x.size(), vs.size());
    for (size_t k = 1; k < by_x.size(); ++k) {
      const Vehicle &a = vs[by_x[k - 1]], &b = vs[by_x[k]];
      ASSERT_TRUE(a.x < b.x || (a.x == b.x && by_x[k - 1] < by_x[k])) << move << " " << k;
    }
    for (int self = 0; self < 12; ++self) {
      ASSERT_EQ(vs[self].lane, road.closest_lane(vs[self].position(), 0)) << move << " " << self;
      for (int lane = 0; lane < 4; ++lane) {
        const Neighbours want = neighbour_vehicles(road, vs, self, lane);
        const Neighbours got = order.neighbours(road, vs, self, lane);
        ASSERT_EQ(want.front, got.front) << move << " " << self << " " << lane;
        ASSERT_EQ(want.rear, got.rear) << move << " " << self << " " << lane;
      }
    }
  }
  EXPECT_GT(reordered, 10);  // the overtakes the test is about
  EXPECT_LT(reordered, 300);
}

// A chain of roads a -> b -> c -> d with 2, 3 and 2 lanes, 50, 30 and 50 m
// long: lane 2 of (b, c) continues on lane 0 of (c, d) in the connected search.
RoadNetwork chain_road() {
  RoadNetwork road;
  const char* nodes[] = {"a", "b", "c", "d"};
  const int lanes[] = {2, 3, 2};
  const double starts[] = {0, 50, 80}, lengths[] = {50, 30, 50};
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < lanes[k]; ++i)
      road.add_lane(nodes[k], nodes[k + 1], Lane::straight({starts[k], 4.0 * i}, {starts[k] + lengths[k], 4.0 * i}));
  }
  return road;
}

TEST(NeighbourTest, ConnectedLanesInHighwayEnvsOrder) {
  const RoadNetwork road = chain_road();
  const LaneId b_c_2 = road.lane_id("b", "c", 2);
  const std::vector<RoadNetwork::ConnectedLane>& connected = road.connected_lanes(b_c_2);
  ASSERT_EQ(connected.size(), 2u);
  EXPECT_EQ(connected[0].id, road.lane_id("c", "d", 0));  // (c, d) has no lane 2
  EXPECT_EQ(connected[0].offset, 30);
  EXPECT_EQ(connected[1].id, road.lane_id("a", "b", 0));
  EXPECT_EQ(connected[1].offset, -50);
  EXPECT_TRUE(road.connected_lanes(road.lane_id("a", "b", 1)).size() == 1);  // nothing leads into a
}

// A vehicle more than 5 m into the next road is the front vehicle only with the connected search.
TEST(NeighbourTest, ConnectedSearchSeesPastTheLanesEnd) {
  const RoadNetwork road = chain_road();
  std::vector<Vehicle> vs(2);
  vs[0].x = 40;   // on (a, b, 0)
  vs[1].x = 60;   // 10 m along (b, c, 0)
  for (Vehicle& v : vs) v.lane = road.closest_lane(v.position(), 0);
  RoadOrder order;
  order.locate(road, &vs);
  EXPECT_EQ(neighbour_vehicles(road, vs, 0, vs[0].lane).front, nullptr);
  EXPECT_EQ(neighbour_vehicles(road, vs, 0, vs[0].lane, true).front, &vs[1]);
  EXPECT_EQ(order.connected_neighbours(road, vs, 0, vs[0].lane).front, &vs[1]);
  EXPECT_EQ(order.connected_neighbours(road, vs, 1, vs[1].lane).rear, &vs[0]);
}

// The indexed connected search agrees with the plain scan, on straight
// roads of different lane counts (many exact ties) and on the roundabout.
TEST(NeighbourTest, IndexedConnectedSearchMatchesScan) {
  NumpyGenerator g(12);
  const RoadNetwork chain = chain_road();
  const RoadNetwork ring = roundabout_road();
  for (int trial = 0; trial < 400; ++trial) {
    const RoadNetwork& road = trial % 2 ? ring : chain;
    std::vector<Vehicle> vs(14);
    for (auto& v : vs) {
      if (&road == &chain) {
        v.x = std::floor(g.uniform(-10, 140));
        v.y = g.choice(3) * 4.0 + (g.random() < 0.3 ? g.uniform(-2, 2) : 0);
      } else {
        const LaneId lane = static_cast<LaneId>(g.choice(road.lane_count()));
        const Vec2 p = road.lane(lane).position(g.uniform(-8, road.lane(lane).length() + 8), g.uniform(-1, 1));
        v.x = p.x;
        v.y = p.y;
      }
      v.lane = road.closest_lane(v.position(), 0);
    }
    RoadOrder order;
    order.locate(road, &vs);
    for (int self = 0; self < static_cast<int>(vs.size()); ++self) {
      for (LaneId lane = 0; lane < road.lane_count(); ++lane) {
        const Neighbours want = neighbour_vehicles(road, vs, self, lane, true);
        const Neighbours got = order.connected_neighbours(road, vs, self, lane);
        ASSERT_EQ(want.front, got.front) << trial << " " << self << " " << lane;
        ASSERT_EQ(want.rear, got.rear) << trial << " " << self << " " << lane;
      }
    }
  }
}

}  // namespace
}  // namespace sarad::sim
