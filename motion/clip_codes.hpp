#pragma once
// Clips as integer codes (dataset format version 2, docs/dataset-format.md). `--quantize` puts
// every clip value on a binary grid (joint positions: multiples of 2^-12 m; root velocities:
// 2^-20 per frame), so each value is an integer code times its channel's step. Version 2 stores,
// per clip and channel, the second differences of the codes along time: smooth motion makes them
// small, so deflate packs them to about a third of the float32 clips. A code cannot tell -0.0
// from +0.0 (rounding gives both), so the places of -0.0 are stored too, and decoding gives the
// float32 clips back bit for bit: same values, same fingerprint.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/npy.hpp"

namespace natlab {

// The `--quantize` grid: channels below kFirstVelocityChannel are joint positions (metres),
// the rest root velocities (metres or radians per frame).
inline constexpr int kFirstVelocityChannel = 63;
inline constexpr int kPositionStepLog2 = -12, kVelocityStepLog2 = -20;
double quantize_step(int channel);

// Decoded codes stay within ±2^24, where every code times a power-of-two step is an exact
// float32, so numpy's and natlab's decoding agree to the bit.
inline constexpr std::int64_t kMaxClipCode = std::int64_t{1} << 24;

// The members of a version-2 file that hold the clips.
inline constexpr const char* kPositionCodesMember = "position_codes";
inline constexpr const char* kVelocityCodesMember = "velocity_codes";
inline constexpr const char* kNegativeZerosMember = "negative_zeros";

struct ClipCodes {
  // Second differences along time of the codes, N × channels × T (clip, channel, frame):
  // z[0] = k[0], z[1] = k[1] − 2·k[0], z[t] = k[t] − 2·k[t−1] + k[t−2], so k is the cumulative
  // sum of the cumulative sum of z. int16 where every value fits, else int32.
  npy::Array positions;   // channels 0 … 62
  npy::Array velocities;  // channels 63 … 65
  // int64 flat indices into the clips (N × T × D, C order) of the values that are -0.0.
  npy::Array negative_zeros;
  double position_step = 0, velocity_step = 0;  // powers of two
};

// The codes of `clips` (N × window × dims float32, dims = kRepresentationDims), or nothing when a
// value is not on the grid (a dataset built without --quantize); `off_grid`, when given, then
// says which value, e.g. "value 0.1234 at [3, 17, 5]" (clip, frame, channel).
std::optional<ClipCodes> encode_clip_codes(const std::vector<float>& clips, int n, int window,
                                           int dims, std::string* off_grid = nullptr);

// The float32 clips back (N × window × dims), from members of the shapes above (load_dataset
// checks them first). Checks dtypes, steps, every decoded code and every -0.0 index; errors
// start with `what` (the file) and name the member and the place.
std::vector<float> decode_clip_codes(const ClipCodes& codes, int n, int window, int dims,
                                     const std::string& what);

}  // namespace natlab
