add_library(sarad_base files.cpp suggest.cpp thread_pool.cpp)
target_link_libraries(sarad_base PUBLIC Threads::Threads)
