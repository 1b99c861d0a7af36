#pragma once
// What natlab-study's `figure` (commands_figure.cpp) and natlab-model's model figures
// (commands_model_figures.cpp) share.
#include <CLI/CLI.hpp>

namespace natlab::cli {

// --png-scale of these figures: PNG pixels per point.
inline void add_png_scale_option(CLI::App* cmd, double& scale) {
  cmd->add_option("--png-scale", scale, "PNG pixels per point (default 3, about 216 dpi)")
      ->check(CLI::Range(0.5, 10.0));
}

// The figures that run a model: natlab-model has them, natlab-study's `figure` lists them and
// hands them over.
struct ModelFigureCommand {
  const char* name;
  const char* description;
};
inline constexpr ModelFigureCommand model_figure_commands[] = {
    {"latent",
     "PCA and t-SNE of the test clips' latent means, by class, with Gen samples (the model's "
     "prior) overlaid"},
    {"trajectory",
     "Joints of a test clip over time (x, y, z), the clip against its reconstruction"}};

}  // namespace natlab::cli
