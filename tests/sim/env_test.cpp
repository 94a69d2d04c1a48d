// HighwayEnv and VecEnv contracts: determinism, seeding, snapshots,
// observation options, reward variants, episode ends.
#include <gtest/gtest.h>

#include <cstring>
#include <new>
#include <random>
#include <sstream>

#include "base/binary_io.h"
#include "base/error.h"
#include "sim/highway_env.h"
#include "sim/state_io.h"
#include "sim/traffic.h"
#include "sim/vec_env.h"

namespace sarad::sim {
namespace {

EnvConfig sarad_config() { return make_preset("sarad"); }

// A road with only the ego, at x = 100 m.
Scene lone_ego(int lane, double speed) {
  Scene s;
  s.ego.x = 100;
  s.ego.lane = lane;
  s.ego.speed = speed;
  return s;
}

struct Trace {
  std::vector<float> observations;
  std::vector<double> rewards;
  bool operator==(const Trace&) const = default;
};

Trace run(HighwayEnv* env, int steps, uint64_t action_seed) {
  std::mt19937 rng(action_seed);
  Trace t;
  for (int k = 0; k < steps; ++k) {
    const StepResult& r = env->step(static_cast<int>(rng() % kNumActions));
    t.observations.insert(t.observations.end(), r.observation->begin(), r.observation->end());
    t.rewards.push_back(r.reward);
    if (r.terminated || r.truncated) break;
  }
  return t;
}

TEST(WorldTest, SameSeedSameTrajectory) {
  HighwayEnv a(sarad_config()), b(sarad_config());
  a.reset(7);
  b.reset(7);
  EXPECT_EQ(run(&a, 40, 1), run(&b, 40, 1));
}

TEST(WorldTest, OtherSeedOtherTraffic) {
  HighwayEnv a(sarad_config()), b(sarad_config());
  EXPECT_NE(a.reset(7), b.reset(8));
}

TEST(WorldTest, SeedlessResetContinuesTheGenerator) {
  HighwayEnv a(sarad_config()), b(sarad_config());
  const Observation first = a.reset(3);
  const Observation second = a.reset();
  EXPECT_NE(first, second);
  b.reset(3);
  EXPECT_EQ(b.reset(), second);
}

TEST(WorldTest, ScenesStartWithEveryOtherCarAheadOfTheEgo) {
  EnvConfig c = make_preset("highway-v0");
  HighwayEnv env(c);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    env.reset(seed);
    const auto& vs = env.state().vehicles;
    ASSERT_EQ(vs.size(), 51u);
    for (size_t k = 1; k < vs.size(); ++k) EXPECT_GT(vs[k].x, vs[k - 1].x);
    EXPECT_GE(vs[0].x, 175.0);
    EXPECT_LE(vs[0].x, 184.0);
  }
}

TEST(SnapshotTest, RestoredEnvContinuesExactly) {
  HighwayEnv env(sarad_config());
  env.reset(11);
  for (int k = 0; k < 3; ++k) env.step(kIdle);
  const EnvState snapshot = env.snapshot();
  const Trace original = run(&env, 20, 5);
  env.restore(snapshot);
  EXPECT_EQ(run(&env, 20, 5), original);
  HighwayEnv other(sarad_config());  // another instance, same config
  other.restore(snapshot);
  EXPECT_EQ(run(&other, 20, 5), original);
  // the generator is part of the snapshot too
  env.restore(snapshot);
  other.restore(snapshot);
  EXPECT_EQ(env.reset(), other.reset());
}

// Equal states are equal bytes, whatever a vehicle's padding holds (datasets
// and checkpoints are byte-reproducible), and read back as the same state.
TEST(SnapshotTest, EqualStatesWriteEqualBytes) {
  HighwayEnv env(sarad_config());
  env.reset(11);
  env.step(kFaster);
  const EnvState& state = env.state();
  const auto bytes_with_padding = [&](unsigned char fill) {
    EnvState copy = state;
    for (Vehicle& v : copy.vehicles) {
      alignas(Vehicle) unsigned char raw[sizeof(Vehicle)];
      std::memset(raw, fill, sizeof raw);
      Vehicle& dirty = *new (raw) Vehicle;  // the padding left at `fill`, then every field set one by one
      dirty.x = v.x, dirty.y = v.y, dirty.heading = v.heading, dirty.speed = v.speed;
      dirty.cos_heading = v.cos_heading, dirty.sin_heading = v.sin_heading;
      dirty.steering = v.steering, dirty.acceleration = v.acceleration;
      dirty.lane = v.lane, dirty.target_lane = v.target_lane, dirty.target_speed = v.target_speed;
      dirty.speed_index = v.speed_index, dirty.crashed = v.crashed, dirty.check_collisions = v.check_collisions;
      dirty.has_impact = v.has_impact, dirty.impact_x = v.impact_x, dirty.impact_y = v.impact_y;
      dirty.delta = v.delta, dirty.timer = v.timer, dirty.is_ego = v.is_ego;
      std::memcpy(static_cast<void*>(&v), raw, sizeof raw);
    }
    std::ostringstream out;
    write_state(out, copy);
    return out.str();
  };
  const std::string zeros = bytes_with_padding(0x00);
  EXPECT_EQ(zeros, bytes_with_padding(0xff));
  std::istringstream in(zeros);
  const EnvState back = read_state(in);
  HighwayEnv restored(sarad_config());
  restored.restore(back);
  env.step(kIdle);
  restored.step(kIdle);
  EXPECT_EQ(restored.observation(), env.observation());
  EXPECT_EQ(restored.state().vehicles.size(), state.vehicles.size());
}

// locate remembers where it found each road object and replays that while
// the object's pose holds: an env that has stepped (its obstacle's answer
// remembered) finds the obstacle anew where a restored state moved it, and
// goes on exactly as a fresh env restored from that state.
TEST(SnapshotTest, AnObjectMovedByARestoreIsLocatedWhereItIsNow) {
  HighwayEnv stepped(make_preset("merge-v0"));
  stepped.reset(3);
  for (int k = 0; k < 3; ++k) stepped.step(kIdle);
  EnvState moved = stepped.state();
  Vehicle& obstacle = moved.vehicles.back();
  ASSERT_TRUE(obstacle.is_obstacle);
  const LaneId before = obstacle.lane;
  const Lane& first = stepped.road().lane(0);
  const Vec2 p = first.position(first.length() / 2, 0);
  ASSERT_NE(stepped.road().closest_lane(p, obstacle.heading), before);
  obstacle.x = p.x;
  obstacle.y = p.y;  // its lane left as it was: the restore finds the closest
  stepped.restore(moved);
  EXPECT_EQ(stepped.state().vehicles.back().lane, stepped.road().closest_lane(p, obstacle.heading));
  HighwayEnv fresh(make_preset("merge-v0"));
  fresh.restore(moved);
  for (int k = 0; k < 15; ++k) {
    const double reward = stepped.step(kFaster).reward;
    EXPECT_EQ(reward, fresh.step(kFaster).reward) << "step " << k;
  }
  std::ostringstream a, b;
  write_state(a, stepped.state());
  write_state(b, fresh.state());
  EXPECT_EQ(a.str(), b.str());
}

// A vehicle's route is part of the state: written, read back and checked
// against the road (a step off the network is corrupt data).
TEST(SnapshotTest, RoutesRoundTripAndAreChecked) {
  HighwayEnv env(sarad_config());
  env.reset(3);
  EnvState state = env.state();
  const RoadNetwork& road = env.road();
  state.vehicles[1].route = {road.index(state.vehicles[1].lane), {road.index(0).to, road.index(0).to, LaneIndex::kAnyLane}};
  std::ostringstream out;
  write_state(out, state);
  std::istringstream in(out.str());
  const EnvState back = read_state(in);
  EXPECT_EQ(back.vehicles[1].route, state.vehicles[1].route);
  EXPECT_TRUE(back.vehicles[0].route.empty());
  // highway has no road 1 -> 1
  try {
    check_state(back, env.config(), road);
    FAIL() << "a route off the network was accepted";
  } catch (const CorruptData& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle 1 route step 1"), std::string::npos) << e.what();
  }
  state.vehicles[1].route.pop_back();
  EXPECT_NO_THROW(check_state(state, env.config(), road));
}

// State v8: each vehicle's driver class and a LinearVehicle's drawn
// parameters come back; a class without its parameters is refused.
TEST(SnapshotTest, DriverClassesAndLinearParametersRoundTripAndAreChecked) {
  EnvConfig config = make_preset("roundabout-v0");
  apply_config_json(&config, R"({"other_vehicles_type": "highway_env.vehicle.behavior.LinearVehicle"})", "test");
  HighwayEnv env(config);
  env.reset(4);
  const EnvState& state = env.state();
  ASSERT_GE(state.vehicles.size(), 2u);
  EXPECT_EQ(state.vehicles[0].driver, DriverClass::kIdm);
  EXPECT_EQ(state.vehicles[0].linear, nullptr);
  std::ostringstream out;
  write_state(out, state);
  std::istringstream in(out.str());
  const EnvState back = read_state(in);
  for (size_t k = 1; k < state.vehicles.size(); ++k) {
    EXPECT_EQ(back.vehicles[k].driver, DriverClass::kLinear);
    ASSERT_NE(back.vehicles[k].linear, nullptr);
    EXPECT_EQ(*back.vehicles[k].linear, *state.vehicles[k].linear);  // drawn: not the class's defaults
    EXPECT_NE(*back.vehicles[k].linear, *default_linear_parameters(DriverClass::kLinear));
  }
  EnvState broken = back;
  broken.vehicles[1].linear = nullptr;
  try {
    check_state(broken, env.config(), env.road());
    FAIL() << "a LinearVehicle without parameters was accepted";
  } catch (const CorruptData& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle 1 highway_env.vehicle.behavior.LinearVehicle lacks linear parameters"),
              std::string::npos)
        << e.what();
  }
}

