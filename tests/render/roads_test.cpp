// The renderer on every road of sim::preset_names(): each draws at several
// steps in its env's own view, a circular lane's markings land where the
// lane's geometry puts them, road objects show, highway-v0's picture is the
// one it was before the road network was drawn, and recorded episodes carry
// their road.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "base/error.h"
#include "base/files.h"
#include "sim/top_down.h"
#include "render/png.h"
#include "render/recording.h"
#include "render/render.h"
#include "render/trajectory.h"
#include "sim/highway_env.h"
#include "sim/scenario.h"
#include "test_util.h"

namespace sarad::render {
namespace {

using sarad::testing::data_path;
using sarad::testing::run_sarad;
using sarad::testing::TempDir;

int count_colour(const sim::Image& image, sim::Colour c) {
  int n = 0;
  for (uint8_t p : image.pixels) n += p == c;
  return n;
}

// `image` holds colour `c` within `radius` pixels of the pixel at p [px].
bool near_colour(const sim::Image& image, double px, double py, sim::Colour c, int radius) {
  const int x0 = static_cast<int>(std::floor(px)), y0 = static_cast<int>(std::floor(py));
  for (int y = y0 - radius; y <= y0 + radius; ++y) {
    for (int x = x0 - radius; x <= x0 + radius; ++x) {
      if (x >= 0 && y >= 0 && x < image.width && y < image.height && image.at(x, y) == c) return true;
    }
  }
  return false;
}

// An episode of IDLE (a ContinuousAction env's: zero values; every agent's
// with MultiAgentAction) from reset(seed=0): at most `steps` policy steps.
Recording idle_episode(const std::string& preset, int steps) {
  sim::HighwayEnv env(sim::make_preset(preset));
  env.reset(0);
  EpisodeRecorder recorder(&env, preset);
  sim::ContinuousValues zero;
  zero.size = sim::continuous_size(env.config().action);
  const bool continuous = env.config().action.type == sim::ActionType::kContinuous;
  const std::vector<int> idle(env.action_agents(), sim::kIdle);
  for (int k = 0; k < steps; ++k) {
    const sim::StepResult& r = env.config().multi_agent_action ? env.step(idle)
                               : continuous                    ? env.step(zero)
                                                               : env.step(sim::kIdle);
    recorder.end_step(StepNote{});
    if (r.terminated || r.truncated) break;
  }
  return recorder.recording();
}

TEST(Roads, EveryPresetDrawsItsRoadAtEveryStepInItsOwnView) {
  for (const std::string& preset : sim::preset_names()) {
    const Recording r = idle_episode(preset, 4);
    const sim::EnvConfig config = sim::make_preset(preset);
    EXPECT_EQ(r.view.width, config.screen_width) << preset;
    EXPECT_EQ(r.view.height, config.screen_height) << preset;
    sim::Image image;
    for (size_t f = 0; f < r.frames.size(); f += 15) {
      render_frame(*r.road, r.frames[f], r.view, &image);
      const std::string where = preset + " frame " + std::to_string(f);
      ASSERT_EQ(image.width, config.screen_width) << where;
      ASSERT_EQ(image.height, config.screen_height) << where;
      const sim::VehiclePose& ego = r.frames[f].ego();  // the camera's: the first ego
      // (a plain Vehicle ego, ContinuousAction's on the racetracks, lane-keeping and parking, in highway-env's
      // default yellow)
      const sim::Colour body = ego.crashed ? sim::kCrashed : ego.plain ? sim::kLinear : sim::kEgo;
      EXPECT_GT(count_colour(image, body), 40) << where << ": the ego is in view";
      EXPECT_GT(count_colour(image, sim::kMarking), 100) << where << ": lane markings";
      // The ego at centering_x of the width, whatever the road.
      const sim::Camera camera = sim::camera_for(*r.road, ego, r.view);
      EXPECT_NEAR((ego.x - camera.origin_x) * r.view.scaling, config.centering_position[0] * r.view.width, 1e-6) << where;
    }
  }
}

// The roundabout seen from its centre: every dash and piece of continuous
// line of the ring is where sim::Lane::position puts the lane's side, and a
// striped side has road between its dashes.
TEST(Roads, CircularLaneMarkingsFollowTheLaneGeometry) {
  const sim::EnvConfig config = sim::make_preset("roundabout-v0");
  const std::shared_ptr<const sim::RoadNetwork> network = sim::make_scenario_rules(config)->road();
  const sim::RoadNetwork& road = *network;
  const sim::ViewOptions view = sim::view_of(config);
  sim::Frame frame;
  frame.vehicles.push_back({0, 0, 0, true, false, false});
  sim::Image image;
  render_frame(road, frame, view, &image);
  const sim::Camera camera = sim::camera_for(road, frame.vehicles.front(), view);
  const auto pixel = [&](sim::Vec2 p) {
    return std::pair{(p.x - camera.origin_x) * camera.scaling, (p.y - camera.origin_y) * camera.scaling};
  };
  int circular = 0, dashes = 0, gaps = 0;
  for (sim::LaneId id = 0; id < road.lane_count(); ++id) {
    const sim::Lane& lane = road.lane(id);
    if (lane.shape() != sim::Lane::Shape::kCircular) continue;
    ++circular;
    for (int side = 0; side < 2; ++side) {
      const sim::LineType type = lane.properties().line_types[side];
      if (type == sim::LineType::kNone) continue;
      const double r = (side - 0.5) * lane.width_at(0);
      const double piece = type == sim::LineType::kStriped ? sim::kStripeLength : sim::kStripeSpacing;
      for (int k = 0; k * sim::kStripeSpacing + piece <= lane.length(); ++k) {
        const double s = k * sim::kStripeSpacing;
        const auto [x, y] = pixel(lane.position(s + piece / 2, r));
        EXPECT_TRUE(near_colour(image, x, y, sim::kMarking, 1)) << "lane " << id << " side " << side << " piece " << k;
        ++dashes;
        if (type != sim::LineType::kStriped || s + sim::kStripeSpacing > lane.length()) continue;
        const auto [gx, gy] = pixel(lane.position(s + (sim::kStripeLength + sim::kStripeSpacing) / 2, r));
        EXPECT_EQ(image.at(static_cast<int>(gx), static_cast<int>(gy)), sim::kRoad) << "lane " << id << " gap " << k;
        ++gaps;
      }
    }
    // Nothing is drawn along the middle of a lane.
    const auto [cx, cy] = pixel(lane.position(lane.length() / 2, 0));
    EXPECT_FALSE(near_colour(image, cx, cy, sim::kMarking, 1)) << "lane " << id;
  }
  EXPECT_EQ(circular, 16) << "the ring's 8 arcs x 2 lanes";
  EXPECT_GT(dashes, 50);
  EXPECT_GT(gaps, 20);
}

TEST(Roads, RoadObjectsAreYellowSquares) {
  const sim::RoadNetwork road = sim::RoadNetwork::straight_road(2);
  sim::Frame frame;
  frame.vehicles.push_back({50, 0, 0, true, false, false});
  frame.vehicles.push_back({70, 4, 0, false, false, true});
  sim::ViewOptions view;
  sim::Image image;
  render_frame(road, frame, view, &image);
  const int side = static_cast<int>(sim::kObstacleSize * view.scaling) - 2;  // inside its one-pixel outline
  EXPECT_NEAR(count_colour(image, sim::kObstacle), side * side, 2 * side + 1);
  frame.vehicles[1].crashed = true;
  render_frame(road, frame, view, &image);
  EXPECT_EQ(count_colour(image, sim::kObstacle), 0);
  EXPECT_GT(count_colour(image, sim::kCrashed), side * side - 2 * side);
}

// Parking's goal is a Landmark: blue as highway-env draws it, not an
// obstacle's yellow.
TEST(Roads, ParkingsGoalLandmarkIsBlue) {
  sim::HighwayEnv env(sim::make_preset("parking-v0"));  // no parked cars: nothing else is blue
  env.reset(3);
  const sim::Frame frame = sim::frame_of(env.state());
  sim::Image image;
  render_frame(env.road(), frame, sim::view_of(env.config()), &image);
  EXPECT_GT(count_colour(image, sim::kOther), 0) << "the goal";
  sim::Frame without_goal = frame;
  for (sim::VehiclePose& v : without_goal.vehicles) v.landmark = false;
  render_frame(env.road(), without_goal, sim::view_of(env.config()), &image);
  EXPECT_EQ(count_colour(image, sim::kOther), 0) << "drawn as an obstacle";
}

// `sarad sim --render` draws highway-v0 exactly as the references (this
// renderer's pictures since it follows pygame's pixel rules for
// GrayscaleObservation: docs/render.md; regenerate them only for a change of
// drawing rule).
TEST(Roads, HighwayV0IsDrawnAsBefore) {
  TempDir dir;
  struct Case {
    const char* reference;
    std::vector<std::string> options;
  };
  const Case cases[] = {{"highway-v0-seed11-f0.png", {"--frame", "0"}},
                        {"highway-v0-seed11-f20.png", {"--frame", "20"}},
                        {"highway-v0-seed11-f45.png", {"--frame", "45"}},
                        {"highway-v0-seed11-f30-s10.png",
                         {"--frame", "30", "--scaling", "10", "--width", "400", "--height", "200"}}};
  for (const Case& c : cases) {
    const std::string png = dir.file(c.reference);
    std::vector<std::string> args = {"sim",   "--env", "highway-v0", "--seed", "11", "--actions", "LANE_LEFT,FASTER,IDLE",
                                     "--out", dir.file("t.jsonl"), "--render", png};
    args.insert(args.end(), c.options.begin(), c.options.end());
    const auto r = run_sarad(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const sim::RgbImage got = read_png(png), want = read_png(data_path(std::string("render/") + c.reference));
    ASSERT_EQ(got.width, want.width) << c.reference;
    ASSERT_EQ(got.height, want.height) << c.reference;
    EXPECT_TRUE(got.rgb == want.rgb) << c.reference;
  }
}

TEST(Roads, RecordedEpisodesRebuildTheirRoad) {
  // highway-env's own merge-v0 recording: the road from its header, the obstacle from its "obj" rows.
  const Recording merge = read_trajectory(data_path("highway-env/scn_merge-v0_seed0.jsonl"));
  ASSERT_NE(merge.road, nullptr);
  EXPECT_EQ(merge.road->lane_count(), 9);
  ASSERT_TRUE(merge.frames[0].vehicles.back().obstacle);
  sim::Image image;
  const Recording passing = read_trajectory(data_path("highway-env/scn_merge-v0_seed5.jsonl"));
  render_frame(*passing.road, passing.frames[9], passing.view, &image);  // the ego 22 m before the obstacle
  EXPECT_EQ(count_colour(image, sim::kObstacle), 9 * 9) << "2 m at 5.5 px/m, inside its outline";
  const Recording roundabout = read_trajectory(data_path("highway-env/scn_roundabout-v0_seed0.jsonl"));
  EXPECT_EQ(roundabout.view.width, 600);
  EXPECT_EQ(roundabout.view.height, 600);
  render_frame(*roundabout.road, roundabout.frames.back(), roundabout.view, &image);
  EXPECT_GT(count_colour(image, sim::kMarking), 500);
  // A road sarad does not have yet is named with the file.
  TempDir scratch;
  const std::string unknown = scratch.file("unknown.jsonl");
  write_file_atomic(unknown, R"({"kind": "header", "env": "racetrack-v9", "config": {}, "veh_fields": []})" "\n");
  try {
    read_trajectory(unknown);
    ADD_FAILURE() << "an unknown env was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown.jsonl:1: unknown env preset 'racetrack-v9'"), std::string::npos) << e.what();
  }
  // sarad's own: the obstacle is the last vehicle row, named by the header's "objects".
  TempDir dir;
  const std::string path = dir.file("merge.jsonl");
  const auto r = run_sarad({"sim", "--env", "merge-v0", "--seed", "0", "--actions", "IDLE,IDLE", "--frames", "--out", path});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Recording read = read_trajectory(path);
  ASSERT_EQ(read.frames.size(), 31u);
  for (const sim::Frame& f : read.frames) {
    EXPECT_TRUE(f.vehicles.back().obstacle);
    EXPECT_FALSE(f.vehicles[f.vehicles.size() - 2].obstacle);
  }
}

TEST(Roads, CliRendersEveryRoadInItsEnvsView) {
  TempDir dir;
  const auto sim = run_sarad({"sim", "--env", "roundabout-v0", "--seed", "0", "--actions", "IDLE,FASTER", "--out",
                              dir.file("t.jsonl"), "--render", dir.file("r.png")});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const sim::RgbImage png = read_png(dir.file("r.png"));
  EXPECT_EQ(png.width, 600);
  EXPECT_EQ(png.height, 600);
  const auto episodes = run_sarad({"sim", "--env", "merge-v0", "--episodes", "1", "--out", dir.file("s.json"), "--render",
                                   dir.file("m.gif"), "--width", "300"});
  ASSERT_EQ(episodes.exit_code, 0) << episodes.err;
  EXPECT_GT(read_file(dir.file("m.gif")).size(), 1000u);
}

// A ContinuousAction trajectory and episode render too, each step labelled with its values.
TEST(Roads, CliRendersContinuousActionEpisodes) {
  TempDir dir;
  const auto sim = run_sarad({"sim", "--env", "racetrack-oval-v0", "--actions", "0.1,0,-0.25", "--out",
                              dir.file("t.jsonl"), "--render", dir.file("r.html")});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string scripted = read_file(dir.file("r.html"));
  EXPECT_NE(scripted.find(R"("action":"[0.1]")"), std::string::npos);
  EXPECT_NE(scripted.find(R"("action":"[-0.25]")"), std::string::npos);
  const auto episodes = run_sarad({"sim", "--env", "racetrack-v0", "--episodes", "2", "--out", dir.file("s.json"),
                                   "--render", dir.file("r.png")});
  ASSERT_EQ(episodes.exit_code, 0) << episodes.err;
  const sim::RgbImage png = read_png(dir.file("r.png"));
  EXPECT_EQ(png.width, 600);
  EXPECT_EQ(png.height, 600);
}

}  // namespace
}  // namespace sarad::render
