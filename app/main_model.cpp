// natlab-model: the natlab commands that load a model, and so libtorch, with `stimuli build`
// (commands_stimuli.cpp). natlab runs it with the user's argv (app/dispatch.hpp).
#include "app/commands.hpp"
#include "app/dispatch.hpp"

int main(int argc, char** argv) {
  return natlab::cli::helper_main(
      "natlab-model",
      {{"model", natlab::cli::add_model_commands}, {"stimuli", natlab::cli::add_stimuli_commands}},
      argc, argv);
}