// Collisions bound a vehicle by 5 x 2 m and an object by its own size, which
// only parking's walls change: a state with any other size is refused.
TEST(SnapshotTest, SizesOtherThanTheEnginesAreRefused) {
  auto refusal = [](const EnvState& state, const HighwayEnv& env) -> std::string {
    try {
      check_state(state, env.config(), env.road());
    } catch (const CorruptData& e) {
      return e.what();
    }
    return "";
  };
  HighwayEnv merge(make_preset("merge-v0"));
  merge.reset(3);
  ASSERT_TRUE(merge.state().vehicles.back().is_obstacle);
  EXPECT_EQ(refusal(merge.state(), merge), "");
  EnvState long_car = merge.state();
  long_car.vehicles[1].length = 10;
  EXPECT_EQ(refusal(long_car, merge), "env state: vehicle 1 is 10 x 2 m, not a vehicle's 5 x 2 m");
  EnvState wide_obstacle = merge.state();
  wide_obstacle.vehicles.back().width = 3;
  EXPECT_EQ(refusal(wide_obstacle, merge),
            "env state: vehicle " + std::to_string(wide_obstacle.vehicles.size() - 1) +
                " is 2 x 3 m, not a road object's 2 x 2 m");
  HighwayEnv parking(make_preset("parking-v0"));
  parking.reset(3);
  EnvState longer_walls = parking.state();
  int walls = 0;
  for (Vehicle& v : longer_walls.vehicles) {
    if (v.is_obstacle && !v.is_landmark) {
      v.length += 10;
      ++walls;
    }
  }
  EXPECT_EQ(walls, 4);
  EXPECT_EQ(refusal(longer_walls, parking), "");  // parking's walls have their sizes
  EnvState big_goal = parking.state();
  for (Vehicle& v : big_goal.vehicles) {
    if (v.is_landmark) v.length = 4;
  }
  EXPECT_NE(refusal(big_goal, parking).find("is 4 x 2 m, not a road object's 2 x 2 m"), std::string::npos);
}

