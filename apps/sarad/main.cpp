// sarad: safety-aware, LLM-assisted reinforcement learning for highway driving.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>

#include "apps/sarad/commands.h"
#include "base/error.h"
#include "base/files.h"

namespace sarad::cli {

std::string preset_help() {
  std::string help = "Preset:";
  const char* separator = " ";
  for (const std::string& name : sim::preset_names()) {
    help += separator + name;
    separator = ", ";
  }
  return help;
}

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

namespace {

#ifndef SARAD_LEARNING
// `sarad` itself handles the simulator commands and starts at once; every
// other command runs in `sarad-learn` beside it, which links LibTorch (whose
// loading takes the better part of a second).
bool simulator_only(int argc, char** argv) {
  if (argc < 2) return false;
  const std::string command = argv[1];
  return command == "sim" || (command == "bench" && argc > 2 && std::string(argv[2]) == "sim");
}

[[noreturn]] void run_learning_binary(char** argv) {
#ifdef SARAD_SIMULATOR_ONLY
  std::fprintf(stderr, "sarad: error: '%s': this build has the simulator commands only (sim, bench sim; configured "
               "with -DSARAD_WITH_TORCH=OFF)\n", argv[1] ? argv[1] : "");
  std::exit(2);
#endif
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string learn = (ec ? std::filesystem::path(argv[0]).parent_path() : self.parent_path()) / "sarad-learn";
  ::execv(learn.c_str(), argv);
  std::fprintf(stderr, "sarad: error: cannot run %s (%s)\n", learn.c_str(), std::strerror(errno));
  std::exit(2);
}
#endif

// A user's error (bad input: 2; the machine: 1) on one line.
int report(const std::exception& e, int status) {
  std::fprintf(stderr, "sarad: error: %s\n", e.what());
  return status;
}

}  // namespace

int main(int argc, char** argv) {
#ifndef SARAD_LEARNING
  if (!simulator_only(argc, argv)) run_learning_binary(argv);
#endif
  CLI::App app{"sarad: safety-aware, LLM-assisted reinforcement learning for highway driving"};
  app.require_subcommand(1);
  sarad::cli::register_sim_command(app);
  sarad::cli::register_bench_command(app);
#ifdef SARAD_LEARNING
  sarad::cli::register_train_command(app);
  sarad::cli::register_llm_command(app);
  sarad::cli::register_safety_commands(app);
  sarad::cli::register_memory_command(app);
  sarad::cli::register_experiment_command(app);
  sarad::cli::register_render_command(app);
  sarad::cli::remember_command_line(argc, argv);
#endif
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
    return report(e, 2);
  } catch (const sarad::EnvironmentError& e) {
    return report(e, 1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sarad: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
