# The learners behind rl/algorithm.h: DQN (its agent behind the pimpl of
# dqn.h, its replay buffer, uniform or prioritized, n-step transitions, and
# the exploration schedule), PPO (its rollout storage) and DAgger; LibTorch
# only in dqn.cpp, ppo.cpp, dagger.cpp and torch_io.cpp.
sarad_library(sarad_rl replay_buffer.cpp prioritized_replay.cpp n_step.cpp exploration.cpp dqn.cpp dqn_learner.cpp
              rollout.cpp ppo.cpp dagger.cpp torch_io.cpp)
target_link_libraries(sarad_rl PUBLIC sarad_base PRIVATE ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json)
