#pragma once
// A motion as global joint positions: frames × joints × 3 floats, at a frame rate.
// For the standard skeleton the units are metres with Y up.
#include <cstddef>
#include <string>
#include <vector>

#include "motion/vec3.hpp"

namespace natlab {

struct Motion {
  double fps = 60.0;
  int frames = 0;
  int joints = 0;
  std::vector<float> xyz;  // frame-major: ((frame * joints) + joint) * 3 + axis

  Motion() = default;
  Motion(double fps_, int frames_, int joints_)
      : fps(fps_),
        frames(frames_),
        joints(joints_),
        xyz(static_cast<std::size_t>(frames_) * static_cast<std::size_t>(joints_) * 3, 0.0f) {}

  float* at(int frame, int joint) {
    return &xyz[(static_cast<std::size_t>(frame) * joints + joint) * 3];
  }
  const float* at(int frame, int joint) const {
    return &xyz[(static_cast<std::size_t>(frame) * joints + joint) * 3];
  }
  Vec3 position(int frame, int joint) const {
    const float* p = at(frame, joint);
    return {p[0], p[1], p[2]};
  }
  void set(int frame, int joint, const Vec3& v) {
    float* p = at(frame, joint);
    p[0] = static_cast<float>(v.x), p[1] = static_cast<float>(v.y), p[2] = static_cast<float>(v.z);
  }
  double duration() const { return frames / fps; }
};

}  // namespace natlab
