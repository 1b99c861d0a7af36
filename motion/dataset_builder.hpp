#pragma once
// Building a dataset from BVH takes: import each take (BVH → standard skeleton, 60 fps), cut
// it into windows, encode every window, label it, split 10 % per class for testing, and
// compute the normalisation statistics of the training part.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "motion/dataset.hpp"
#include "motion/import.hpp"
#include "motion/windowing.hpp"

namespace natlab {

// How a take gets its class label.
//   auto:     "bandai-json" when a .json with "content" sits beside the file, else the
//             Bandai file-name pattern, else the name of the take's folder
//   bandai-json: the "content" index of the JSON beside the take, named by the
//             content_label.txt of its folder ("dataset-1_walk" → "walk")
//   filename: the Bandai pattern dataset-N_{content}_{style}_{id}.bvh → content
//   regex:    the first capture group of `pattern` matched against the file name
//   folder:   the name of the folder holding the take
struct LabelRule {
  std::string kind = "auto";
  std::string pattern;
};

struct DatasetBuildOptions {
  WindowSpec window;
  ImportOptions import;
  LabelRule label;
  double test_fraction = 0.1;
  // "take": whole takes go to the test split (10 % of each class's takes), so test figures are
  // about motion the model never saw; "clip": 10 % of each class's clips (the thesis's rule;
  // neighbouring windows of one take can then land on both sides).
  std::string split_by = "take";
  std::uint64_t seed = 1;
  unsigned threads = 0;  // 0: all cores
  // Round stored values to a binary grid (positions 2^-12 m ≈ 0.24 mm, velocities 2^-20 per
  // frame) so a compressed file is about half the size; decoded clips stay within 0.5 mm.
  bool quantize = false;
  std::function<void(int done, int total)> progress;
};

// BVH files under the inputs (files as given; folders searched recursively), sorted.
std::vector<std::string> collect_bvh_files(const std::vector<std::string>& inputs);

std::string take_label(const std::string& bvh_path, const LabelRule& rule);

Dataset build_dataset(const std::vector<std::string>& inputs, const DatasetBuildOptions& options);

// Stratified test split: round(fraction · n) clips of each class, chosen by a seeded shuffle.
std::vector<std::uint8_t> stratified_split(const std::vector<std::int32_t>& labels, double fraction,
                                           std::uint64_t seed);

}  // namespace natlab
