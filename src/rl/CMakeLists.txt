# The DQN agent (LibTorch, behind the pimpl of dqn.h), its replay buffer
# (uniform or prioritized, n-step transitions) and the exploration schedule.
sarad_library(sarad_rl replay_buffer.cpp prioritized_replay.cpp n_step.cpp exploration.cpp dqn.cpp torch_io.cpp)
target_link_libraries(sarad_rl PUBLIC sarad_base PRIVATE ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
