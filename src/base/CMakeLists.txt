sarad_library(sarad_base blob_file.cpp files.cpp lock.cpp process.cpp progress.cpp suggest.cpp thread_pool.cpp)
target_link_libraries(sarad_base PUBLIC Threads::Threads)
