#include "motion/kinematics.hpp"

namespace natlab {

Mat3 local_rotation(const BvhJoint& joint, const double* frame_values) {
  Mat3 r;
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    double v = frame_values[joint.first_channel + static_cast<int>(c)];
    switch (joint.channels[c]) {
      case BvhChannel::Xrotation: r = r * axis_rotation(0, v); break;
      case BvhChannel::Yrotation: r = r * axis_rotation(1, v); break;
      case BvhChannel::Zrotation: r = r * axis_rotation(2, v); break;
      default: break;
    }
  }
  return r;
}

namespace {
Vec3 local_translation(const BvhJoint& joint, const double* frame_values) {
  Vec3 t = joint.offset;
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    double v = frame_values[joint.first_channel + static_cast<int>(c)];
    switch (joint.channels[c]) {
      case BvhChannel::Xposition: t.x = v; break;
      case BvhChannel::Yposition: t.y = v; break;
      case BvhChannel::Zposition: t.z = v; break;
      default: break;
    }
  }
  return t;
}
}  // namespace

Motion forward_kinematics(const BvhClip& clip) {
  const int n = static_cast<int>(clip.joints.size());
  Motion motion(clip.fps(), clip.frames, n);
  std::vector<Mat3> rotation(static_cast<std::size_t>(n));
  std::vector<Vec3> position(static_cast<std::size_t>(n));
  for (int f = 0; f < clip.frames; ++f) {
    const double* values = clip.frame(f);
    for (int j = 0; j < n; ++j) {
      const BvhJoint& joint = clip.joints[static_cast<std::size_t>(j)];
      Vec3 t = local_translation(joint, values);
      Mat3 r = local_rotation(joint, values);
      auto uj = static_cast<std::size_t>(j);
      if (joint.parent < 0) {
        position[uj] = t;
        rotation[uj] = r;
      } else {
        auto up = static_cast<std::size_t>(joint.parent);
        position[uj] = position[up] + rotation[up] * t;
        rotation[uj] = rotation[up] * r;
      }
      motion.set(f, j, position[uj]);
    }
  }
  return motion;
}

}  // namespace natlab
