# The training loop, its config, metrics, checkpoints and evaluation. The
# config reader is torch-free and compiled once (an object library): the
# trainer and the Python extension (a run's [shield] settings) link it.
add_library(sarad_train_config OBJECT config.cpp key_toml.cpp)
target_include_directories(sarad_train_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sarad_train_config PUBLIC sarad_sim sarad_llm PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
if(NOT SARAD_WITH_TORCH)
  return()
endif()
sarad_library(sarad_train metrics.cpp run_directory.cpp run_record.cpp env_driver.cpp learner.cpp expert_stage.cpp
              shield_stage.cpp risk_shaping.cpp crash_reflection.cpp memory_writer.cpp imitation_learner.cpp
              llm_client_part.cpp progress_report.cpp trainer.cpp evaluate.cpp policy_registry.cpp)
target_link_libraries(sarad_train PUBLIC sarad_train_config sarad_sim sarad_render sarad_rl sarad_expert sarad_imitation sarad_safety
                      PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
