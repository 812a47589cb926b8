#pragma once
#include <CLI/CLI.hpp>

namespace furrow::cli {
void add_tension_command(CLI::App& app);
void add_viz_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_texture_commands(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_detect_command(CLI::App& app);
void add_model_commands(CLI::App& app);
void add_clean_command(CLI::App& app);
void add_maps_commands(CLI::App& app);
void add_procedural_command(CLI::App& app);
void add_subdivide_command(CLI::App& app);
void add_fit_command(CLI::App& app);
void add_fit_expressions_command(CLI::App& app);
/// `furrow make-synthetic-scans`: labelled synthetic expression scans of a fitted identity.
void add_synthetic_scans_command(CLI::App& app);
/// `furrow build-identity`: fit, fit-expressions and build-maps as one resumable run.
void add_build_identity_command(CLI::App& app);
void add_render_command(CLI::App& app);
/// `furrow dataset` and `furrow check`.
void add_dataset_commands(CLI::App& app);
/// `furrow viz dataset`, added to the `viz` command.
void add_viz_dataset_command(CLI::App& viz);
/// `furrow eval wrinkles`, added to the `eval` command.
void add_eval_wrinkles_command(CLI::App& eval);
/// `furrow viz maps`, added to the `viz` command.
void add_viz_maps_command(CLI::App& viz);
}  // namespace furrow::cli
