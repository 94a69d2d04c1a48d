# The attention discriminator (LibTorch, behind the pimpl of discriminator.h).
sarad_library(sarad_imitation discriminator.cpp)
target_link_libraries(sarad_imitation PUBLIC sarad_base PRIVATE sarad_rl ${TORCH_LIBRARIES})
