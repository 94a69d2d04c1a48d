// The sarad subcommands. Each registers itself on the CLI app; its callback
// throws InputError on bad input (main prints it and exits with status 2).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "render/render.h"
#include "sim/config.h"

namespace sarad::cli {

void register_sim_command(CLI::App& app);
void register_bench_command(CLI::App& app);  // bench (with bench sim)
// train, eval and bench train (sarad-learn only). REQUIRES: bench registered.
void register_train_command(CLI::App& app);
// collect and fit-predictor (sarad-learn only).
void register_safety_commands(CLI::App& app);
// experiment (sarad-learn only); report.md quotes the command line.
void register_experiment_command(CLI::App& app);
void remember_command_line(int argc, char** argv);
// memory stats|query|export|import|rebuild (sarad-learn only).
void register_memory_command(CLI::App& app);
// render (sarad-learn only).
void register_render_command(CLI::App& app);
// llm ping (sarad-learn only).
void register_llm_command(CLI::App& app);

// --width, --height, --scaling and --frame of the commands that render.
void add_render_options(CLI::App* cmd, render::RenderOptions* options);

// --env's help: "Preset: " and every sim::preset_names() entry.
std::string preset_help();

// The preset overridden by `config_arg`: highway-env JSON text (starting
// with '{') or the path of a JSON file holding it; "" leaves the preset.
sim::EnvConfig make_env_config(const std::string& preset, const std::string& config_arg);

}  // namespace sarad::cli
