// natlab dataset build | info | convert
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>

#include "app/cli_options.hpp"
#include "app/commands.hpp"
#include "app/progress.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/paths.hpp"
#include "motion/dataset_builder.hpp"

namespace natlab::cli {
namespace {

// A built-in joint map name or a path to a joint map file.
JointMap resolve_joint_map(const std::string& name_or_path) {
  for (const auto& m : builtin_joint_maps())
    if (m.name == name_or_path) return m;
  return load_joint_map(name_or_path);
}

}  // namespace

void add_dataset_commands(CLI::App& app) {
  auto* dataset =
      app.add_subcommand("dataset", "Build and inspect training datasets of motion clips");
  dataset->require_subcommand(1);

  struct BuildArgs {
    std::vector<std::string> inputs;
    std::string out, joint_map, label = "auto", label_regex, split_by = "take",
                                bone_lengths = "standard";
    double test_fraction = 0.1;
    std::uint64_t seed = 1;
    int window = 240, hop = 120;
    unsigned threads = 0;
    bool store = false, quantize = false;
    std::string resampling = "lanczos";
  };
  auto args = std::make_shared<BuildArgs>();
  auto* build = dataset->add_subcommand(
      "build",
      "Turn BVH takes into a dataset: import (any rig, via a joint map), retarget to the 21-joint "
      "standard skeleton "
      "in metres with the standard character's bone lengths, resample to 60 fps, cut 240-frame "
      "windows with hop 120, encode (D = 66), label, split 10 % of each "
      "class's takes for testing, and store normalisation statistics. Writes one .npz readable by "
      "numpy.");
  build->add_option("inputs", args->inputs, "BVH files or folders (searched recursively)")
      ->required();
  build
      ->add_option("--out,-o", args->out,
                   "output dataset file (.npz; written under a temporary name, then renamed; "
                   "never one of the inputs)")
      ->required();
  build->add_option(
      "--joint-map", args->joint_map,
      "built-in map (bandai-namco, cmu) or a joint map .toml file; default: detect a built-in map");
  build
      ->add_option("--label", args->label, "label rule: auto, bandai-json, filename, regex, folder")
      ->check(CLI::IsMember({"auto", "bandai-json", "filename", "regex", "folder"}));
  build->add_option("--label-regex", args->label_regex,
                    "with --label regex: pattern whose first group is the label");
  build
      ->add_option("--test-fraction", args->test_fraction,
                   "fraction of each class set aside for testing")
      ->check(CLI::Range(0.0, 0.99));
  build
      ->add_option("--split-by", args->split_by,
                   "take: whole takes go to the test split (default; honest test figures); clip: "
                   "the thesis's rule")
      ->check(CLI::IsMember({"take", "clip"}));
  build
      ->add_option("--bone-lengths", args->bone_lengths,
                   "standard: conform every take to the standard character (default); source: keep "
                   "each performer's")
      ->check(CLI::IsMember({"standard", "source"}));
  build
      ->add_option("--resample", args->resampling,
                   "interpolant to 60 fps: lanczos (default; smooth, band-limited), cubic "
                   "(Catmull-Rom) or linear (in-between frames without acceleration)")
      ->check(CLI::IsMember({"lanczos", "cubic", "linear"}));
  add_seed_option(build, args->seed, "seed of the test split (0..2^64-1)");
  build->add_option("--window", args->window, "clip length in frames")->check(CLI::PositiveNumber);
  build->add_option("--hop", args->hop, "frames between window starts")->check(CLI::PositiveNumber);
  build->add_option("--threads", args->threads, "import threads (default: all cores)");
  build->add_flag(
      "--quantize", args->quantize,
      "round values to a binary grid (0.24 mm) so the compressed file is half the size");
  build->add_flag("--store", args->store, "write the .npz uncompressed (faster, larger)");
  build->callback([args] {
    // Outputs never destroy inputs: --out is none of the inputs, the takes found in them or the
    // joint map, and no device, fifo or folder; checked before the import.
    std::vector<output::Input> inputs;
    for (const auto& in : args->inputs) inputs.push_back({"BVH", in});
    for (const auto& f : collect_bvh_files(args->inputs)) inputs.push_back({"BVH", f});
    if (!args->joint_map.empty()) inputs.push_back({"--joint-map", args->joint_map});
    output::check_output_file(args->out, inputs);
    DatasetBuildOptions options;
    options.window = {args->window, args->hop};
    options.label = {args->label, args->label_regex};
    if (args->label == "regex" && args->label_regex.empty())
      throw Error("--label regex needs --label-regex PATTERN");
    options.test_fraction = args->test_fraction;
    options.seed = args->seed;
    options.split_by = args->split_by;
    if (args->bone_lengths == "source") options.import.reference.reset();
    options.import.resampling = parse_interpolation(args->resampling);
    options.threads = args->threads;
    options.quantize = args->quantize;
    if (!args->joint_map.empty()) options.import.joint_map = resolve_joint_map(args->joint_map);
    std::optional<ProgressBar> bar;  // made on the first report, which carries the number of takes
    options.progress = [&bar](int done, int total) {
      if (!bar) bar.emplace("importing takes", total);
      bar->update(done);
    };
    Dataset ds = build_dataset(args->inputs, options);
    if (bar) bar->finish();
    ds.file_version = save_dataset(args->out, ds, !args->store);
    std::cout << "wrote " << args->out << "\n\n" << describe_dataset(ds);
  });

  auto info_path = std::make_shared<std::string>();
  auto* info = dataset->add_subcommand(
      "info", "Print clips per class and split, durations and channel statistics");
  info->add_option("file", *info_path, "dataset file (default: the shipped Bandai Namco dataset)");
  info->callback([info_path] {
    std::string path = info_path->empty() ? paths::default_dataset() : *info_path;
    std::cout << path << "\n" << describe_dataset(load_dataset(path));
  });

  struct ConvertArgs {
    std::string in, out;
    int version = kDatasetVersion;
    bool store = false;
  };
  auto cargs = std::make_shared<ConvertArgs>();
  auto* convert = dataset->add_subcommand(
      "convert",
      "Write a dataset in another format version, values unchanged (checked: the file written is "
      "read back and must give the same clips, labels, split and statistics bit for bit). "
      "Version 2 stores quantised clips (dataset build --quantize) as integer codes, about a "
      "third of version 1; version 1 (float32 clips) is for readers that know only version 1.");
  convert->add_option("file", cargs->in, "dataset file to read (version 1 or 2)")->required();
  convert
      ->add_option("--out,-o", cargs->out,
                   "output dataset file (.npz; written under a temporary name, then renamed; "
                   "never the input)")
      ->required();
  convert->add_option("--version", cargs->version, "format version to write")
      ->check(CLI::IsMember({1, 2}));
  convert->add_flag("--store", cargs->store, "write the .npz uncompressed (faster, larger)");
  convert->callback([cargs] {
    output::check_output_file(cargs->out, {{"dataset", cargs->in}});
    const Dataset ds = load_dataset(cargs->in);
    save_dataset(cargs->out, ds, !cargs->store, cargs->version);
    const Dataset back = load_dataset(cargs->out);
    auto same_bytes = [](const auto& a, const auto& b) {
      return a.size() == b.size() &&
             (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof a[0]) == 0);
    };
    // Bytes, not values: -0.0 == 0.0, but the fingerprint hashes the bytes.
    if (!same_bytes(back.clips, ds.clips) || !same_bytes(back.labels, ds.labels) ||
        !same_bytes(back.is_test, ds.is_test) || !same_bytes(back.origins, ds.origins) ||
        !same_bytes(back.mean, ds.mean) || !same_bytes(back.std, ds.std) ||
        back.fingerprint() != ds.fingerprint()) {
      std::filesystem::remove(cargs->out);
      throw Error(cargs->out + ": the converted file does not read back as " + cargs->in +
                  " (removed); please report this");
    }
    std::error_code ec;
    const auto size_in = std::filesystem::file_size(cargs->in, ec),
               size_out = std::filesystem::file_size(cargs->out, ec);
    char line[160];
    std::snprintf(line, sizeof line, "format version %d, %.1f MB (the input: version %d, %.1f MB)",
                  back.file_version, static_cast<double>(size_out) / 1e6, ds.file_version,
                  static_cast<double>(size_in) / 1e6);
    std::cout << "wrote " << cargs->out << ": " << line << "; fingerprint " << ds.fingerprint()
              << " unchanged\n";
  });
}

}  // namespace natlab::cli
