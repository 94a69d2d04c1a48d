# What a driver is told and remembered by: the versioned scene text, the
# scene embedder and the trajectory format, over the simulator only.
sarad_library(sarad_scene scene_text.cpp embedder.cpp trajectory_writer.cpp)
target_link_libraries(sarad_scene PUBLIC sarad_sim PRIVATE nlohmann_json::nlohmann_json)