TEST(SceneTest, ScenesRoundTripThroughJson) {
  HighwayEnv env(sarad_config());
  env.reset(4);
  env.step(kLaneLeft);
  const Scene scene = parse_scene(scene_to_json(env.state()), "dump");
  HighwayEnv copy(sarad_config());
  copy.reset(scene);
  ASSERT_EQ(copy.state().vehicles.size(), env.state().vehicles.size());
  for (size_t k = 0; k < scene.others.size() + 1; ++k) {
    const Vehicle &a = env.state().vehicles[k], &b = copy.state().vehicles[k];
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.heading, b.heading);
    EXPECT_EQ(a.speed, b.speed);
    EXPECT_EQ(a.target_lane, b.target_lane);
    EXPECT_EQ(a.timer, b.timer);
    EXPECT_EQ(a.delta, b.delta);
  }
}

TEST(SceneTest, OffRoadVehicleIsRejected) {
  HighwayEnv env(sarad_config());
  Scene s;
  s.ego.x = 100;
  s.ego.y = 40;  // 28 m right of the rightmost lane
  s.ego.speed = 25;
  EXPECT_THROW(env.reset(s), InputError);
}

TEST(ObservationTest, SaradRowsAreNormalisedRelativeKinematics) {
  HighwayEnv env(sarad_config());
  const Observation& obs = env.reset(0);
  ASSERT_EQ(obs.size(), 40u);
  const auto& vs = env.state().vehicles;
  EXPECT_FLOAT_EQ(obs[1], static_cast<float>(vs[0].y / 16));
  EXPECT_FLOAT_EQ(obs[2], static_cast<float>(25.0 / 80));
  // row 1 is the nearest car ahead by |dx|
  double nearest = 1e9;
  for (size_t k = 1; k < vs.size(); ++k) nearest = std::min(nearest, std::fabs(vs[k].x - vs[0].x));
  EXPECT_FLOAT_EQ(obs[4], static_cast<float>(nearest / 200));
  for (float v : obs) {
    EXPECT_GE(v, -1.0f);
    EXPECT_LE(v, 1.0f);
  }
}

