#pragma once
// Training datasets: windows of the joint-position representation (N × T × D float32) with
// labels, a stratified test split, normalisation statistics and provenance.
//
// On disk a dataset is one NumPy .npz archive (format "natlab-dataset"), readable without
// natlab (docs/dataset-format.md has the few lines of numpy):
//   z = numpy.load("data/bandai-namco.npz"); meta = json.loads(z["meta.json"])
// Members: labels (N,) i4, split (N,) u1 (0 train, 1 test), origins (N,3) f4 (start x, z,
// heading of each clip, for decoding to the source placement), mean (D,) f4 and std (D,) f4 of
// the training part, meta.json, and the clips: version 1 stores them as clips (N,T,D) f4;
// version 2, for clips on the --quantize grid, as integer codes (motion/clip_codes.hpp), three
// times smaller and decoded bit for bit.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/representation.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

inline constexpr const char* kDatasetFormat = "natlab-dataset";
inline constexpr int kDatasetVersion = 2;  // the newest; load_dataset reads 1 and 2

struct ClipProvenance {
  int source = 0;          // index into Dataset::sources
  int start = 0, end = 0;  // frame range of the take at 60 fps, [start, end)
  bool padded = false;     // the take was shorter than a window
};

struct Dataset {
  int window = 240;
  int dims = kRepresentationDims;
  double fps = 60.0;
  Skeleton skeleton = standard_skeleton();
  std::vector<float> clips;          // N × window × dims
  std::vector<std::int32_t> labels;  // N, indices into label_names
  std::vector<std::string> label_names;
  std::vector<std::uint8_t> is_test;       // N
  std::vector<float> origins;              // N × 3: RootState x, z, heading
  std::vector<float> mean, std;            // dims, of the training part
  std::vector<std::string> sources;        // take files, relative to the build's input roots
  std::vector<ClipProvenance> provenance;  // N
  nlohmann::json build;                    // how it was built: inputs, joint map, seed, version
  int file_version = 0;                    // format version of the file it was loaded from; 0: none

  int size() const { return static_cast<int>(labels.size()); }
  std::size_t clip_floats() const {
    return static_cast<std::size_t>(window) * static_cast<std::size_t>(dims);
  }
  const float* clip(int i) const {
    return clips.data() + static_cast<std::size_t>(i) * clip_floats();
  }
  RootState origin(int i) const;
  std::vector<int> indices(bool test) const;  // clip indices of one split
  // A short stable hash of clips, labels and split, so a model can check it was trained on this.
  std::string fingerprint() const;
};

// Writes `path` (under a temporary name, then renamed) and returns the format version written:
// `version` 1 (float32 clips) or 2 (integer codes; an error when a clip value is off the
// --quantize grid); 0 picks 2 for a dataset built with --quantize whose clips are all on the
// grid, else 1.
int save_dataset(const std::string& path, const Dataset& dataset, bool compress = true,
                 int version = 0);
Dataset load_dataset(const std::string& path);

// Per-channel mean and standard deviation over all frames of the training clips. A channel that
// never varies (the root's own body-local x and z) gets std 0: normalised it is 0, and
// un-normalised it is its mean exactly, whatever the network outputs there (std 1 would let
// the decoder's noise through as metres of spurious hip motion).
void compute_normalisation(Dataset& dataset);

// The clip played backwards, re-encoded so its velocities are those of the reversed motion
// (time-reversal augmentation of SPEC §1).
// The clip mirrored left–right (the body's sagittal plane): left and right joints swap, body-
// local x and the sideways root velocity change sign, and so does the turning rate.
std::vector<float> mirrored_clip(const float* clip, int window);

std::vector<float> time_reversed_clip(const float* clip, int window, const RootState& origin,
                                      double fps);

}  // namespace natlab

namespace natlab {
// The human-readable summary `natlab dataset info` prints: clips per class and split,
// durations, and per-joint channel statistics of the training part.
std::string describe_dataset(const Dataset& dataset);
}  // namespace natlab
