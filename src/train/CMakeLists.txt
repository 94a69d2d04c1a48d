# The training loop, its config, metrics, checkpoints and evaluation.
sarad_library(sarad_train config.cpp metrics.cpp run_directory.cpp memory_writer.cpp imitation_learner.cpp trainer.cpp evaluate.cpp driving_policy.cpp)
target_link_libraries(sarad_train PUBLIC sarad_sim sarad_render sarad_rl sarad_expert sarad_imitation sarad_safety PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