TEST(ObservationTest, OptionsChangeTheRows) {
  EnvConfig c = sarad_config();
  c.observation.features = {Feature::kPresence, Feature::kX, Feature::kY, Feature::kVx, Feature::kVy};
  c.observation.normalize = false;
  c.observation.see_behind = true;
  Scene s;
  s.ego.x = 100;
  s.ego.lane = 1;
  s.ego.speed = 25;
  SceneVehicle behind, ahead;
  behind.x = 60;
  behind.lane = 2;
  behind.speed = 22;
  ahead.x = 130;
  ahead.lane = 0;
  ahead.speed = 23;
  s.others = {behind, ahead};
  HighwayEnv env(c);
  const Observation& obs = env.reset(s);
  // rows: ego (absolute), ahead (|dx| 30), behind (|dx| 40), then empty rows
  EXPECT_EQ(obs[0], 1.0f);
  EXPECT_EQ(obs[1], 100.0f);
  EXPECT_EQ(obs[6], 30.0f);
  EXPECT_EQ(obs[7], -4.0f);
  EXPECT_EQ(obs[8], -2.0f);
  EXPECT_EQ(obs[11], -40.0f);
  EXPECT_EQ(obs[15], 0.0f);  // presence of the first empty row
  c.observation.see_behind = false;
  c.observation.absolute = true;
  HighwayEnv forward_only(c);
  const Observation& fwd = forward_only.reset(s);
  EXPECT_EQ(fwd[6], 130.0f);  // absolute x
  EXPECT_EQ(fwd[10], 0.0f);   // the car 40 m behind is not seen
}

TEST(RewardTest, NormalisedAndRawVariants) {
  EnvConfig c = sarad_config();
  const Scene s = lone_ego(3, 25);
  HighwayEnv env(c);
  env.reset(s);
  const StepResult& r = env.step(kIdle);
  EXPECT_EQ(r.rewards.right_lane, 1.0);
  EXPECT_NEAR(r.rewards.high_speed, 0.5, 1e-12);
  EXPECT_NEAR(r.reward, (1 + 0.4 * 0.5 + 0.1) / 1.5, 1e-12);
  c.normalize_reward = false;
  HighwayEnv raw(c);
  raw.reset(s);
  EXPECT_NEAR(raw.step(kIdle).reward, 0.4 * 0.5 + 0.1, 1e-12);
}

