// natlab: psychophysics of the naturalness of human motion, from motion capture to report.
#include <iostream>

#include "app/commands.hpp"
#include "core/build_info.hpp"
#include "core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"natlab: naturalness studies of human motion — datasets, a generative model, stimuli, "
               "a study app and its statistics"};
  app.set_version_flag("--version", natlab::build_info::version);
  app.require_subcommand(1);

  natlab::cli::add_dataset_commands(app);
  natlab::cli::add_model_commands(app);
  natlab::cli::add_run_command(app);
  natlab::cli::add_analysis_commands(app);
  natlab::cli::add_stimuli_commands(app);
  natlab::cli::add_demo_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const natlab::Error& e) {
    std::cerr << "natlab: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "natlab: unexpected error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
