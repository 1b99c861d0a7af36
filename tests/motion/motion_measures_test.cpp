// motion/motion_measures.hpp on constructed figures and point sets.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "motion/motion_measures.hpp"
#include "motion/skeleton.hpp"

namespace natlab {
namespace {

// A stick figure facing `heading` (0: +Z) whose hips move at `velocity` (x, z in m/s); when
// `stepping`, the feet lift in turn with a 1.1 s stride and swing along the travel.
Motion figure(double heading, double vx, double vz, bool stepping, int frames = 240) {
  Motion m(60.0, frames, joint::count);
  // Left is +X for a figure facing +Z (forward = across × up).
  const double lx = std::cos(heading), lz = -std::sin(heading);
  for (int f = 0; f < frames; ++f) {
    const double t = f / 60.0, phase = 2 * std::numbers::pi * t / 1.1;
    const double hx = vx * t, hz = vz * t;
    for (int j = 0; j < joint::count; ++j) m.set(f, j, {hx, 1.0, hz});
    auto side = [&](int j, double offset, double height, double lift = 0, double swing = 0) {
      m.set(f, j, {hx + offset * lx + swing * vx, height + lift, hz + offset * lz + swing * vz});
    };
    const double left_lift = stepping ? 0.06 * std::max(0.0, std::sin(phase)) : 0;
    const double right_lift = stepping ? 0.06 * std::max(0.0, -std::sin(phase)) : 0;
    const double swing = stepping ? 0.2 * std::sin(phase) : 0;
    side(joint::LeftUpLeg, 0.1, 1.0);
    side(joint::RightUpLeg, -0.1, 1.0);
    side(joint::LeftShoulder, 0.2, 1.45);
    side(joint::RightShoulder, -0.2, 1.45);
    side(joint::LeftFoot, 0.1, 0.08, left_lift, swing);
    side(joint::LeftToeBase, 0.1, 0.02, left_lift, swing);
    side(joint::RightFoot, -0.1, 0.08, right_lift, -swing);
    side(joint::RightToeBase, -0.1, 0.02, right_lift, -swing);
  }
  return m;
}

TEST(MotionMeasures, AFigureWalkingBackwardsIsDetected) {
  for (double heading : {0.0, 1.2, -2.5}) {
    const double fx = std::sin(heading), fz = std::cos(heading);
    const MotionMeasures back = measure_motion(figure(heading, -fx, -fz, true));
    EXPECT_TRUE(back.moving) << heading;
    EXPECT_TRUE(back.backwards) << heading;
    EXPECT_FALSE(back.standing) << heading;
    EXPECT_NEAR(back.forward_m, -239.0 / 60, 0.05) << heading;
    EXPECT_NEAR(back.root_speed_m_per_s, 1.0, 0.02) << heading;
    EXPECT_GT(back.gait_periodicity, 0.8) << heading;
    const MotionMeasures ahead = measure_motion(figure(heading, fx, fz, true));
    EXPECT_TRUE(ahead.moving);
    EXPECT_FALSE(ahead.backwards) << heading;
    EXPECT_NEAR(ahead.forward_m, 239.0 / 60, 0.05) << heading;
  }
  // Sideways (a step to the left) is moving but not backwards.
  const MotionMeasures side = measure_motion(figure(0, 0.8, 0, true));
  EXPECT_TRUE(side.moving);
  EXPECT_FALSE(side.backwards);
}

TEST(MotionMeasures, StandingStillIsDetected) {
  const MotionMeasures still = measure_motion(figure(0.7, 0, 0, false));
  EXPECT_TRUE(still.standing);
  EXPECT_FALSE(still.moving);
  EXPECT_FALSE(still.backwards);
  EXPECT_EQ(still.travel_m, 0);
  EXPECT_EQ(still.gait_periodicity, 0);  // flat feet: no period
  // Stepping in place is not standing: the feet move.
  Motion in_place = figure(0, 0, 0, true);
  const MotionMeasures stepping = measure_motion(in_place);
  EXPECT_FALSE(stepping.moving);
  EXPECT_GT(stepping.gait_periodicity, 0.8);
  // A slow drift of 0.5 m over the clip is neither standing nor moving far.
  const MotionMeasures drift = measure_motion(figure(0, 0.5 / 4, 0, false));
  EXPECT_FALSE(drift.standing);
}

TEST(MotionMeasures, KnnPrecisionAndRecall) {
  // Two clusters of 50 points each on a line; k = 3.
  std::vector<float> real;
  for (int i = 0; i < 50; ++i) real.insert(real.end(), {static_cast<float>(i) * 0.1f, 0.0f});
  for (int i = 0; i < 50; ++i) real.insert(real.end(), {100 + static_cast<float>(i) * 0.1f, 0.0f});
  const auto radii = knn_radii(real, 100, 2, 3);
  EXPECT_NEAR(radii[10], 0.2, 1e-5);  // two neighbours at 0.1, the third at 0.2
  auto same = knn_precision_recall(real, 100, radii, real, 100, 2, 3);
  EXPECT_EQ(same.precision, 1.0);
  EXPECT_EQ(same.recall, 1.0);
  // Only the first cluster: all on the real manifold, half the real points covered.
  const std::vector<float> half(real.begin(), real.begin() + 100);
  auto one = knn_precision_recall(real, 100, radii, half, 50, 2, 3);
  EXPECT_EQ(one.precision, 1.0);
  EXPECT_EQ(one.recall, 0.5);
  // Far away: nothing.
  std::vector<float> far;
  for (int i = 0; i < 20; ++i) far.insert(far.end(), {50.0f, 10.0f + static_cast<float>(i)});
  auto none = knn_precision_recall(real, 100, radii, far, 20, 2, 3);
  EXPECT_EQ(none.precision, 0.0);
  EXPECT_EQ(none.recall, 0.0);
  const auto nn = nearest_neighbours({0.25f, 0.0f}, 1, real, 100, 2, 2);
  EXPECT_EQ(nn[0], (std::vector<int>{2, 3}));
}

TEST(MotionMeasures, RepresentationFeaturesAverageBlocks) {
  std::vector<float> clip;
  for (int t = 0; t < 16; ++t) clip.insert(clip.end(), {static_cast<float>(t), 1.0f});
  const auto f = representation_features(clip.data(), 16, 2, 8);
  EXPECT_EQ(f, (std::vector<float>{3.5f, 1.0f, 11.5f, 1.0f}));
}

}  // namespace
}  // namespace natlab
