# Experts: the interface, the embedded rule expert and its traffic view.
add_library(sarad_expert expert.cpp traffic_view.cpp rule_expert.cpp)
target_link_libraries(sarad_expert PUBLIC sarad_sim)
