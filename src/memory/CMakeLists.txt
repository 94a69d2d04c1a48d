# The retrieval memory, a store that knows no driving: SQLite store, HNSW
# index (hnswlib, one translation unit), MMR.
find_package(SQLite3 REQUIRED)
sarad_library(sarad_memory memory.cpp hnsw_index.cpp mmr.cpp)
target_link_libraries(sarad_memory PUBLIC sarad_base PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
# hnswlib picks its distance kernels at compile time: SSE by default, which
# every x86-64 CPU runs, so a build runs on any machine; SARAD_AVX=ON builds
# its one translation unit with AVX for machines that have it (faster
# 1,536-d retrieval; the binary then needs AVX).
option(SARAD_AVX "Build hnswlib's distance kernels with AVX (the binary then needs an AVX CPU)" OFF)
if(SARAD_AVX)
  set_source_files_properties(hnsw_index.cpp PROPERTIES COMPILE_OPTIONS "-mavx")
endif()
