find_package(benchmark REQUIRED)
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE sarad_sim benchmark::benchmark_main)

add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE sarad_render benchmark::benchmark_main)

if(NOT SARAD_WITH_TORCH)
  return()
endif()

add_executable(learn_bench learn_bench.cpp)
target_link_libraries(learn_bench PRIVATE sarad_rl sarad_imitation benchmark::benchmark_main)

add_executable(llm_bench llm_bench.cpp)
target_link_libraries(llm_bench PRIVATE sarad_expert sarad_openai_stub benchmark::benchmark_main)

add_executable(safety_bench safety_bench.cpp)
target_link_libraries(safety_bench PRIVATE sarad_train sarad_safety benchmark::benchmark_main)

add_executable(memory_bench memory_bench.cpp)
target_link_libraries(memory_bench PRIVATE sarad_memory sarad_expert benchmark::benchmark_main)
