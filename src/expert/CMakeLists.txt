# Experts: the interface, the embedded rule expert, the scene text,
# the LLM prompt and answer parser, the LLM expert, the memory in decisions.
add_library(sarad_expert expert.cpp rule_expert.cpp scene_text.cpp prompt.cpp llm_expert.cpp memory_guidance.cpp)
target_link_libraries(sarad_expert PUBLIC sarad_sim sarad_llm sarad_memory PRIVATE nlohmann_json::nlohmann_json)
