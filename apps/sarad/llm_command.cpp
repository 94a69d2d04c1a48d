// sarad llm ping: one tiny request to check an LLM config end to end.
#include <cstdio>
#include <memory>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "llm/client.h"
#include "llm/logprobs.h"
#include "train/config.h"

namespace sarad::cli {
namespace {

void run_ping(const std::string& config_path) {
  if (config_path.empty()) throw InputError("--config: required (e.g. configs/llm/ollama.toml)");
  llm::Settings settings = train::load_llm_settings(config_path);
  settings.cache_mode = llm::CacheMode::kOff;  // a ping always asks the server
  settings.max_retries = 0;
  llm::Client client(settings);
  llm::Completion answer;
  try {
    answer = client.chat({{{"user", "Reply with the single word yes."}}, 4, 0});
  } catch (const llm::Failure& f) {
    throw InputError(std::string("ping failed (") + llm::failure_kind_name(f.kind()) + "): " + f.what());
  }
  std::printf("server   %s\nmodel    %s\nlatency  %.0f ms\nanswer   %s\n", settings.base_url.c_str(),
              answer.model.c_str(), answer.latency_s * 1000, answer.text.c_str());
  std::string logprobs = "no (the server sent none)";
  try {
    const llm::Completion probe = client.chat({{{"user", "Is the sky blue? Answer yes or no."}}, 1, 5});
    if (!probe.logprobs.empty() && !probe.logprobs.front().top.empty()) {
      const auto p = llm::yes_probability(probe);
      logprobs = p ? "yes (P(yes) = " + std::to_string(p->p_yes) + ")" : "yes (no yes/no token among them)";
    }
  } catch (const llm::Failure& f) {
    logprobs = std::string("no (") + f.what() + ")";
  }
  std::printf("logprobs %s\n", logprobs.c_str());
}

}  // namespace

void register_llm_command(CLI::App& app) {
  CLI::App* llm = app.add_subcommand("llm", "Work with the LLM server of an [llm] config");
  llm->require_subcommand(1);
  auto config = std::make_shared<std::string>();
  CLI::App* ping = llm->add_subcommand("ping", "Send one tiny request; print the model, the latency and whether logprobs work");
  ping->add_option("--config", *config, "LLM config (configs/llm/*.toml)")->required();
  ping->callback([config] { run_ping(*config); });
}

}  // namespace sarad::cli
