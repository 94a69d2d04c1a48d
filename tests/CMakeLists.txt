find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that run build/sarad know where it and the source tree are.
function(sarad_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SARAD_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
    SARAD_SOURCE="${CMAKE_SOURCE_DIR}"
    SARAD_BINARY="$<TARGET_FILE:sarad>")
  add_dependencies(${name} sarad)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# The simulator side: built and run with or without LibTorch.
sarad_test(base_tests base/base_test.cpp)
target_link_libraries(base_tests PRIVATE sarad_base GTest::gtest_main)

sarad_test(sim_tests
  sim/numpy_random_test.cpp sim/reference_replay_test.cpp sim/dynamics_test.cpp
  sim/env_test.cpp sim/cli_test.cpp sim/road_network_test.cpp sim/merge_test.cpp sim/roundabout_test.cpp sim/two_way_test.cpp
  sim/traffic_view_test.cpp sim/observation_test.cpp
  sim/scenario_recording_test.cpp sim/action_test.cpp sim/lane_keeping_test.cpp sim/parking_test.cpp)
target_link_libraries(sim_tests PRIVATE sarad_sim GTest::gtest_main nlohmann_json::nlohmann_json)

sarad_test(scene_tests scene/scene_test.cpp)
target_link_libraries(scene_tests PRIVATE sarad_scene GTest::gtest_main nlohmann_json::nlohmann_json)

sarad_test(render_tests render/render_test.cpp render/roads_test.cpp)
target_link_libraries(render_tests PRIVATE sarad_render GTest::gtest_main)

