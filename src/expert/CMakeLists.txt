# Experts: the interface, the embedded rule expert, the LLM prompt and answer
# parser, the LLM expert, the memory in decisions, the OpenAI embedder, the
# oracle planner (the ceiling).
sarad_library(sarad_expert expert.cpp expert_policy.cpp rule_expert.cpp planner.cpp prompt.cpp llm_expert.cpp memory_guidance.cpp openai_embedder.cpp)
target_link_libraries(sarad_expert PUBLIC sarad_sim sarad_policy sarad_scene sarad_llm sarad_memory PRIVATE nlohmann_json::nlohmann_json)
