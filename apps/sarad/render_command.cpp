// sarad render: one episode of a policy, or a recorded trajectory, as a
// picture, an animation or the replay viewer.
#include <cstdio>
#include <memory>
#include <optional>

#include "apps/sarad/commands.h"
#include "apps/sarad/policy.h"
#include "base/error.h"
#include "render/render.h"
#include "render/trajectory.h"

namespace sarad::cli {
namespace {

struct RenderCommandOptions {
  train::PolicyOptions policy;
  std::optional<uint64_t> episode_seed;
  std::string trajectory;
  std::string out;
  render::RenderOptions render;
};

render::Recording policy_episode(const RenderCommandOptions& o) {
  train::PolicyOptions policy_options = o.policy;
  policy_options.seed = *o.episode_seed;
  train::DrivingPolicy policy = train::make_driving_policy(policy_options);
  const std::string title = (o.policy.run.empty() ? o.policy.env : o.policy.run) + ": " + policy.name +
                            ", reset(seed=" + std::to_string(*o.episode_seed) + ")";
  return train::record_driving_episode(policy, *o.episode_seed, title);
}

void run_render(const RenderCommandOptions& o) {
  if (o.episode_seed.has_value() == !o.trajectory.empty())
    throw InputError("give either --episode-seed S (drive a policy) or --trajectory FILE (a recorded one)");
  render::check_render_path(o.out);
  render::validate(o.render);
  const render::Recording recording = o.trajectory.empty() ? policy_episode(o) : render::read_trajectory(o.trajectory);
  render::write_recording(recording, o.out, o.render);
  const bool crashed = !recording.steps.empty() && recording.steps.back().crashed;
  std::printf("%s: %zu steps, %zu frames, total reward %.2f, %s\n", o.out.c_str(), recording.steps.size(),
              recording.frames.size(), recording.total_reward(), crashed ? "collision" : "no collision");
}

}  // namespace

void register_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render an episode (a policy's, or a recorded one): .png, .gif, .mp4 or .html (the replay viewer)");
  add_policy_options(cmd, &o->policy);
  cmd->add_option("--episode-seed", o->episode_seed, "The episode: reset(seed=S)");
  cmd->add_option("--trajectory", o->trajectory,
                  "Instead: a recorded trajectory (highway-env's recorder, sarad sim --actions [--frames])");
  cmd->add_option("--out", o->out, "Output file; the extension picks the format")->required();
  add_render_options(cmd, &o->render);
  cmd->callback([o] { run_render(*o); });
}

}  // namespace sarad::cli
