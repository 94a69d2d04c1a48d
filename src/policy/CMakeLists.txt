sarad_library(sarad_policy basic.cpp)
target_link_libraries(sarad_policy PUBLIC sarad_sim)
