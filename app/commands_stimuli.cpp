// natlab stimuli build (runs in natlab-model: Gen needs the model); stimuli check beside it
// (commands_stimuli_check.cpp, which natlab runs itself)
#include <filesystem>
#include <iostream>
#include <optional>

#include "app/cli_options.hpp"
#include "app/commands.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/paths.hpp"
#include "generator/model.hpp"
#include "generator/protocol.hpp"
#include "generator/stimulus_set.hpp"

namespace natlab::cli {

namespace fs = std::filesystem;

void add_stimuli_commands(CLI::App& app) {
  // ---- natlab stimuli build ----
  auto* stimuli = app.add_subcommand(
      "stimuli", "Build the stimulus sets of a study (Gen, Orig, Bln) and check them");
  stimuli->require_subcommand(1);
  struct BuildArgs {
    std::string protocol, out;
    std::uint64_t seed = 0;
    bool force = false;
  };
  auto b = std::make_shared<BuildArgs>();
  auto* build =
      stimuli->add_subcommand("build",
                              "Build a protocol's stimulus set: Gen (model samples), Orig "
                              "(test-split clips), Bln (50/50 blends of Orig pairs). "
                              "Writes one motion .npy per stimulus (T x 21 x 3, metres, Y up, 60 "
                              "fps) and manifest.json, and prints the "
                              "per-category medians of the naturalness cues. The folder must be "
                              "new or empty; --force rebuilds a stimulus set "
                              "there (removing only the files its manifest names, inside the "
                              "folder) or writes into a folder that is not empty.");
  build
      ->add_option("protocol", b->protocol,
                   "protocol file (.toml), e.g. protocols/naturalness.toml")
      ->required();
  build->add_option("--out,-o", b->out, "output folder (new or empty)")->required();
  auto* seed_opt =
      add_seed_option(build, b->seed, "seed 0..2^64-1 (default: the protocol's stimuli.seed)");
  build->add_flag("--force", b->force,
                  "replace the stimulus set in --out (only the files its manifest names go), or "
                  "write into a folder "
                  "that is not empty");
  build->callback([b, seed_opt] {
    output::check_output_folder(b->out, b->force, "stimuli build",
                                output::StimulusSetFolder::replace_with_force,
                                {{"protocol", b->protocol}});
    Protocol protocol = load_protocol(b->protocol);
    const StimulusProtocol& sp = protocol.stimuli;
    std::uint64_t seed = seed_opt->count() ? b->seed : sp.seed;
    std::string dataset_path =
        sp.dataset.empty() ? paths::default_dataset() : protocol.resolve(sp.dataset);
    Dataset ds = load_dataset(dataset_path);
    std::optional<Model> model;
    std::string model_path = sp.model.empty() ? paths::default_model() : protocol.resolve(sp.model);
    if (sp.gen > 0) {
      if (!fs::exists(model_path))
        throw Error("no model at " + model_path + " for the " + std::to_string(sp.gen) +
                    " Gen stimuli: train one with `natlab train`, or set [stimuli.gen] count = 0");
      model = Model::load(model_path);
    }
    StimulusSources src{&ds, dataset_path, model ? &*model : nullptr, model_path};
    StimulusSet set = build_stimulus_set(protocol, src, seed);
    std::vector<output::Input> inputs{{"protocol", b->protocol}, {"dataset", dataset_path}};
    if (model) inputs.push_back({"model", model_path});
    write_stimulus_set(set, b->out, b->force, inputs);
    // The protocol beside the set (render reads its [render] table); it may already be that file.
    const std::string copy = (fs::path(b->out) / "protocol.toml").string();
    if (!output::same_file(b->protocol, copy)) {
      output::check_output_file(copy, {}, "the protocol copy");
      output::write_atomically(copy, [&](const std::string& tmp) {
        std::error_code ec;
        fs::copy_file(b->protocol, tmp, fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error("cannot copy the protocol into " + b->out + ": " + ec.message());
      });
    }
    std::cout << "wrote " << set.stimuli.size() << " stimuli (Gen " << sp.gen << ", Orig "
              << sp.orig << ", Bln " << sp.bln << ", seed " << seed << ") and manifest.json to "
              << b->out << "\n\n"
              << "naturalness cues, per-category medians:\n"
              << describe_cues(set);
  });

  // ---- natlab stimuli check (natlab runs it itself: app/dispatch.hpp) ----
  add_stimuli_check_command(*stimuli);
}

}  // namespace natlab::cli
