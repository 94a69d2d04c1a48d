# The CLI in two executables: `sarad` runs the simulator commands and starts
# at once (it links the simulator, scene and render libraries only); it hands
# every other command to `sarad-learn`, which also links the learners
# (LibTorch). Users only ever call `sarad`.
add_executable(sarad main.cpp sim_command.cpp bench_command.cpp)
target_include_directories(sarad PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(sarad PRIVATE sarad_sim sarad_policy sarad_scene sarad_render CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(sarad PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(SARAD_WITH_TORCH)
  add_executable(sarad-learn main.cpp sim_command.cpp bench_command.cpp train_command.cpp llm_command.cpp safety_command.cpp
                             memory_command.cpp experiment_command.cpp policy.cpp render_command.cpp)
  target_compile_definitions(sarad-learn PRIVATE SARAD_LEARNING)
  target_include_directories(sarad-learn PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(sarad-learn PRIVATE sarad_train sarad_report sarad_render sarad_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
  set_target_properties(sarad-learn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  add_dependencies(sarad sarad-learn)
else()
  target_compile_definitions(sarad PRIVATE SARAD_SIMULATOR_ONLY)
endif()
