#pragma once
// Each area of natlab registers its subcommands on the root CLI11 app.
// A command's callback throws natlab::Error on bad input; main() prints it and exits 1.
#include <CLI/CLI.hpp>

namespace natlab::cli {

void add_dataset_commands(CLI::App& app);   // dataset build, dataset info
void add_model_commands(CLI::App& app);     // train, sample, encode, interpolate, evaluate
void add_run_command(CLI::App& app);        // run (the study app)
void add_demo_command(CLI::App& app);       // demo
void add_analysis_commands(CLI::App& app);  // analyze, stats
void add_power_command(CLI::App& app);      // power (planning a study by simulation)
void add_stimuli_commands(CLI::App& app);   // stimuli build
void add_render_commands(CLI::App& app);    // render, figure
void add_export_commands(CLI::App& app);    // export web (the online study)

// stimuli check, added to an app's `stimuli` subcommand: natlab-model's beside build, and natlab's
// own for `natlab stimuli check` (no model, so natlab runs it without libtorch).
void add_stimuli_check_command(CLI::App& stimuli);

// natlab figure: MOTION and training in natlab-study (commands_figure.cpp, added by
// add_render_commands); latent and trajectory in natlab-model (commands_model_figures.cpp).
void add_figure_commands(CLI::App& app);
void add_model_figure_commands(CLI::App& app);

}  // namespace natlab::cli
