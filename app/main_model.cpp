// natlab-model: the natlab commands that load a model, and so libtorch, with `stimuli build`
// (commands_stimuli.cpp) and the model's figures (commands_model_figures.cpp). natlab runs it
// with the user's argv (app/dispatch.hpp).
#include "app/commands.hpp"
#include "app/dispatch.hpp"

int main(int argc, char** argv) {
  return natlab::cli::helper_main(
      "natlab-model",
      {{"model", natlab::cli::add_model_commands},
       {"stimuli", natlab::cli::add_stimuli_commands},
       // Not listed in natlab's table: natlab-study's `figure` hands these over (dispatch.hpp).
       {"", natlab::cli::add_model_figure_commands}},
      argc, argv);
}
