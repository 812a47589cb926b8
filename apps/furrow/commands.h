#pragma once
#include <CLI/CLI.hpp>

namespace furrow::cli {
void add_tension_command(CLI::App& app);
void add_viz_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_texture_commands(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_detect_command(CLI::App& app);
}  // namespace furrow::cli
