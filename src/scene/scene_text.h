// Scene text (module scene): the traffic around the ego as the LLM expert
// reads it, the memory stores it and the replay viewer shows it.
//
// After DiLu's description (spec llm-rag-safety.md s.1.1) with one phrasing,
// 2 decimals, stable per-episode vehicle ids (the road index fixed at spawn)
// and, per neighbour, the bumper gap, relative speed and time to collision
// that small models fail to compute, by the traffic view's rule
// (sim/traffic_view.h: the numbers the rule expert and the shield act on).
// Only available actions are listed.
#pragma once

#include <string>

#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/vehicle.h"

namespace sarad::scene {

// Bumped whenever the wording or a number changes: memories and caches key on it
// (v2: gaps, sides and lanes by the traffic view's rule; v3: a car on another
// lane that overlaps the ego's length is "beside" it, with no gap or time to
// collision, and no "-0.00").
inline constexpr const char* kSceneTextVersion = "sarad-scene-v3";

// The ego and its neighbours (the "Driving scenario description" block).
std::string scene_description(const sim::EnvConfig& config, const sim::EnvState& state);
// One line per available action: "<Name> - <explanation> Action_id: <k>".
std::string available_actions_text(const sim::AvailableActions& available);
// Both, the actions under an "Available actions:" line.
std::string scene_text(const sim::EnvConfig& config, const sim::EnvState& state, const sim::AvailableActions& available);

}  // namespace sarad::scene
