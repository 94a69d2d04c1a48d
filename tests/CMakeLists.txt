find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(sim_tests
  sim/numpy_random_test.cpp sim/reference_replay_test.cpp sim/dynamics_test.cpp
  sim/env_test.cpp sim/cli_test.cpp)
target_include_directories(sim_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(sim_tests PRIVATE sarad_sim GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(sim_tests PRIVATE
  SARAD_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
  SARAD_BINARY="$<TARGET_FILE:sarad>")
add_dependencies(sim_tests sarad)
gtest_discover_tests(sim_tests)
