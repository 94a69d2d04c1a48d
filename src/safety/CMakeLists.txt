# The collision dataset, the predictors and the shield. Everything but the
# neural predictor's LibTorch code is compiled once (an object library) and
# archived into two variants: sarad_safety with the neural predictor, and
# sarad_safety_without_torch (the Python extension's), whose neural
# predictor refuses with an error naming the missing LibTorch.
find_package(xgboost CONFIG REQUIRED)
find_library(LIBLINEAR linear REQUIRED)
add_library(sarad_safety_common OBJECT features.cpp dataset.cpp metrics.cpp predictor.cpp gbdt_lr.cpp fit.cpp shield.cpp shielded_policy.cpp)
target_include_directories(sarad_safety_common PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sarad_safety_common PUBLIC sarad_sim sarad_policy sarad_scene sarad_llm xgboost::xgboost ${LIBLINEAR}
                      PRIVATE nlohmann_json::nlohmann_json)

sarad_library(sarad_safety_without_torch neural_without_torch.cpp)
target_link_libraries(sarad_safety_without_torch PUBLIC sarad_safety_common)
if(SARAD_WITH_TORCH)
  sarad_library(sarad_safety neural.cpp)
  target_link_libraries(sarad_safety PUBLIC sarad_safety_common PRIVATE sarad_rl "${TORCH_LIBRARIES}")
endif()
