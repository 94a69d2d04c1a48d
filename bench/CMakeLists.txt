find_package(benchmark REQUIRED)
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE sarad_sim benchmark::benchmark_main)

add_executable(learn_bench learn_bench.cpp)
target_link_libraries(learn_bench PRIVATE sarad_rl sarad_imitation benchmark::benchmark_main)
