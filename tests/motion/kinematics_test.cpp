// Forward kinematics: positions worked out by hand, and a second, independent computation
// (quaternions instead of matrices) on a real take.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "motion/bvh.hpp"
#include "motion/kinematics.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

const char* kArm =
    "HIERARCHY\n"
    "ROOT Root\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
    "Yrotation\n"
    " JOINT Elbow\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n"
    "  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\n"
    "MOTION\nFrames: 3\nFrame Time: 0.5\n"
    "0 0 0 0 0 0 0 0 0\n"     // rest pose
    "1 2 3 90 0 0 0 0 0\n"    // root moved and turned 90° about Z
    "0 0 0 90 0 0 90 0 0\n";  // and the elbow bent 90° about its X

void expect_at(const Motion& m, int f, int j, std::array<double, 3> want) {
  const float* p = m.at(f, j);
  EXPECT_NEAR(p[0], want[0], 1e-5) << "frame " << f << " joint " << j;
  EXPECT_NEAR(p[1], want[1], 1e-5) << "frame " << f << " joint " << j;
  EXPECT_NEAR(p[2], want[2], 1e-5) << "frame " << f << " joint " << j;
}

struct Quat {
  double w, x, y, z;
  Quat operator*(const Quat& o) const {
    return {w * o.w - x * o.x - y * o.y - z * o.z, w * o.x + x * o.w + y * o.z - z * o.y,
            w * o.y - x * o.z + y * o.w + z * o.x, w * o.z + x * o.y - y * o.x + z * o.w};
  }
  std::array<double, 3> rotate(std::array<double, 3> v) const {
    Quat p{0, v[0], v[1], v[2]}, c{w, -x, -y, -z};
    Quat r = (*this) * p * c;
    return {r.x, r.y, r.z};
  }
};

Quat axis_quat(BvhChannel ch, double degrees) {
  double h = degrees * M_PI / 360.0, s = std::sin(h), c = std::cos(h);
  if (ch == BvhChannel::Xrotation) return {c, s, 0, 0};
  if (ch == BvhChannel::Yrotation) return {c, 0, s, 0};
  return {c, 0, 0, s};
}

// Recursive, quaternion-based FK of one joint: shares no code with forward_kinematics().
std::array<double, 3> quat_position(const BvhClip& clip, int f, int j, Quat& rotation_out) {
  const BvhJoint& joint = clip.joints[static_cast<std::size_t>(j)];
  std::array<double, 3> t{joint.offset.x, joint.offset.y, joint.offset.z};
  Quat q{1, 0, 0, 0};
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    double v = clip.frame(f)[joint.first_channel + static_cast<int>(c)];
    switch (joint.channels[c]) {
      case BvhChannel::Xposition: t[0] = v; break;
      case BvhChannel::Yposition: t[1] = v; break;
      case BvhChannel::Zposition: t[2] = v; break;
      default: q = q * axis_quat(joint.channels[c], v);
    }
  }
  if (joint.parent < 0) {
    rotation_out = q;
    return t;
  }
  Quat parent_rotation{1, 0, 0, 0};
  auto base = quat_position(clip, f, joint.parent, parent_rotation);
  auto d = parent_rotation.rotate(t);
  rotation_out = parent_rotation * q;
  return {base[0] + d[0], base[1] + d[1], base[2] + d[2]};
}

}  // namespace

TEST(ForwardKinematics, MatchesHandWorkedPositions) {
  Motion m = forward_kinematics(parse_bvh(kArm, "arm.bvh"));
  ASSERT_EQ(m.joints, 3);
  ASSERT_EQ(m.frames, 3);
  EXPECT_DOUBLE_EQ(m.fps, 2.0);
  expect_at(m, 0, 0, {0, 0, 0});
  expect_at(m, 0, 1, {0, 10, 0});
  expect_at(m, 0, 2, {0, 15, 0});
  // Rz(90) maps +Y to -X.
  expect_at(m, 1, 0, {1, 2, 3});
  expect_at(m, 1, 1, {-9, 2, 3});
  expect_at(m, 1, 2, {-14, 2, 3});
  // Elbow Rx(90) turns the forearm (0,5,0) to (0,0,5); the root's Rz(90) leaves +Z alone.
  expect_at(m, 2, 1, {-10, 0, 0});
  expect_at(m, 2, 2, {-10, 0, 5});
}

TEST(ForwardKinematics, ChannelOrderIsIntrinsicInFileOrder) {
  // "Zrotation Xrotation" = Rz · Rx; the same angles in the other order give another pose.
  std::string zx = kArm, xz = kArm;
  xz.replace(xz.find("Zrotation Xrotation Yrotation"), 29, "Xrotation Zrotation Yrotation");
  const std::string row = "0 0 0 90 90 0 0 0 0\n";
  zx.replace(zx.find("Frames: 3"), 9, "Frames: 1");
  xz.replace(xz.find("Frames: 3"), 9, "Frames: 1");
  zx = zx.substr(0, zx.find("0.5\n") + 4) + row;
  xz = xz.substr(0, xz.find("0.5\n") + 4) + row;
  Motion a = forward_kinematics(parse_bvh(zx, "zx.bvh"));
  Motion b = forward_kinematics(parse_bvh(xz, "xz.bvh"));
  // Rz(90)·Rx(90)·(0,10,0) = Rz(90)·(0,0,10) = (0,0,10); Rx(90)·Rz(90)·(0,10,0) = Rx(90)·(-10,0,0).
  expect_at(a, 0, 1, {0, 0, 10});
  expect_at(b, 0, 1, {-10, 0, 0});
}

TEST(ForwardKinematics, AgreesWithQuaternionComputationOnRealTakes) {
  for (const char* name :
       {"bvh/bandai-namco/dataset-1/dataset-1_kick_normal_001.bvh", "bvh/cmu-cc-rig/002_03.bvh"}) {
    BvhClip clip = load_bvh(test::fixture(name));
    Motion m = forward_kinematics(clip);
    double worst = 0;
    for (int f = 0; f < clip.frames; f += 7)
      for (int j = 0; j < m.joints; ++j) {
        Quat q{1, 0, 0, 0};
        auto p = quat_position(clip, f, j, q);
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::abs(p[static_cast<std::size_t>(c)] - m.at(f, j)[c]));
      }
    EXPECT_LT(worst, 1e-3) << name << " (file units, cm)";  // float32 storage of ~500 cm values
  }
}