TEST(EpisodeTest, TruncatedAtDuration) {
  EnvConfig c = sarad_config();
  c.duration = 3;
  HighwayEnv env(c);
  env.reset(lone_ego(0, 25));
  EXPECT_FALSE(env.step(kIdle).truncated);
  EXPECT_FALSE(env.step(kIdle).truncated);
  const StepResult& last = env.step(kIdle);
  EXPECT_TRUE(last.truncated);
  EXPECT_FALSE(last.terminated);
}

TEST(EpisodeTest, AvailableActionsFollowLaneAndSpeed) {
  HighwayEnv env(sarad_config());
  env.reset(lone_ego(0, 30));
  const AvailableActions a = env.available_actions();
  EXPECT_EQ(std::vector<int>(a.begin(), a.end()), (std::vector<int>{kIdle, kLaneRight, kSlower}));
}

// MultiAgentAction and MultiAgentObservation (intersection-multi-agent-v0): each agent observed from
// its own ego, one action per ego; a wrong count or id is refused with nothing stepped.
TEST(MultiAgentTest, EachEgoObservesItselfFirstAndBadActionTuplesStepNothing) {
  EnvConfig config = make_preset("intersection-multi-agent-v0");
  apply_config_json(&config, R"({"controlled_vehicles": 3})", "test");
  HighwayEnv env(config);
  env.reset(4);
  ASSERT_EQ(env.observation_agents(), 3);
  ASSERT_EQ(env.action_agents(), 3);
  const size_t block = static_cast<size_t>(env.observation_rows()) * env.observation_columns();
  ASSERT_EQ(env.observation().size(), 3 * block);
  for (int agent = 0; agent < 3; ++agent) {
    const Vehicle& ego = env.state().vehicles[env.state().ego_index(agent)];
    // row 0 of the agent's block: presence 1, x / 100, y / 100 (absolute)
    EXPECT_FLOAT_EQ(env.observation()[agent * block + 1], static_cast<float>(ego.x / 100)) << agent;
    EXPECT_FLOAT_EQ(env.observation()[agent * block + 2], static_cast<float>(ego.y / 100)) << agent;
  }
  const EnvState before = env.snapshot();
  EXPECT_THROW(env.step(std::vector<int>{1, 1}), InputError);
  EXPECT_THROW(env.step(std::vector<int>{1, 1, 3}), InputError);
  EXPECT_THROW(env.step(1), InputError);
  EXPECT_EQ(env.state().time, before.time);
  EXPECT_TRUE(env.state().rng.state().state == before.rng.state().state);
  EXPECT_EQ(env.state().vehicles.size(), before.vehicles.size());
  EXPECT_EQ(env.state().vehicles[0].x, before.vehicles[0].x);
  const StepResult& r = env.step(std::vector<int>{2, 0, 1});
  EXPECT_EQ(r.agents_rewards.size(), 3u);
  EXPECT_EQ(env.state().vehicles[env.state().ego_index(0)].target_speed, 9);  // FASTER holds the top speed
  EXPECT_EQ(env.state().vehicles[env.state().ego_index(1)].speed_index, 1);   // SLOWER from index 2
  HighwayEnv single(make_preset("intersection-v0"));
  single.reset(0);
  EXPECT_THROW(single.step(std::vector<int>{1}), InputError);
}

