// highway-env's RoadNetwork (road/road.py; docs/spec/road-network.md s.1, s.3):
// a graph of roads from node to node, each a list of lanes.
//
// A lane is named by its LaneIndex (from, to, id), id its position on its
// road, and numbered by its LaneId: its position in graph order (from-nodes
// in the order they first appeared as a from-node, to-nodes per from-node in
// the order they first appeared, then ids), the order in which highway-env
// iterates the graph and breaks ties. Vehicles hold LaneIds. Ids are final
// once the network is complete: adding a lane renumbers those after it.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "sim/lane.h"
#include "sim/numpy_random.h"

namespace sarad::sim {

using LaneId = int;  // position in graph order

struct LaneIndex {
  // In a Route, the id of a step that names only its road (highway-env's None).
  static constexpr int kAnyLane = -1;
  int from = 0, to = 0;  // node ids (RoadNetwork::node_name)
  int id = 0;            // position on the road from -> to
  bool operator==(const LaneIndex&) const = default;
  bool same_road(const LaneIndex& o) const { return from == o.from && to == o.to; }
};

// A vehicle's planned route (ControlledVehicle.route): the roads it means to
// drive, in order; route[0] is the road it is on (or has just left) until
// next_lane drops it. Empty: no plan (highway-env's None and [] alike).
using Route = std::vector<LaneIndex>;

class RoadNetwork {
 public:
  // highway-env's straight_road_network: `lanes` parallel lanes from x = start
  // to start + length, lane i centred on y = 4 i, continuous outer lines,
  // striped between lanes. Nodes "0" -> "1" unless named.
  static RoadNetwork straight_road(int lanes, double start = 0, double length = 10000, double speed_limit = 30,
                                   std::string_view from = "0", std::string_view to = "1");
  // The same road appended to this network (straight_road_network's net=),
  // lane i with speed limit speed_limit - speed_limit_drop i [m/s].
  void add_straight_road(int lanes, double start, double length, double speed_limit, double speed_limit_drop,
                         std::string_view from, std::string_view to);

  // Appends a lane to the road from -> to (RoadNetwork.add_lane).
  LaneId add_lane(std::string_view from, std::string_view to, const Lane& lane);

  int lane_count() const { return static_cast<int>(lanes_.size()); }
  const Lane& lane(LaneId id) const { return lanes_[id]; }
  const LaneIndex& index(LaneId id) const { return indices_[id]; }
  // The LaneId of (from, to, id); throws std::out_of_range if there is none.
  LaneId lane_id(const LaneIndex& index) const;
  LaneId lane_id(std::string_view from, std::string_view to, int id) const;
  // Lanes on the road of `id` (its LaneIds are contiguous from first_on_road).
  int lanes_on_road(LaneId id) const { return road_size_[id]; }
  LaneId first_on_road(LaneId id) const { return id - indices_[id].id; }
  // The node's name, or its id (-1 when unknown).
  const std::string& node_name(int node) const { return nodes_[node]; }
  int node(std::string_view name) const;

