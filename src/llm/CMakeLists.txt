# The OpenAI-compatible client: transport (cpp-httplib + OpenSSL), retries,
# the request pool, the SQLite response cache and the call accounting.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
sarad_library(sarad_llm client.cpp http_transport.cpp cache.cpp stats.cpp logprobs.cpp)
target_link_libraries(sarad_llm PUBLIC sarad_base PRIVATE PkgConfig::HTTPLIB SQLite::SQLite3 OpenSSL::Crypto OpenSSL::SSL
                      nlohmann_json::nlohmann_json Threads::Threads)