// A multi-agent env in a VecEnv: env i steps as a HighwayEnv of seed + i fed the same ids per agent,
// through its episode's end and the reset after it.
TEST(VecEnvTest, StepsMultiAgentEnvsWithOneIdPerAgent) {
  EnvConfig config = make_preset("intersection-multi-agent-v0");
  apply_config_json(&config, R"({"controlled_vehicles": 3})", "test");
  VecEnv vec(config, 2, 20, 2);
  ASSERT_EQ(vec.action_agents(), 3);
  HighwayEnv single(config);
  const Observation& first = single.reset(21);
  ASSERT_EQ(vec.observation_size(), static_cast<int>(first.size()));
  ASSERT_EQ(first.size(), 3u * single.observation_rows() * single.observation_columns());
  const std::vector<float> reset = vec.reset();
  EXPECT_TRUE(std::equal(first.begin(), first.end(), reset.begin() + vec.observation_size()));
  std::mt19937 rng(5);
  int ends = 0;
  for (int t = 0; t < 40; ++t) {
    std::vector<int> actions(6);
    for (int& a : actions) a = static_cast<int>(rng() % 3);
    const VecStep& r = vec.step(actions);
    const StepResult& want = single.step(std::vector<int>(actions.begin() + 3, actions.end()));
    ASSERT_EQ(r.reward[1], want.reward) << t;
    ASSERT_EQ(r.terminated[1], want.terminated) << t;
    const float* got = r.next_observation(1, vec.observation_size());
    ASSERT_TRUE(std::equal(want.observation->begin(), want.observation->end(), got)) << t;
    if (want.terminated || want.truncated) {
      ++ends;
      single.reset();  // the VecEnv's same-step reset continues the env's generator
    }
  }
  EXPECT_GT(ends, 0);
  EXPECT_THROW(vec.step(std::vector<int>(5, 1)), std::invalid_argument);  // not a whole env's ids
  EXPECT_THROW(vec.step(std::vector<int>(9, 1)), std::invalid_argument);  // more than two envs'
}

TEST(VecEnvTest, EnvIIsSeededWithSeedPlusI) {
  VecEnv vec(sarad_config(), 3, 100, 2);
  const std::vector<float>& obs = vec.reset();
  HighwayEnv single(sarad_config());
  const Observation& want = single.reset(102);
  EXPECT_TRUE(std::equal(want.begin(), want.end(), obs.begin() + 2 * 40));
}

TEST(VecEnvTest, ResultsDoNotDependOnThreads) {
  VecEnv one(sarad_config(), 4, 9, 1), two(sarad_config(), 4, 9, 2);
  one.reset();
  two.reset();
  std::mt19937 rng(3);
  int finished = 0;
  for (int t = 0; t < 60; ++t) {
    std::vector<int> actions(4);
    for (int& a : actions) a = static_cast<int>(rng() % kNumActions);
    const VecStep& a = one.step(actions);
    const VecStep& b = two.step(actions);
    ASSERT_EQ(a.observation, b.observation);
    ASSERT_EQ(a.reward, b.reward);
    for (int i = 0; i < 4; ++i) finished += a.terminated[i] || a.truncated[i];
  }
  EXPECT_GT(finished, 0);  // episodes ended and were reset along the way
}

TEST(VecEnvTest, NextStepAutoresetResetsAtTheFollowingStepIgnoringItsAction) {
  EnvConfig config = sarad_config();
  config.duration = 3;  // every episode ends after 3 policy steps
  VecEnv vec(config, 2, 5, 2, Autoreset::kNextStep);
  vec.reset();
  HighwayEnv single(config);
  single.reset(5);
  for (int t = 0; t < 8; ++t) {
    const bool resets = t % 4 == 3;  // steps 0-2 play the episode, step 3 resets
    const VecStep& r = vec.step({kFaster, kFaster});
    const Observation& want = resets ? single.reset() : single.step(kFaster).observation[0];
    ASSERT_TRUE(std::equal(want.begin(), want.end(), r.observation.begin())) << "step " << t;
    EXPECT_EQ(r.truncated[0], t % 4 == 2) << "step " << t;
    if (resets) {
      EXPECT_EQ(r.reward[0], 0) << "step " << t;
    }
  }
}

TEST(VecEnvTest, AnUnseededResetContinuesEachEnvsGenerator) {
  VecEnv vec(sarad_config(), 2, 11, 1);
  vec.reset();
  const std::vector<float> first = vec.last().observation;
  const std::vector<float> second = vec.reset_unseeded();
  HighwayEnv single(sarad_config());
  single.reset(12);
  const Observation& want = single.reset();
  EXPECT_NE(first, second);
  EXPECT_TRUE(std::equal(want.begin(), want.end(), second.begin() + 40));
}

}  // namespace
}  // namespace sarad::sim
