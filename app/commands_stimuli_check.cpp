// natlab stimuli check: runs in natlab itself (no model, no libtorch; app/dispatch.hpp) and is
// also listed by natlab-model's `stimuli --help` beside `stimuli build`.
#include <filesystem>
#include <iostream>

#include "app/cli_options.hpp"
#include "app/commands.hpp"
#include "core/output_file.hpp"
#include "stimuli/stimulus_check.hpp"

namespace natlab::cli {

void add_stimuli_check_command(CLI::App& stimuli) {
  struct CheckArgs {
    std::string set, out, dataset;
    StimulusCheckOptions options;
    bool no_control = false;
  };
  auto a = std::make_shared<CheckArgs>();
  auto* check = stimuli.add_subcommand(
      "check",
      "Can the categories of a stimulus set be told apart? Measures every stimulus (bone-length "
      "variation, root path, travel direction, foot contact and height, speed/acceleration/jerk, "
      "spectral shares, joint angles, odd/even-frame acceleration), runs a cross-validated "
      "logistic-regression two-sample test per pair of categories (Gen-Orig, Bln-Orig, Gen-Bln; "
      "AUC 0.5: indistinguishable) and the same test on two groups of real clips of the set's "
      "dataset as the control, and says which features give a category away. Writes "
      "SET/check.json (docs/stimulus-check.md).");
  check->add_option("set", a->set, "stimulus set folder (with manifest.json)")->required();
  check->add_option("--out,-o", a->out, "output file (default: SET/check.json)");
  check->add_option("--folds", a->options.test.folds, "cross-validation folds (default 5)")
      ->check(CLI::Range(2, 100));
  check
      ->add_option("--repeats", a->options.test.repeats,
                   "cross-validation repeats, each with reshuffled folds (default 10)")
      ->check(CLI::Range(1, 1000));
  add_seed_option(check, a->options.test.seed,
                  "seed of the folds, bootstrap and control (default 1)");
  check->add_option("--dataset", a->dataset,
                    "dataset of the control (default: the manifest's, else the default dataset)");
  check->add_flag("--no-control", a->no_control,
                  "skip the control (real clips against real clips)");
  check->callback([a] {
    a->options.dataset = a->dataset;
    a->options.control = !a->no_control;
    const std::string out =
        a->out.empty() ? (std::filesystem::path(a->set) / "check.json").string() : a->out;
    const std::string manifest = (std::filesystem::path(a->set) / "manifest.json").string();
    output::check_output_file(out, {{"manifest", manifest}});
    const nlohmann::json result = check_stimulus_set(a->set, a->options, &std::cout);
    output::write_text_atomically(out, result.dump(2) + "\n");
    std::cout << "\n" << check_summary(result) << "\nwrote " << out << "\n";
  });
}

}  // namespace natlab::cli
