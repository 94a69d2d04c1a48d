// sarad: safety-aware, LLM-assisted reinforcement learning for highway driving.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/files.h"

namespace sarad::cli {

sim::EnvConfig make_env_config(const std::string& preset, const std::string& config_arg) {
  sim::EnvConfig config = sim::make_preset(preset);
  if (config_arg.empty()) return config;
  if (config_arg.front() == '{') {
    sim::apply_config_json(&config, config_arg, "--config");
  } else {
    sim::apply_config_json(&config, read_file(config_arg), config_arg);
  }
  return config;
}

}  // namespace sarad::cli

int main(int argc, char** argv) {
  CLI::App app{"sarad: safety-aware, LLM-assisted reinforcement learning for highway driving"};
  app.require_subcommand(1);
  sarad::cli::register_sim_command(app);
  sarad::cli::register_train_command(app);
  sarad::cli::register_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "sarad: error: %s (see --help)\n", e.what());
    return 2;
  } catch (const sarad::InputError& e) {
    std::fprintf(stderr, "sarad: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sarad: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
