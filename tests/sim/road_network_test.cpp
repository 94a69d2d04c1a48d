// Lanes and the road network against values computed by highway-env 1.12.1
// itself (tests/data/highway-env/lane_geometry.json, written by
// tools/lane_geometry_vectors.py): the roads of highway, merge, roundabout,
// intersection, u-turn and exit, every lane type, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "sim/exit.h"
#include "sim/intersection.h"
#include "sim/merge.h"
#include "sim/recording.h"
#include "sim/road_network.h"
#include "sim/two_way.h"
#include "sim/u_turn.h"
#include "sim/roundabout.h"
#include "test_util.h"

namespace sarad::sim {
namespace {

using json = nlohmann::ordered_json;  // the network's graph order is its key order

Vec2 vec(const json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

// A lane from RoadNetwork.to_config()'s {"class_path", "config"}.
Lane lane_from_config(const json& lane) {
  const std::string kind = lane["class_path"];
  const json& c = lane["config"];
  LaneProperties p;
  p.width = c["width"];
  if (!c["line_types"].is_null()) {
    p.line_types = {static_cast<LineType>(c["line_types"][0].get<int>()),
                    static_cast<LineType>(c["line_types"][1].get<int>())};
  }
  p.forbidden = c["forbidden"];
  p.speed_limit = c["speed_limit"];
  p.priority = c["priority"];
  if (kind == "highway_env.road.lane.StraightLane") return Lane::straight(vec(c["start"]), vec(c["end"]), p);
  if (kind == "highway_env.road.lane.SineLane")
    return Lane::sine(vec(c["start"]), vec(c["end"]), c["amplitude"], c["pulsation"], c["phase"], p);
  if (kind == "highway_env.road.lane.CircularLane")
    return Lane::circular(vec(c["center"]), c["radius"], c["start_phase"], c["end_phase"], c["clockwise"], p);
  ADD_FAILURE() << "unknown lane class " << kind;
  return Lane::straight({0, 0}, {1, 0});
}

RoadNetwork network_from_config(const json& graph) {
  RoadNetwork network;
  for (const auto& [from, roads] : graph.items()) {
    for (const auto& [to, lanes] : roads.items()) {
      for (const json& lane : lanes) network.add_lane(from, to, lane_from_config(lane));
    }
  }
  return network;
}

using recording::lane_of;

class RoadNetworkTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    vectors_ = new json(json::parse(testing::read_text(testing::data_path("highway-env/lane_geometry.json"))));
  }
  static void TearDownTestSuite() { delete vectors_; }
  static const json& roads() { return (*vectors_)["roads"]; }

