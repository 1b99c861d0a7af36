#pragma once
// BVH import: the raw contents of a .bvh file (hierarchy + channel values), as written.
// parse_bvh validates everything it reads and throws natlab::Error("file:line: ...") on
// anything malformed; it never returns half a clip.
#include <string>
#include <string_view>
#include <vector>

#include "motion/skeleton.hpp"
#include "motion/vec3.hpp"

namespace natlab {

enum class BvhChannel { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

struct BvhJoint {
  std::string name;  // End Sites are named "<parent>_End"
  int parent = -1;   // index into BvhClip::joints, parents first
  Vec3 offset;       // rest offset from the parent, file units
  std::vector<BvhChannel> channels;
  int first_channel = 0;  // column of channels[0] in a frame row
  bool end_site = false;
};

struct BvhClip {
  std::string source;  // file name, for messages
  std::vector<BvhJoint> joints;
  int frames = 0;
  double frame_time = 0;  // seconds
  int channels_per_frame = 0;
  std::vector<double> values;  // frames × channels_per_frame, row-major

  double fps() const { return 1.0 / frame_time; }
  const double* frame(int f) const {
    return &values[static_cast<std::size_t>(f) * channels_per_frame];
  }
  Skeleton skeleton() const;
};

BvhClip parse_bvh(std::string_view text, const std::string& source);
BvhClip load_bvh(const std::string& path);

}  // namespace natlab