  // The lane minimising distance_with_heading, the first in graph order on ties
  // (get_closest_lane_index).
  LaneId closest_lane(Vec2 p, double heading) const;
  // Every lane b with a lower bound `gap` [m] of its |r| for any point whose
  // lateral coordinate on lane `a` is r_a: |r_b| >= gap - |r_a|. For
  // straight lanes of one direction (the lanes of a road, the parallel roads
  // of highway, merge, exit) the distance between them less a rounding
  // allowance, 0 for other lanes; in increasing gap, then id, `a` first.
  // Lets searches stop at lanes too far away (valid for |x|, |y| < 1e8 m).
  struct NearbyLane {
    LaneId id;
    double gap;  // [m]
  };
  const std::vector<NearbyLane>& lanes_near(LaneId a) const { return lanes_near_[a]; }
  double max_lane_width() const { return max_lane_width_; }  // [m]
  // A lower bound of lane(id).distance(p) [m] (hence of distance_with_heading)
  // from a disk that holds the lane's centre line (a sine lane's straight
  // line widened by its amplitude): the searches skip curved lanes with it.
  double distance_lower_bound(LaneId id, Vec2 p) const {
    const Disk& d = disks_[id];
    const double dx = p.x - d.center.x, dy = p.y - d.center.y;
    return std::sqrt(dx * dx + dy * dy) - d.radius;
  }
  // Road.neighbour_vehicles counts a vehicle on a lane within this margin [m] of on_lane.
  static constexpr double kNeighbourMargin = 1;
  // The |r| [m] below which a point at 0 <= s <= length on lane `a` has `a`
  // as its closest lane whatever its heading (its distance_with_heading is
  // |r| plus a heading term of at most pi, another lane's at least gap - |r|
  // plus its own; on lanes that all share a's heading the two terms are
  // equal), is on `a` within kNeighbourMargin and on no other lane even
  // within that margin.
  double sole_lane_radius(LaneId a) const { return sole_lane_radius_[a]; }
  // The closest-lane search of a point near a lane's centre line, narrowed
  // per stretch of the lane (of 1 to 4 m: lanes longer than 512 m have none):
  // for a point at 0 <= s <= length on lane `a` with |r| below a's reach
  // (width / 2 + kNeighbourMargin), the other lanes that may hold it
  // (on_lane with kNeighbourMargin) or whose distance_with_heading may be no
  // more than a's. Bounds from the Euclidean distance of the stretch to each
  // lane's centre line (which distance_with_heading never undercuts).
  struct StretchLane {
    LaneId id;
    double hold_radius;  // [m] holds no point of the stretch with |r| on `a` below this
    double centre;       // [m] at |r| on `a`: distance_with_heading on it >= (centre - |r|) / speed
    double speed;        // its centre_speed_bound (>= 1)
    // Whether the lane may hold, or be no farther than `a` from, a point of
    // the stretch at |r| = abs_r on `a` whose distance_with_heading there is
    // a_distance.
    bool may_matter(double abs_r, double a_distance) const {
      return !(abs_r < hold_radius && centre - abs_r > a_distance * speed);
    }
  };
  class LaneStretches {
   public:
    // The lanes near lane `a` at s, for a point at |r| = abs_r: false when
    // `a` has no stretches or abs_r is not below its reach.
    bool near(LaneId a, double s, double abs_r, const StretchLane** begin, const StretchLane** end) const {
      const Span& span = spans_[a];
      if (span.count == 0 || !(abs_r < span.reach)) return false;
      const Stretch& stretch = stretches_[span.first + std::min(static_cast<int>(s * span.per_metre), span.count - 1)];
      *begin = lanes_.data() + stretch.first;
      *end = *begin + stretch.count;
      return true;
    }

   private:
    friend class RoadNetwork;
    struct Span {  // lane a's stretches, equally long: stretches_[first, first + count)
      int first = 0, count = 0;
      double per_metre = 0;  // [1/m] stretches per metre of s
      double reach = 0;      // [m] a's width / 2 + kNeighbourMargin
    };
    struct Stretch {  // its lanes: lanes_[first, first + count)
      int first = 0, count = 0;
    };
    std::vector<Span> spans_;  // [LaneId]
    std::vector<Stretch> stretches_;
    std::vector<StretchLane> lanes_;
  };
  // Computed at the first call on a complete network (thread-safe).
  const LaneStretches& lane_stretches() const {
    LazyStretches& lazy = *stretches_;
    if (!lazy.ready.load(std::memory_order_acquire)) {
      std::call_once(lazy.once, [&] {
        compute_stretches(&lazy.table);
        lazy.ready.store(true, std::memory_order_release);
      });
    }
    return lazy.table;
  }
  // The lanes Road.neighbour_vehicles also searches with
  // neighbour_vehicles_connected_lanes (docs/spec/road-network.md s.4), in
  // its order: on each road out of id's to-node, the lane of id's index (lane
  // 0 if that road has fewer), offset [m] = +id's length; then on each road
  // into id's from-node, likewise, offset = -that lane's length. Roads in
  // graph order. A vehicle's s on one of them plus the offset is its s in
  // id's frame.
  struct ConnectedLane {
    LaneId id;
    double offset;  // [m]
  };
  const std::vector<ConnectedLane>& connected_lanes(LaneId id) const { return connected_lanes_[id]; }
  // The lanes beside `id` on its road, left (id - 1) first (side_lanes); count 0..2.
  struct SideLanes {
    LaneId ids[2] = {-1, -1};  // the first `count` hold lanes
    int count = 0;
  };
  SideLanes side_lanes(LaneId id) const {
    SideLanes out;
    if (indices_[id].id > 0) out.ids[out.count++] = id - 1;
    if (indices_[id].id < road_size_[id] - 1) out.ids[out.count++] = id + 1;
    return out;
  }
  // The lane to follow once `current` ends, for a vehicle at `p` on `route`
  // (next_lane; docs/spec/road-network.md s.3). Draws no random numbers:
  // highway-env passes np_random but never uses it.
  // A route whose first step is current's road loses that step; if the next
  // step starts where current ends, its road is taken (with the step's id when
  // both roads have as many lanes, else the lane closest to the projection of
  // p on current). Otherwise (no route, or one that does not continue here)
  // the continuation of the same id when the next road has as many lanes,
  // else its closest lane; among several next roads the closest, the first
  // in graph order on ties; `current` itself at a dead end.
  LaneId next_lane(LaneId current, Vec2 p, Route* route = nullptr) const;
  // random_lane_index: a from-node (choice over the from-nodes in graph
  // order), a road out of it (choice over its to-nodes), a lane of that road
  // (integers(lanes)), each drawn from `rng` (choice(1) draws nothing).
  LaneId random_lane(NumpyGenerator* rng) const;

