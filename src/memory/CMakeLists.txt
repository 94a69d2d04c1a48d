# The retrieval memory: SQLite store, HNSW index (hnswlib, one translation
# unit), embedders, MMR.
find_package(SQLite3 REQUIRED)
add_library(sarad_memory memory.cpp hnsw_index.cpp mmr.cpp embedder.cpp)
target_link_libraries(sarad_memory PUBLIC sarad_sim sarad_llm PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
