// The D = 66 joint-position representation and its inverse.
#include <gtest/gtest.h>

#include <cmath>

#include "motion/import.hpp"
#include "motion/representation.hpp"
#include "motion/skeleton.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

double max_distance(const Motion& a, const Motion& b) {
  double worst = 0;
  for (int f = 0; f < a.frames; ++f)
    for (int j = 0; j < a.joints; ++j)
      worst = std::max(worst, (a.position(f, j) - b.position(f, j)).norm());
  return worst;
}

Motion walk() {
  return import_bvh(test::fixture("bvh/bandai-namco/dataset-2/dataset-2_walk_normal_001.bvh"));
}

}  // namespace

TEST(Representation, RealTakeRoundTripsWithinOneMillimetre) {
  for (const char* name : {"bvh/bandai-namco/dataset-2/dataset-2_walk_normal_001.bvh",
                           "bvh/bandai-namco/dataset-1/dataset-1_kick_normal_001.bvh"}) {
    Motion m = import_bvh(test::fixture(name));
    EncodedMotion enc = encode_motion(m);
    ASSERT_EQ(enc.count(), m.frames);
    Motion back = decode_motion(enc.frames.data(), enc.count(), m.fps, enc.start);
    EXPECT_LT(max_distance(m, back), 1e-3) << name << ", " << m.frames << " frames";
  }
}

TEST(Representation, LocalChannelsIgnoreWhereTheBodyIsAndWhichWayItFaces) {
  Motion m = walk();
  Motion moved = m;
  double a = 1.1, c = std::cos(a), s = std::sin(a);
  for (int f = 0; f < m.frames; ++f)
    for (int j = 0; j < m.joints; ++j) {
      Vec3 p = m.position(f, j);
      moved.set(f, j, {c * p.x + s * p.z + 3.0, p.y, -s * p.x + c * p.z - 2.0});
    }
  EncodedMotion e1 = encode_motion(m), e2 = encode_motion(moved);
  for (std::size_t i = 0; i < e1.frames.size(); ++i)
    ASSERT_NEAR(e1.frames[i], e2.frames[i], 2e-5) << "channel " << i % 66;
  EXPECT_NEAR(std::remainder(e2.start.heading - e1.start.heading - a, 2 * M_PI), 0.0, 1e-6);
}

TEST(Representation, RootIsAtTheOriginFacingForwardAndWalkingForward) {
  Motion m = walk();
  EncodedMotion enc = encode_motion(m);
  double forward = 0;
  for (int f = 0; f < enc.count(); ++f) {
    const float* row = &enc.frames[static_cast<std::size_t>(f) * 66];
    ASSERT_FLOAT_EQ(row[0], 0.0f);  // Hips local x
    ASSERT_FLOAT_EQ(row[2], 0.0f);  // Hips local z
    forward += row[64];
  }
  // A walk goes forward (+z in the body frame) at roughly 1–1.6 m/s.
  double speed = forward / enc.count() * 60.0;
  EXPECT_GT(speed, 0.7);
  EXPECT_LT(speed, 2.0);
  // The left hip is on the body's +x side.
  EXPECT_GT(enc.frames[3 * joint::LeftUpLeg], 0.0f);
}

TEST(Representation, DecodeStartsFromTheGivenPlacement) {
  Motion m = walk();
  EncodedMotion enc = encode_motion(m);
  Motion at_origin = decode_motion(enc.frames.data(), enc.count(), 60, {});
  EXPECT_NEAR(at_origin.position(0, joint::Hips).x, 0.0, 1e-6);
  EXPECT_NEAR(at_origin.position(0, joint::Hips).z, 0.0, 1e-6);
  EXPECT_NEAR(at_origin.position(0, joint::Hips).y, m.position(0, joint::Hips).y, 1e-6);
}
