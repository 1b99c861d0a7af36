// natlab demo: the main job on the shipped data — grows as the pipeline does.
#include <filesystem>
#include <iostream>

#include "app/commands.hpp"
#include "core/paths.hpp"
#include "generator/dataset_builder.hpp"

namespace natlab::cli {

void add_demo_command(CLI::App& app) {
  auto out = std::make_shared<std::string>("out/demo");
  auto* demo = app.add_subcommand("demo", "Run the pipeline on the shipped data: build a dataset from the BVH fixtures "
                                          "and summarise the default dataset");
  demo->add_option("--out", *out, "folder for the demo's outputs");
  demo->callback([out] {
    std::filesystem::create_directories(*out);
    std::string fixtures = paths::home() + "/tests/data/bvh";
    std::cout << "== 1. dataset from the BVH fixtures in " << fixtures << "\n";
    DatasetBuildOptions options;
    Dataset small = build_dataset({fixtures + "/bandai-namco"}, options);
    std::string small_path = *out + "/fixtures.npz";
    save_dataset(small_path, small);
    std::cout << "wrote " << small_path << "\n" << describe_dataset(small) << "\n";
    std::cout << "== 2. the default dataset (" << paths::default_dataset() << ")\n";
    std::cout << describe_dataset(load_dataset(paths::default_dataset()));
  });
}

}  // namespace natlab::cli
