// The furrow command-line tool. Each command prints one `error: ...` line and exits 1 on bad input,
// 2 on I/O failure; outputs are written to temporary files and renamed.
#include "commands.h"

#include <furrow/core/error.h>

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"furrow: expression-driven skin wrinkles from mesh tension"};
  app.set_version_flag("--version", std::string("furrow ") + FURROW_VERSION);
  app.require_subcommand(1);
  furrow::cli::add_tension_command(app);
  furrow::cli::add_viz_command(app);
  furrow::cli::add_demo_command(app);
  furrow::cli::add_texture_commands(app);
  furrow::cli::add_eval_command(app);
  furrow::cli::add_detect_command(app);
  furrow::cli::add_model_commands(app);
  furrow::cli::add_clean_command(app);
  furrow::cli::add_maps_commands(app);
  furrow::cli::add_procedural_command(app);
  furrow::cli::add_subdivide_command(app);
  furrow::cli::add_fit_command(app);
  furrow::cli::add_fit_expressions_command(app);
  furrow::cli::add_synthetic_scans_command(app);
  furrow::cli::add_build_identity_command(app);
  furrow::cli::add_render_command(app);
  furrow::cli::add_dataset_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const furrow::InvalidInput& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const furrow::IoError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
