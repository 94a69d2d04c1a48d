# The DQN agent (LibTorch, behind the pimpl of dqn.h) and its replay buffer.
add_library(sarad_rl replay_buffer.cpp dqn.cpp torch_io.cpp)
target_link_libraries(sarad_rl PUBLIC sarad_base PRIVATE ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