  // The first shortest path of node ids from `start` to `goal` (shortest_path:
  // the first of bfs_paths, which expands successors in sorted name order and
  // never revisits a node of the path); empty when there is none.
  std::vector<int> shortest_path(int start, int goal) const;
  // ControlledVehicle.plan_route_to: `current` with its id, then the roads of
  // the shortest path from current's end to the node `destination`, each with
  // kAnyLane; just `current` when there is no path (or no such node).
  Route plan_route(LaneId current, std::string_view destination) const;
  // is_connected_road(l1, l2, route, same_lane = False, depth) (s.1): l2's
  // road is l1's road or leads into it (ends at its from-node), or, with
  // depth > 0, is so connected to a later road within `depth` roads: along
  // `route` where it goes on from l1's road (a first step on l1's road
  // skipped), else to every road out of l1's to-node.
  bool is_connected_road(LaneId l1, LaneId l2, const Route& route, int depth) const {
    return roads_connected(indices_[l1].from, indices_[l1].to, indices_[l2], route.data(),
                           route.data() + route.size(), depth);
  }

 private:
  struct Edge {  // a road: the lanes from -> to
    int from, to;
    std::vector<Lane> lanes;
  };
  void renumber();
  void compute_stretches(LaneStretches* out) const;
  // next_lane_given_next_road for the road `next` after `current`'s road, its
  // lane `next_id` asked for (kAnyLane: none): lane and distance.
  std::pair<LaneId, double> continuation(LaneId current, const Edge& next, int next_id, Vec2 projected) const;
  // is_connected_road from the road from -> to, the route's rest [step, end)
  bool roads_connected(int from, int to, const LaneIndex& other, const LaneIndex* step, const LaneIndex* end,
                       int depth) const;

  std::vector<std::string> nodes_;
  std::vector<int> node_rank_;  // [node]: order of first appearance as a from-node, -1 if never
  std::vector<Edge> roads_;     // in graph order
  // flattened, [LaneId]
  std::vector<Lane> lanes_;
  std::vector<LaneIndex> indices_;
  std::vector<int> road_size_;
  std::vector<int> road_of_;  // [LaneId] -> position in roads_
  std::vector<LaneId> road_first_;  // [from * node count + to]: the road's first LaneId, -1 if no such road
  std::vector<std::vector<NearbyLane>> lanes_near_;  // [LaneId]
  std::vector<double> sole_lane_radius_;             // [LaneId]
  std::vector<std::vector<ConnectedLane>> connected_lanes_;  // [LaneId]
  struct Disk {
    Vec2 center;
    double radius;  // [m], a rounding allowance included
  };
  std::vector<Disk> disks_;  // [LaneId]
  struct LazyStretches {
    std::atomic<bool> ready{false};  // table computed (call_once's own check costs more)
    std::once_flag once;
    LaneStretches table;
  };
  // new for every renumbering; shared by copies made after it
  std::shared_ptr<LazyStretches> stretches_ = std::make_shared<LazyStretches>();
  double max_lane_width_ = 0;
};

}  // namespace sarad::sim
