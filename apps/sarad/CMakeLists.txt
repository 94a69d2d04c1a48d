add_executable(sarad main.cpp sim_command.cpp bench_command.cpp train_command.cpp)
target_link_libraries(sarad PRIVATE sarad_train sarad_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(sarad PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
