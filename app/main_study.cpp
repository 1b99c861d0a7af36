// natlab-study: `natlab run`, the study app (SDL2, OpenGL, video decoding), and `natlab render`
// and `figure` (OpenGL, video, cairo). natlab runs it with the user's argv (app/dispatch.hpp).
#include "app/commands.hpp"
#include "app/dispatch.hpp"

int main(int argc, char** argv) {
  return natlab::cli::helper_main(
      "natlab-study",
      {{"study", natlab::cli::add_run_command}, {"render", natlab::cli::add_render_commands}}, argc,
      argv);
}
