# Reports of finished runs: the paper's Tables 2 and 3 over seeds, Figure 4 (gnuplot).
add_library(sarad_report tables.cpp figure.cpp)
target_link_libraries(sarad_report PUBLIC sarad_train PRIVATE nlohmann_json::nlohmann_json)
