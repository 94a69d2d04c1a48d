# What a driver is told and remembered by: the versioned scene text and the
# scene embedder, over the simulator only.
sarad_library(sarad_scene scene_text.cpp embedder.cpp)
target_link_libraries(sarad_scene PUBLIC sarad_sim)
