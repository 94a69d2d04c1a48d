#!/usr/bin/python3
"""Write lane and road-network test vectors computed by highway-env 1.12.1 itself.

    PYTHONPATH=/work/shared/third_party/python PYTHONDONTWRITEBYTECODE=1 \
        /usr/bin/python3 tools/lane_geometry_vectors.py > tests/data/highway-env/lane_geometry.json

For the road of each listed id (built by the env's own _make_road, so every lane type and the graph
order are highway-env's): the network as RoadNetwork.to_config(), then per lane, at random points near
it, local_coordinates, position, heading_at, on_lane, is_reachable_from, after_end, distance and
distance_with_heading; and over the whole network get_closest_lane_index (points near lanes, random
headings, plus exact ties halfway between lanes), side_lanes and next_lane (no route). Floats are repr
exact, so the C++ test compares bits. Deterministic: numpy.random.default_rng(26).
"""
from __future__ import annotations

import json
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numpy as np  # noqa: E402

import gymnasium as gym  # noqa: E402
import highway_env  # noqa: E402,F401  (registers the ids)

IDS = ["highway-v0", "merge-v0", "roundabout-v0", "intersection-v0", "u-turn-v0", "exit-v0"]
POINTS_PER_LANE = 12


def index(i):
    return [i[0], i[1], int(i[2])]


def near(lane, rng):
    """A point around the lane: s from before its start to after its end, r up to +-10 m."""
    s = float(rng.uniform(-15, lane.length + 15))
    r = float(rng.uniform(-10, 10))
    p = lane.position(s, r)
    return [float(p[0]), float(p[1])]


def road_vectors(env_id, rng):
    env = gym.make(env_id)
    env.reset(seed=0)
    net = env.unwrapped.road.network
    lanes = []
    closest = []
    for f, to_dict in net.graph.items():
        for t, road in to_dict.items():
            for i, lane in enumerate(road):
                queries = []
                for _ in range(POINTS_PER_LANE):
                    p = np.array(near(lane, rng))
                    heading = float(rng.uniform(-4, 4))
                    s, r = lane.local_coordinates(p)
                    qs, qr = float(rng.uniform(-10, lane.length + 10)), float(rng.uniform(-6, 6))
                    q = lane.position(qs, qr)
                    queries.append({
                        "p": p.tolist(), "heading": heading, "s": float(s), "r": float(r),
                        "qs": qs, "qr": qr, "position": [float(q[0]), float(q[1])],
                        "heading_at": float(lane.heading_at(qs)), "width_at": float(lane.width_at(qs)),
                        "on_lane": bool(lane.on_lane(p)), "on_lane_margin1": bool(lane.on_lane(p, margin=1)),
                        "reachable": bool(lane.is_reachable_from(p)), "after_end": bool(lane.after_end(p)),
                        "distance": float(lane.distance(p)),
                        "distance_with_heading": float(lane.distance_with_heading(p, heading)),
                    })
                    closest.append({"p": p.tolist(), "heading": heading,
                                    "lane": index(net.get_closest_lane_index(p, heading))})
                # on the centre line with the lane's own heading: ties between overlapping lanes
                for s in (0.0, lane.length / 2, lane.length):
                    p = lane.position(s, 0)
                    h = float(lane.heading_at(s))
                    closest.append({"p": [float(p[0]), float(p[1])], "heading": h,
                                    "lane": index(net.get_closest_lane_index(p, h))})
                # halfway to the next lane of the road: an exact tie of distances
                if i + 1 < len(road):
                    p = (lane.position(lane.length / 2, 0) + road[i + 1].position(lane.length / 2, 0)) / 2
                    h = float(lane.heading_at(lane.length / 2))
                    closest.append({"p": [float(p[0]), float(p[1])], "heading": h,
                                    "lane": index(net.get_closest_lane_index(p, h))})
                next_lanes = []
                for s in (lane.length - 1, lane.length + 3):
                    p = lane.position(s, float(rng.uniform(-2, 2)))
                    next_lanes.append({"p": [float(p[0]), float(p[1])],
                                       "lane": index(net.next_lane((f, t, i), position=p))})
                lanes.append({"index": [f, t, i], "length": float(lane.length),
                              "speed_limit": float(lane.speed_limit), "forbidden": bool(lane.forbidden),
                              "side_lanes": [index(x) for x in net.side_lanes((f, t, i))],
                              "queries": queries, "next_lane": next_lanes})
    env.close()
    return {"env": env_id, "network": net.to_config(), "lanes": lanes, "closest": closest}


def main():
    rng = np.random.default_rng(26)
    out = {"highway_env": highway_env.__version__, "numpy": np.__version__,
           "roads": [road_vectors(env_id, rng) for env_id in IDS]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