# The Python package's tests (pytest), one ctest entry per file. In CI the
# released packages come from ../shared/third_party/python and none may skip.
if(SARAD_PYTHON)
  set(SARAD_THIRD_PARTY_PYTHON ${PROJECT_SOURCE_DIR}/../shared/third_party/python)
  set(SARAD_PYTHON_TEST_ENV PYTHONPATH=${SARAD_PYTHON_DIR} PYTHONDONTWRITEBYTECODE=1
      SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy SARAD_BINARY=$<TARGET_FILE:sarad>)
  if(EXISTS ${SARAD_THIRD_PARTY_PYTHON})
    list(APPEND SARAD_PYTHON_TEST_ENV SARAD_PYTHON_DEPS_REQUIRED=1)
  endif()
  file(GLOB SARAD_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test_file ${SARAD_PYTHON_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python.${test_name} PROPERTIES ENVIRONMENT "${SARAD_PYTHON_TEST_ENV}" SKIP_RETURN_CODE 77)
  endforeach()
endif()

if(NOT SARAD_WITH_TORCH)
  return()
endif()

# The loopback OpenAI-protocol server (the one test double; benchmarks use it too).
add_library(sarad_openai_stub STATIC support/openai_stub.cpp)
target_include_directories(sarad_openai_stub PUBLIC ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(sarad_openai_stub PUBLIC nlohmann_json::nlohmann_json Threads::Threads)

sarad_test(rl_tests rl/levers_test.cpp rl/ppo_test.cpp rl/dqn_learner_test.cpp rl/dagger_test.cpp)
target_link_libraries(rl_tests PRIVATE sarad_rl GTest::gtest_main)

sarad_test(llm_tests llm/client_test.cpp)
target_link_libraries(llm_tests PRIVATE sarad_llm sarad_openai_stub GTest::gtest_main)

sarad_test(expert_tests expert/expert_test.cpp expert/planner_test.cpp expert/prompt_test.cpp expert/llm_expert_test.cpp)
target_link_libraries(expert_tests PRIVATE sarad_train sarad_openai_stub GTest::gtest_main nlohmann_json::nlohmann_json)

sarad_test(train_tests train/config_test.cpp train/agent_test.cpp train/train_cli_test.cpp train/llm_train_test.cpp
           train/policy_registry_test.cpp train/parts_test.cpp)
target_link_libraries(train_tests PRIVATE sarad_train sarad_openai_stub GTest::gtest_main nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)

sarad_test(safety_tests safety/safety_test.cpp)
target_link_libraries(safety_tests PRIVATE sarad_train sarad_safety sarad_rl sarad_openai_stub GTest::gtest_main nlohmann_json::nlohmann_json)

sarad_test(memory_tests memory/memory_test.cpp)
target_link_libraries(memory_tests PRIVATE sarad_memory sarad_expert GTest::gtest_main nlohmann_json::nlohmann_json)

sarad_test(report_tests report/experiment_test.cpp)
target_link_libraries(report_tests PRIVATE sarad_report GTest::gtest_main)

sarad_test(render_cli_tests render/render_cli_test.cpp)
target_link_libraries(render_cli_tests PRIVATE GTest::gtest_main)

# The Slurm backend against a real single-node cluster: ctest starts it
# (tools/slurm-local.sh, a fixture) before the tests and stops it after
# them, also when one fails. Needs Debian's slurm-wlm and munge.
find_program(SARAD_SLURMCTLD slurmctld)
find_program(SARAD_MUNGED munged)
if(SARAD_SLURMCTLD AND SARAD_MUNGED AND Python_EXECUTABLE)
  set(SARAD_SLURM_DIR ${CMAKE_BINARY_DIR}/slurm-cluster)
  add_test(NAME slurm.start COMMAND ${PROJECT_SOURCE_DIR}/tools/slurm-local.sh start ${SARAD_SLURM_DIR})
  add_test(NAME slurm.stop COMMAND ${PROJECT_SOURCE_DIR}/tools/slurm-local.sh stop ${SARAD_SLURM_DIR})
  set_tests_properties(slurm.start PROPERTIES FIXTURES_SETUP slurm_cluster RESOURCE_LOCK slurm)
  set_tests_properties(slurm.stop PROPERTIES FIXTURES_CLEANUP slurm_cluster RESOURCE_LOCK slurm)
  add_test(NAME slurm.backend
           COMMAND ${Python_EXECUTABLE} -m pytest -q -s -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/slurm)
  set_tests_properties(slurm.backend PROPERTIES FIXTURES_REQUIRED slurm_cluster RESOURCE_LOCK slurm TIMEOUT 1500
                       ENVIRONMENT "SLURM_CONF=${SARAD_SLURM_DIR}/slurm.conf;SARAD_BINARY=$<TARGET_FILE:sarad>;SARAD_SLURM_WORK=${CMAKE_BINARY_DIR}/slurm-work;PYTHONDONTWRITEBYTECODE=1")
else()
  message(STATUS "slurm-wlm or munge not found: the Slurm backend tests are left out (tools/install-deps.sh installs them)")
endif()

# Every LLM path against a real server (labelled: ctest -L llm runs them
# alone): ctest starts llama.cpp's server with Gemma 3 270M
# (tools/llm-local.sh, a fixture; its first start installs it) and stops it.
# llm.real_server proves every path in a few minutes (`make test`); the same
# tests at the sizes of the README's measurements are labelled llm-long
# (`make test-llm-long`), which `make test` leaves out.
if(SARAD_LLM_TESTS AND Python_EXECUTABLE)
  set(SARAD_LLM_DIR ${CMAKE_BINARY_DIR}/llm-server)
  add_test(NAME llm.start COMMAND ${PROJECT_SOURCE_DIR}/tools/llm-local.sh start ${SARAD_LLM_DIR})
  add_test(NAME llm.stop COMMAND ${PROJECT_SOURCE_DIR}/tools/llm-local.sh stop ${SARAD_LLM_DIR})
  set_tests_properties(llm.start PROPERTIES FIXTURES_SETUP llm_server RESOURCE_LOCK llm LABELS llm TIMEOUT 3600)
  set_tests_properties(llm.stop PROPERTIES FIXTURES_CLEANUP llm_server RESOURCE_LOCK llm LABELS llm)
  # run from the build tree: a default cache_path lands there, not in the sources
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/llm)
  foreach(budget short long)
    set(name llm.real_server)
    set(labels llm)
    if(budget STREQUAL "long")
      set(name llm.real_server_long)
      set(labels "llm;llm-long")
    endif()
    add_test(NAME ${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -s -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/llm/test_real_llm.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/llm)
    # RUN_SERIAL: alone on the CPU (beside other tests a request took 20-40 s instead of 3-5 and timed out)
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED llm_server RESOURCE_LOCK llm RUN_SERIAL TRUE LABELS "${labels}" TIMEOUT 3600
                         ENVIRONMENT "SARAD_BINARY=$<TARGET_FILE:sarad>;SARAD_LLM_DIR=${SARAD_LLM_DIR};SARAD_LLM_BUDGET=${budget};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()

# The docs (README.md, docs/): the site builds with mkdocs --strict and its
# links and anchors hold, the CLI reference page agrees with every command's
# --help (tools/docs/cli_reference.py), and every shell and Python example
# runs with a tiny budget or is marked not run (tests/docs).
if(Python_EXECUTABLE)
  add_test(NAME docs.site COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_site.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/docs)
  set_tests_properties(docs.site PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME docs.cli_reference
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/docs/cli_reference.py --check --sarad $<TARGET_FILE:sarad>)
  if(SARAD_PYTHON)
    add_test(NAME docs.examples
             COMMAND ${Python_EXECUTABLE} -m pytest -q -s -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_examples.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/docs)
    set_tests_properties(docs.examples PROPERTIES TIMEOUT 600 ENVIRONMENT "${SARAD_PYTHON_TEST_ENV};SARAD_PYTHON_DIR=${SARAD_PYTHON_DIR}")
  endif()
endif()
