#include "apps/sarad/policy.h"

namespace sarad::cli {

void add_policy_options(CLI::App* cmd, train::PolicyOptions* o) {
  cmd->add_option("--run", o->run, "Run directory of the trained agent");
  cmd->add_option("--checkpoint", o->checkpoint, "Checkpoint file (default: the run's latest)");
  std::string policies;
  for (const train::PolicyName& n : train::policy_names()) policies += std::string(policies.empty() ? "" : "; ") + n.name + ": " + n.doc;
  cmd->add_option("--policy", o->policy, policies)->capture_default_str();
  cmd->add_option("--env", o->env, "Env preset when no --run is given")->capture_default_str();
  cmd->add_option("--llm", o->llm, "llm: LLM config (configs/llm/*.toml); the rule expert with --lookahead is its fallback");
  cmd->add_flag("!--no-reask", o->reask, "llm: no re-ask after an unusable answer (it falls back at once)");
  cmd->add_option("--horizon", o->planner.horizon, "planner: deepest path [policy steps]")->capture_default_str();
  cmd->add_option("--budget", o->planner.budget, "planner: leaf expansions per decision")->capture_default_str();
  cmd->add_option("--samples", o->planner.samples,
                  "planner: copies of the state with the other drivers' hidden parameters redrawn, their action values averaged")
      ->capture_default_str();
  cmd->add_option("--margin", o->planner.margin, "planner: a step ending nearer than this to another vehicle ends its path as a crash [m]")
      ->capture_default_str();
  cmd->add_option("--lookahead", o->lookahead,
                  "rule: policy steps its simulator lookahead checks (0: the rules alone; default: " +
                      std::to_string(expert::RuleExpertOptions{}.lookahead_steps) + ", the teacher's: its run's lookahead_steps)");
  cmd->add_option("--memory", o->memory, "rule: a memory file (scene embedder) whose reflections override the rules");
  cmd->add_option_function<std::string>(
         "--shield",
         [o](const std::string& v) {
           if (v != "off" && v != "all") throw CLI::ValidationError("--shield", "expected off or all, got '" + v + "'");
           o->shield = v == "all" ? train::ShieldUse::kAll : train::ShieldUse::kOff;
         },
         "off, or all: the safety shield screens every action")
      ->type_name("off|all")
      ->default_str("off");
  cmd->add_option("--predictor", o->predictor, "Predictor file of the shield (default: the run's)");
  cmd->add_option("--threshold", o->threshold, "Shield threshold on P(collision) (default: the run's [shield] threshold, an annealed one where its checkpoint left it; 0.5 without a run)");
}

}  // namespace sarad::cli
