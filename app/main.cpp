// natlab: psychophysics of the naturalness of human motion, from motion capture to report.
// The commands that need libtorch or the study app's libraries run in natlab-model and
// natlab-study (app/dispatch.hpp), so that these start without them.
#include "app/commands.hpp"
#include "app/dispatch.hpp"
#include "core/build_info.hpp"

int main(int argc, char** argv) {
  using namespace natlab::cli;
  if (const HelperCommand* c = find_helper_command(argc, argv))
    return exec_helper(c->program, argv);
  if (runs_in_natlab(argc, argv)) {  // stimuli check: natlab's own, under the helper's stimuli
    CLI::App app{kDescription};
    auto* stimuli = app.add_subcommand(
        "stimuli", "Build the stimulus sets of a study (Gen, Orig, Bln) and check them");
    stimuli->require_subcommand(1);
    add_stimuli_check_command(*stimuli);
    return run_app(app, argc, argv);
  }

  CLI::App app{kDescription};
  app.set_version_flag("--version", natlab::build_info::version);
  app.require_subcommand(1);
  add_dataset_commands(app);
  add_helper_commands(app, "model", argv);  // train, sample, encode, interpolate, evaluate
  add_helper_commands(app, "study", argv);  // run
  add_export_commands(app);                 // export web
  add_analysis_commands(app);
  add_power_command(app);
  add_helper_commands(app, "stimuli", argv);  // stimuli build
  add_helper_commands(app, "render", argv);   // render, figure
  add_demo_command(app);
  return run_app(app, argc, argv);
}
