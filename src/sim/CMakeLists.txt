# The simulator: standard library only in its public headers; nlohmann-json
# privately for config and scene files.
sarad_library(sarad_sim
  numpy_random.cpp lane.cpp road_network.cpp action.cpp scenario.cpp highway.cpp merge.cpp roundabout.cpp racetrack.cpp two_way.cpp
  u_turn.cpp exit.cpp intersection.cpp lane_keeping.cpp regulation.cpp parking.cpp observation.cpp image.cpp top_down.cpp config.cpp presets.cpp driver_class.cpp traffic.cpp traffic_view.cpp collision.cpp scene.cpp highway_env.cpp vec_env.cpp
  state_io.cpp)
target_link_libraries(sarad_sim PUBLIC sarad_base PRIVATE nlohmann_json::nlohmann_json)
# No SLP vectorisation in the simulator: GCC pairs scalar lanes (a lane's
# (s, r), a position's (x, y)) into one 16-byte register, then splits the pair
# through the stack, and the 8-byte reloads of a 16-byte store stall store
# forwarding (highway-v0 spent a third of RoadOrder::locate there). Packed or
# not, every operation rounds alike: results are unchanged.
target_compile_options(sarad_sim PRIVATE -fno-tree-slp-vectorize)
