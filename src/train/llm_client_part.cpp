#include "train/llm_client_part.h"

#include <nlohmann/json.hpp>

namespace sarad::train {

void LlmClientPart::summary(nlohmann::json* out) const {
  nlohmann::json& llm = (*out)["llm"];
  llm = nlohmann::json::parse(client_.stats().to_json());
  llm["covers"] = "this session";
  llm["model"] = run_.config.llm.model;
}

void LlmClientPart::log_totals() const { run_.dir.log("llm: " + client_.stats().to_json()); }

}  // namespace sarad::train
