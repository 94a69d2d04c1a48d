#include "train/crash_reflection.h"

#include <nlohmann/json.hpp>
#include <optional>

#include "scene/scene_text.h"
#include "train/memory_writer.h"

namespace sarad::train {

using nlohmann::json;

CrashReflection::CrashReflection(const Run& run, const EnvDriver& envs, expert::Expert& expert, MemoryWriter* memory)
    : run_(run), envs_(envs), expert_(expert), memory_(memory) {}

void CrashReflection::after_step(Round* round, size_t env) {
  const sim::VecStep& result = *round->result;
  const int i = static_cast<int>(env);
  if (!result.done(i) || !result.crashed[i] || !(run_.dir.has_files() || memory_)) return;
  expert::CollisionContext context;
  context.config = &run_.config.env;
  for (const auto& [state, action] : envs_.history(env)) {
    context.frames.push_back(state);
    context.actions.push_back(action);
  }
  const std::optional<expert::Reflection> r = expert_.reflect(context);
  if (!r) return;
  const sim::EnvState& frame = context.frames[static_cast<size_t>(r->frame)];
  sim::HighwayEnv view(run_.config.env);
  view.restore(frame);
  const int64_t step = run_.counts.step;
  ++counts_.reflections;
  counts_.reflection_fallbacks += r->source == ActionSource::kFallback;
  if (memory_) {
    const int64_t decision_step = step - static_cast<int64_t>(context.frames.size()) + r->frame;
    memory_->reflected(expert::context_of(view, decision_step), *r);
  }
  run_.dir.append("reflections.jsonl",
                  json{{"step", step}, {"expert", expert_.name()}, {"source", action_source_name(r->source)},
                       {"frame", r->frame},
                       {"frames", context.frames.size()}, {"crash_action", context.actions[static_cast<size_t>(r->frame)]},
                       {"corrected_action", r->corrected_action}, {"lesson", r->lesson},
                       {"scene_text", scene::scene_text(run_.config.env, frame, view.available_actions())},
                       {"scene_text_version", scene::kSceneTextVersion}}.dump() + "\n");
}

void CrashReflection::save(Sections* s) { (*s)["expert.v1.counts"] = pod_section(counts_); }

void CrashReflection::load(const Sections& s) { counts_ = read_pod_section<ExpertCounts>(s, "expert.v1.counts"); }

void CrashReflection::summary(json* out) const {
  (*out)["expert"]["reflections"] = counts_.reflections;
  (*out)["expert"]["reflection_fallbacks"] = counts_.reflection_fallbacks;
}

}  // namespace sarad::train
