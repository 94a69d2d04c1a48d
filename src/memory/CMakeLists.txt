# The retrieval memory: SQLite store, HNSW index (hnswlib, one translation
# unit), embedders, MMR.
find_package(SQLite3 REQUIRED)
add_library(sarad_memory memory.cpp hnsw_index.cpp mmr.cpp embedder.cpp)
target_link_libraries(sarad_memory PUBLIC sarad_sim sarad_llm PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
# hnswlib picks its AVX distance kernels at compile time (with a run-time
# check): build its one translation unit with AVX when this machine has it.
file(READ /proc/cpuinfo SARAD_CPUINFO LIMIT 65536)
if(SARAD_CPUINFO MATCHES " avx ")
  set_source_files_properties(hnsw_index.cpp PROPERTIES COMPILE_OPTIONS "-mavx")
endif()
