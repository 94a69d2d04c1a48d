# Collision dataset, predictors (GBDT+LR on XGBoost + liblinear, neural on
# LibTorch, LLM over logprobs), their metrics and fitting, the shield.
find_package(xgboost CONFIG REQUIRED)
find_library(LIBLINEAR linear REQUIRED)
sarad_library(sarad_safety features.cpp dataset.cpp metrics.cpp predictor.cpp gbdt_lr.cpp neural.cpp fit.cpp shield.cpp)
target_link_libraries(sarad_safety PUBLIC sarad_sim sarad_scene sarad_expert sarad_llm
                      PRIVATE sarad_rl xgboost::xgboost ${LIBLINEAR} "${TORCH_LIBRARIES}" nlohmann_json::nlohmann_json)
