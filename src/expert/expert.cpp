#include "expert/expert.h"

#include <nlohmann/json.hpp>

#include "base/binary_io.h"

namespace sarad::expert {

std::vector<Decision> Expert::decide_batch(const std::vector<DecisionContext>& contexts) {
  std::vector<Decision> out;
  out.reserve(contexts.size());
  for (const DecisionContext& c : contexts) out.push_back(decide(c));
  return out;
}

void DecisionTally::add(const Decision& d) {
  ++decisions;
  ++by_source[action_source_name(d.source)];
  if (!d.parse_mode.empty()) ++by_parse_mode[d.parse_mode];
  if (!d.fallback_reason.empty()) ++fallback_reasons[d.fallback_reason];
  if (d.reasked) ++reasks;
}

std::string DecisionTally::to_json() const {
  return nlohmann::json{{"decisions", decisions},
                        {"by_source", by_source},
                        {"by_parse_mode", by_parse_mode},
                        {"fallback_reasons", fallback_reasons},
                        {"reasks", reasks}}
      .dump();
}

DecisionTally DecisionTally::from_json(const std::string& text) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    DecisionTally t;
    t.decisions = j.at("decisions").get<int64_t>();
    t.by_source = j.at("by_source").get<std::map<std::string, int64_t>>();
    t.by_parse_mode = j.at("by_parse_mode").get<std::map<std::string, int64_t>>();
    t.fallback_reasons = j.at("fallback_reasons").get<std::map<std::string, int64_t>>();
    t.reasks = j.at("reasks").get<int64_t>();
    return t;
  } catch (const nlohmann::json::exception& e) {
    throw CorruptData(std::string("decision tally: ") + e.what());
  }
}

DecisionContext context_of(const sim::HighwayEnv& env, int64_t step) {
  DecisionContext c;
  c.config = &env.config();
  c.state = env.state();
  c.observation = env.observation();
  c.available = env.available_actions();
  c.step = step;
  return c;
}

}  // namespace sarad::expert