 private:
  static json* vectors_;
};
json* RoadNetworkTest::vectors_ = nullptr;

TEST_F(RoadNetworkTest, LanesMatchHighwayEnvBitForBit) {
  for (const json& road : roads()) {
    const RoadNetwork network = network_from_config(road["network"]);
    ASSERT_EQ(network.lane_count(), static_cast<int>(road["lanes"].size())) << road["env"];
    for (size_t k = 0; k < road["lanes"].size(); ++k) {
      const json& want = road["lanes"][k];
      const LaneId id = lane_of(network, want["index"]);
      ASSERT_EQ(id, static_cast<LaneId>(k)) << road["env"] << " " << want["index"] << ": graph order";
      const Lane& lane = network.lane(id);
      const std::string where = road["env"].get<std::string>() + " " + want["index"].dump();
      EXPECT_EQ(lane.length(), want["length"].get<double>()) << where;
      EXPECT_EQ(lane.speed_limit(), want["speed_limit"].get<double>()) << where;
      EXPECT_EQ(lane.forbidden(), want["forbidden"].get<bool>()) << where;
      for (const json& q : want["queries"]) {
        const Vec2 p = vec(q["p"]);
        const double heading = q["heading"];
        const LaneCoordinates c = lane.local_coordinates(p);
        const std::string at = where + " at " + q["p"].dump();
        EXPECT_EQ(c.s, q["s"].get<double>()) << at;
        EXPECT_EQ(c.r, q["r"].get<double>()) << at;
        const Vec2 position = lane.position(q["qs"], q["qr"]);
        EXPECT_EQ(position.x, q["position"][0].get<double>()) << at;
        EXPECT_EQ(position.y, q["position"][1].get<double>()) << at;
        EXPECT_EQ(lane.heading_at(q["qs"]), q["heading_at"].get<double>()) << at;
        EXPECT_EQ(lane.width_at(q["qs"]), q["width_at"].get<double>()) << at;
        EXPECT_EQ(lane.on_lane(p), q["on_lane"].get<bool>()) << at;
        EXPECT_EQ(lane.on_lane(p, 1), q["on_lane_margin1"].get<bool>()) << at;
        EXPECT_EQ(lane.is_reachable_from(p), q["reachable"].get<bool>()) << at;
        EXPECT_EQ(lane.after_end(p), q["after_end"].get<bool>()) << at;
        EXPECT_EQ(lane.distance(p), q["distance"].get<double>()) << at;
        EXPECT_EQ(lane.distance_with_heading(p, heading), q["distance_with_heading"].get<double>()) << at;
      }
    }
  }
}

TEST_F(RoadNetworkTest, ClosestLaneBreaksTiesInGraphOrder) {
  for (const json& road : roads()) {
    const RoadNetwork network = network_from_config(road["network"]);
    for (const json& q : road["closest"]) {
      const LaneId got = network.closest_lane(vec(q["p"]), q["heading"]);
      EXPECT_EQ(got, lane_of(network, q["lane"])) << road["env"] << " at " << q["p"] << " heading " << q["heading"];
    }
  }
}

TEST_F(RoadNetworkTest, SideAndNextLanes) {
  for (const json& road : roads()) {
    const RoadNetwork network = network_from_config(road["network"]);
    for (const json& want : road["lanes"]) {
      const LaneId id = lane_of(network, want["index"]);
      const RoadNetwork::SideLanes sides = network.side_lanes(id);
      ASSERT_EQ(sides.count, static_cast<int>(want["side_lanes"].size())) << want["index"];
      for (int k = 0; k < sides.count; ++k) EXPECT_EQ(sides.ids[k], lane_of(network, want["side_lanes"][k]));
      for (const json& q : want["next_lane"]) {
        EXPECT_EQ(network.next_lane(id, vec(q["p"])), lane_of(network, q["lane"]))
            << road["env"] << " " << want["index"] << " at " << q["p"];
      }
    }
  }
}

// plan_route_to against every route highway-env planned at reset in the
// recordings of roundabout, intersection and u-turn: each vehicle's route
// whose first step still carries its lane id (none consumed yet) is
// plan_route(that lane, the route's last node).
TEST(RouteTest, PlansTheRoutesHighwayEnvPlanned) {
  int planned = 0;
  for (const char* id : {"roundabout-v0", "roundabout-generic-v0", "intersection-v0",
                         "intersection-multi-agent-v0", "u-turn-v0"}) {
    std::istringstream lines(
        testing::read_text(testing::data_path(std::string("highway-env/scn_") + id + "_seed0.jsonl")));
    std::string line;
    std::getline(lines, line);
    const json header = json::parse(line);
    std::getline(lines, line);
    const json reset = json::parse(line);
    const RoadNetwork network = network_from_config(header["network"]);
    const auto& fields = header["veh_fields"];
    const size_t route_field = std::find(fields.begin(), fields.end(), "route") - fields.begin();
    for (const json& row : reset["veh"]) {
      const json& steps = row[route_field];
      if (steps.is_null() || steps[0][2].is_null()) continue;
      const Route want = recording::route_of(network, steps);
      const Route got = network.plan_route(lane_of(network, steps[0]), steps.back()[1].get<std::string>());
      EXPECT_EQ(got, want) << id << ": " << steps;
      ++planned;
    }
  }
  EXPECT_GE(planned, 20);
}

TEST(RouteTest, ShortestPathIsTheFirstInSortedOrder) {
  // two paths of two roads from a to d: via b and via c, added c first
  RoadNetwork network;
  network.add_lane("a", "c", Lane::straight({0, 4}, {10, 4}));
  network.add_lane("a", "b", Lane::straight({0, 0}, {10, 0}));
  network.add_lane("b", "d", Lane::straight({10, 0}, {20, 0}));
  network.add_lane("c", "d", Lane::straight({10, 4}, {20, 0}));
  network.add_lane("d", "a", Lane::straight({20, 0}, {0, 0}));
  const int a = network.node("a"), b = network.node("b"), d = network.node("d");
  EXPECT_EQ(network.shortest_path(a, d), (std::vector<int>{a, b, d}));
  // the start is on the path, so no path leads back to it; nor to an unknown node
  EXPECT_EQ(network.shortest_path(a, a), std::vector<int>{});
  const LaneId da = network.lane_id("d", "a", 0);
  EXPECT_EQ(network.plan_route(da, "a"), (Route{network.index(da)}));
  EXPECT_EQ(network.plan_route(da, "nowhere"), (Route{network.index(da)}));
  EXPECT_EQ(network.plan_route(da, "d"),
            (Route{network.index(da), {a, b, LaneIndex::kAnyLane}, {b, d, LaneIndex::kAnyLane}}));
}

// next_lane on roundabout-v0's road with a route: the route's road wins over
// the closer one, its first step is dropped as the vehicle leaves it, and a
// route that does not continue at the lane's end is ignored.
TEST_F(RoadNetworkTest, NextLaneFollowsTheRoute) {
  const json* roundabout = nullptr;
  for (const json& road : roads()) {
    if (road["env"] == "roundabout-v0") roundabout = &road;
  }
  ASSERT_NE(roundabout, nullptr);
  const RoadNetwork network = network_from_config((*roundabout)["network"]);
  const LaneId ser_ses = network.lane_id("ser", "ses", 0);
  Route route = network.plan_route(ser_ses, "nxs");
  ASSERT_EQ(route.size(), 6u);  // ser-ses, ses-se, se-ex, ex-ee, ee-nx, nx-nxs
  const LaneId ses_se = network.next_lane(ser_ses, network.lane(ser_ses).position(126, 0), &route);
  EXPECT_EQ(ses_se, network.lane_id("ses", "se", 0));
  ASSERT_EQ(route.size(), 5u);
  EXPECT_EQ(route.front(), (LaneIndex{network.node("ses"), network.node("se"), LaneIndex::kAnyLane}));
  // the ring's outer lane (se, ex, 1): without a route the ring continues
  // (ex, ee, 1); routed to the exit, the one-lane sine (ex, exs, 0)
  const LaneId se_ex = network.lane_id("se", "ex", 1);
  const Vec2 end = network.lane(se_ex).position(network.lane(se_ex).length() - 1, 0);
  EXPECT_EQ(network.next_lane(se_ex, end), network.lane_id("ex", "ee", 1));
  Route to_exit = {network.index(se_ex), {network.node("ex"), network.node("exs"), LaneIndex::kAnyLane}};
  EXPECT_EQ(network.next_lane(se_ex, end, &to_exit), network.lane_id("ex", "exs", 0));
  EXPECT_EQ(to_exit.size(), 1u);
  // a route step with an id on a road of as many lanes keeps that id
  Route inner = {{network.node("ex"), network.node("ee"), 0}};
  EXPECT_EQ(network.next_lane(se_ex, end, &inner), network.lane_id("ex", "ee", 0));
  // a route elsewhere: ignored (and kept)
  Route elsewhere = {{network.node("nx"), network.node("nxs"), LaneIndex::kAnyLane}};
  EXPECT_EQ(network.next_lane(se_ex, end, &elsewhere), network.lane_id("ex", "ee", 1));
  EXPECT_EQ(elsewhere.size(), 1u);
  // at a dead end the vehicle keeps its lane, route or not
  const LaneId exs_exr = network.lane_id("exs", "exr", 0);
  Route done = {network.index(exs_exr)};
  EXPECT_EQ(network.next_lane(exs_exr, network.lane(exs_exr).position(130, 0), &done), exs_exr);
  EXPECT_TRUE(done.empty());
}

TEST(StraightRoadTest, IsHighwayEnvsStraightRoadNetwork) {
  const RoadNetwork network = RoadNetwork::straight_road(3);
  ASSERT_EQ(network.lane_count(), 3);
  for (LaneId id = 0; id < 3; ++id) {
    EXPECT_EQ(network.index(id).id, id);
    EXPECT_EQ(network.node_name(network.index(id).from), "0");
    EXPECT_EQ(network.node_name(network.index(id).to), "1");
    EXPECT_EQ(network.lane(id).length(), 10000);
    EXPECT_EQ(network.lane(id).speed_limit(), 30);
    const LaneCoordinates c = network.lane(id).local_coordinates({123.25, 4.0 * id - 0.5});
    EXPECT_EQ(c.s, 123.25);
    EXPECT_EQ(c.r, -0.5);
  }
  EXPECT_EQ(network.lane(0).properties().line_types[0], LineType::kContinuousLine);
  EXPECT_EQ(network.lane(2).properties().line_types[1], LineType::kContinuousLine);
  EXPECT_EQ(network.lane(1).properties().line_types[1], LineType::kNone);
  EXPECT_EQ(network.closest_lane({50, 2.0}, 0), 0);  // a tie: the first lane
  EXPECT_EQ(network.closest_lane({50, 2.0001}, 0), 1);
}


// merge_road(kMergeV0) against the network and obstacle highway-env recorded for
// merge-v0 (RoadNetwork.to_config() in the recording's header): the same
// lanes in the same graph order, every parameter to the bit.
// The header and reset lines of a scenario recording.
std::pair<json, json> recording_start(const std::string& name) {
  std::istringstream lines(testing::read_text(testing::data_path("highway-env/" + name)));
  std::string line;
  std::getline(lines, line);
  const json header = json::parse(line);
  std::getline(lines, line);
  return {header, json::parse(line)};
}

// `got` is the network highway-env recorded, lane by lane in graph order, bit for bit.
void expect_network(const RoadNetwork& got_network, const json& recorded) {
  const RoadNetwork expected = network_from_config(recorded);
  ASSERT_EQ(got_network.lane_count(), expected.lane_count());
  for (LaneId id = 0; id < expected.lane_count(); ++id) {
    SCOPED_TRACE(id);
    const Lane& got = got_network.lane(id);
    const Lane& want = expected.lane(id);
    EXPECT_EQ(got_network.node_name(got_network.index(id).from), expected.node_name(expected.index(id).from));
    EXPECT_EQ(got_network.node_name(got_network.index(id).to), expected.node_name(expected.index(id).to));
    EXPECT_EQ(got_network.index(id).id, expected.index(id).id);
    EXPECT_EQ(got.shape(), want.shape());
    EXPECT_EQ(got.start().x, want.start().x);
    EXPECT_EQ(got.start().y, want.start().y);
    EXPECT_EQ(got.end().x, want.end().x);
    EXPECT_EQ(got.end().y, want.end().y);
    EXPECT_EQ(got.amplitude(), want.amplitude());
    EXPECT_EQ(got.pulsation(), want.pulsation());
    EXPECT_EQ(got.phase(), want.phase());
    EXPECT_EQ(got.radius(), want.radius());
    EXPECT_EQ(got.start_phase(), want.start_phase());
    EXPECT_EQ(got.end_phase(), want.end_phase());
    EXPECT_EQ(got.clockwise(), want.clockwise());
    EXPECT_EQ(got.length(), want.length());
    EXPECT_EQ(got.forbidden(), want.forbidden());
    EXPECT_EQ(got.speed_limit(), want.speed_limit());
    EXPECT_EQ(got.properties().line_types, want.properties().line_types);
  }
}

TEST(MergeRoadTest, IsMergeEnvsRecordedRoad) {
  const auto [header, reset] = recording_start("scn_merge-v0_seed0.jsonl");
  const MergeRoad road = merge_road(kMergeV0);
  expect_network(road.network, header["network"]);
  const json& obstacle = reset["obj"][0];  // [id, kind, x, y, heading, crashed, hit]
  ASSERT_EQ(obstacle[1], "Obstacle");
  EXPECT_EQ(road.obstacle.x, obstacle[2].get<double>());
  EXPECT_EQ(road.obstacle.y, obstacle[3].get<double>());
}

// merge_road of MergeGenericEnv's default keys against its recorded road:
// straight_road_network's lines, 30 m/s everywhere, the obstacle where
// MergeEnv's is.
TEST(MergeRoadTest, IsMergeGenericEnvsRecordedRoad) {
  const auto [header, reset] = recording_start("scn_merge-generic-v0_seed0.jsonl");
  const MergeRoad road = merge_road(MergeLayout{});
  expect_network(road.network, header["network"]);
  const json& obstacle = reset["obj"][0];
  EXPECT_EQ(road.obstacle.x, obstacle[2].get<double>());
  EXPECT_EQ(road.obstacle.y, obstacle[3].get<double>());
  EXPECT_EQ(MergeLayout{}.end_x(), kMergeV0.end_x());
}

// More lanes move the ramp out by a lane each; (b, c, 2), the lane the
// merging term watches, is then a highway lane; one lane has none.
TEST(MergeRoadTest, GenericLayoutsPlaceTheRampBesideTheLastLane) {
  const MergeRoad three = merge_road(MergeLayout{3, 100, 50, 60, 90});
  EXPECT_EQ(three.network.lanes_on_road(three.network.lane_id("b", "c", 0)), 4);
  EXPECT_EQ(three.obstacle.x, 210);
  EXPECT_EQ(three.obstacle.y, 12);
  EXPECT_FALSE(three.network.lane(three.merge_lane).forbidden());
  EXPECT_TRUE(three.network.lane(three.network.lane_id("b", "c", 3)).forbidden());
  EXPECT_EQ(merge_road(MergeLayout{1}).merge_lane, -1);
  EXPECT_EQ((MergeLayout{3, 100, 50, 60, 90}).end_x(), 210);
}

TEST(TwoWayRoadTest, IsTwoWayEnvsRecordedRoad) {
  expect_network(two_way_road(), recording_start("scn_two-way-v0_seed0.jsonl").first["network"]);
}

TEST(UTurnRoadTest, IsUTurnEnvsRecordedRoad) {
  expect_network(u_turn_road(), recording_start("scn_u-turn-v0_seed0.jsonl").first["network"]);
}

// roundabout_road() against the network highway-env recorded for roundabout-v0.
TEST(RoundaboutRoadTest, IsRoundaboutEnvsRecordedRoad) {
  expect_network(roundabout_road(), recording_start("scn_roundabout-v0_seed0.jsonl").first["network"]);
}

// roundabout_generic_road of RoundaboutGenericEnv's default keys (radius
// 20 m, two lanes) against its recorded road.
TEST(RoundaboutRoadTest, IsRoundaboutGenericEnvsRecordedRoad) {
  expect_network(roundabout_generic_road(20, 2),
                 recording_start("scn_roundabout-generic-v0_seed0.jsonl").first["network"]);
}

// Points drawn near every road's lanes (0 <= s <= length, |r| below the
// lane's reach, any heading): each lane a stretch leaves out, or lists but
// rules out by may_matter, neither holds the point within the neighbour
// margin nor is as close as the point's own lane; what is left holds the
// closest lane (the search over every lane).
TEST(LaneStretchTest, LeaveOutOnlyLanesThatCannotMatter) {
  const std::vector<std::pair<std::string, RoadNetwork>> roads = {
      {"highway", RoadNetwork::straight_road(4)}, {"merge", merge_road(kMergeV0).network},
      {"two-way", two_way_road()},                {"u-turn", u_turn_road()},
      {"roundabout", roundabout_road()},          {"roundabout-generic", roundabout_generic_road(30, 3)},
      {"intersection", intersection_road()},      {"exit", exit_road(6)}};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  for (const auto& [name, road] : roads) {
    const RoadNetwork::LaneStretches& stretches = road.lane_stretches();
    int tested = 0, left_out = 0;
    for (LaneId a = 0; a < road.lane_count(); ++a) {
      const Lane& lane = road.lane(a);
      const double reach = lane.width_at(0) / 2 + RoadNetwork::kNeighbourMargin;
      for (int draw = 0; draw < 400; ++draw) {
        const double s = unit(rng) * lane.length();
        const double heading = lane.heading_at(s) + (2 * unit(rng) - 1) * 3.2;
        const Vec2 p = lane.position(s, (2 * unit(rng) - 1) * reach);
        const LaneCoordinates c = lane.local_coordinates(p);
        const RoadNetwork::StretchLane *begin, *end;
        if (!(0 <= c.s && c.s <= lane.length()) || !stretches.near(a, c.s, std::fabs(c.r), &begin, &end)) continue;
        ++tested;
        const double own = lane.distance_with_heading(c, heading);
        std::vector<bool> may_matter(road.lane_count(), false);
        may_matter[a] = true;
        for (const RoadNetwork::StretchLane* near = begin; near != end; ++near)
          may_matter[near->id] = near->may_matter(std::fabs(c.r), own);
        for (LaneId b = 0; b < road.lane_count(); ++b) {
          if (may_matter[b]) continue;
          ++left_out;
          EXPECT_FALSE(road.lane(b).on_lane(p, RoadNetwork::kNeighbourMargin)) << name << " lane " << a << " on " << b;
          EXPECT_GT(road.lane(b).distance_with_heading(p, heading), own) << name << " lane " << a << " vs " << b;
        }
        EXPECT_TRUE(may_matter[road.closest_lane(p, heading)]) << name << " lane " << a << " s " << s;
      }
    }
    // highway's 10 km lanes have no stretches; the crossing's, the ring's and
    // the half turn's have, and leave most lanes out
    if (name == "highway") {
      EXPECT_EQ(tested, 0);
    }
    if (name == "intersection" || name.starts_with("roundabout") || name == "u-turn") {
      EXPECT_GT(tested, 1000) << name;
      EXPECT_GT(left_out, tested * (road.lane_count() - 1) / 2) << name;
    }
  }
}

}  // namespace
}  // namespace sarad::sim
