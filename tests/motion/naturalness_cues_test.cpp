// Naturalness cues on hand-made motions whose answer is known, and on real takes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "core/error.hpp"
#include "motion/import.hpp"
#include "motion/naturalness_cues.hpp"
#include "motion/skeleton.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

// A person standing on the floor facing +Z (left is +X); feet and toes touch y = 0.
Vec3 standing(int j) {
  switch (j) {
    case joint::Hips: return {0, 0.95, 0};
    case joint::LeftUpLeg: return {0.1, 0.9, 0};
    case joint::LeftLeg: return {0.1, 0.5, 0};
    case joint::LeftFoot: return {0.1, 0.06, 0};
    case joint::LeftToeBase: return {0.1, 0.0, 0.12};
    case joint::RightUpLeg: return {-0.1, 0.9, 0};
    case joint::RightLeg: return {-0.1, 0.5, 0};
    case joint::RightFoot: return {-0.1, 0.06, 0};
    case joint::RightToeBase: return {-0.1, 0.0, 0.12};
    case joint::Spine: return {0, 1.05, 0};
    case joint::Spine1: return {0, 1.2, 0};
    case joint::Neck1: return {0, 1.45, 0};
    case joint::Head: return {0, 1.6, 0};
    case joint::LeftShoulder: return {0.05, 1.4, 0};
    case joint::LeftArm: return {0.18, 1.4, 0};
    case joint::LeftForeArm: return {0.45, 1.4, 0};
    case joint::LeftHand: return {0.7, 1.4, 0};
    case joint::RightShoulder: return {-0.05, 1.4, 0};
    case joint::RightArm: return {-0.18, 1.4, 0};
    case joint::RightForeArm: return {-0.45, 1.4, 0};
    case joint::RightHand: return {-0.7, 1.4, 0};
    default: return {};
  }
}

// `frames` frames of the standing pose, every joint at standing(j) + offset(f).
template <class F>
Motion posed(int frames, F offset, double fps = 60.0) {
  Motion m(fps, frames, joint::count);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < joint::count; ++j) m.set(f, j, standing(j) + offset(f, j));
  return m;
}

Motion still(int frames) {
  return posed(frames, [](int, int) { return Vec3{}; });
}

bool is_foot(int j) {
  return j == joint::LeftFoot || j == joint::LeftToeBase || j == joint::RightFoot ||
         j == joint::RightToeBase;
}

// Every joint sways by a little smooth noise, as a person standing still does (~0.2 mm/frame).
Vec3 sway(int f, int j) {
  const double t = f / 60.0;
  return {0.003 * std::sin(2 * M_PI * 0.7 * t + j), 0.001 * std::sin(2 * M_PI * 0.4 * t + 2 * j),
          0.003 * std::cos(2 * M_PI * 0.5 * t + 3 * j)};
}

}  // namespace

TEST(NaturalnessCues, PlantedFootStillThenSwingingHasMedianSpeedZero) {
  // Both feet planted still; from frame 80 the left foot and toe swing forward at 1.5 m/s along
  // an arc that starts and ends at the floor, so a few swing frames pass within 2 cm of it.
  Motion m = posed(120, [](int f, int j) {
    if ((j != joint::LeftFoot && j != joint::LeftToeBase) || f < 80) return Vec3{};
    const double s = (f - 80) / 40.0;
    return Vec3{0, 0.15 * std::sin(M_PI * s), 1.5 * (f - 80) / 60.0};
  });
  int swing_near_floor = 0;
  for (int f = 81; f + 1 < m.frames; ++f)
    swing_near_floor += m.at(f, joint::LeftFoot)[1] <= 0.06 + 0.02;
  ASSERT_GT(swing_near_floor, 0);  // the old mean over near-floor frames would count these
  NaturalnessCues c = measure_cues(m);
  EXPECT_EQ(c.planted_foot_speed, 0.0);
  EXPECT_GT(c.planted_fraction, 0.8);
  EXPECT_LT(c.planted_fraction, 1.0);
}

TEST(NaturalnessCues, SlidingPlantedFeetScoreTheirSpeed) {
  // The whole body glides along x at 0.3 m/s, feet on the floor.
  Motion glide = posed(120, [](int f, int) { return Vec3{0.3 * f / 60.0, 0, 0}; });
  NaturalnessCues c = measure_cues(glide);
  EXPECT_NEAR(c.planted_foot_speed, 0.3, 1e-4);
  EXPECT_NEAR(c.planted_fraction, 1.0, 1e-12);
  // Left foot and toe slide at 0.4 m/s, right ones at 0.2 (along z): the median of equally many
  // of each is their midpoint.
  Motion split = posed(120, [](int f, int j) {
    if (!is_foot(j)) return Vec3{};
    const bool left = j == joint::LeftFoot || j == joint::LeftToeBase;
    return Vec3{0, 0, (left ? 0.4 : 0.2) * f / 60.0};
  });
  EXPECT_NEAR(measure_cues(split).planted_foot_speed, 0.3, 1e-4);
  // A foot lifted 3 cm above its lowest point is not planted.
  CueOptions o;
  o.planted_height = 0.01;
  Motion lifted = posed(60, [](int f, int j) {
    return Vec3{0, j == joint::LeftFoot && f >= 30 ? 0.03 : 0.0, 0};
  });
  EXPECT_NEAR(measure_cues(lifted, o).planted_fraction, 1.0 - 29.0 / (4 * 58), 1e-12);
}

TEST(NaturalnessCues, HighFrequencyShareSeparatesSmoothMotionFromJitter) {
  auto wave = [](double hz_a, double amp_a, double hz_b, double amp_b) {
    return posed(240, [=](int f, int j) {
      if (j != joint::LeftHand) return Vec3{};
      const double t = f / 60.0;
      return Vec3{
          amp_a * std::sin(2 * M_PI * hz_a * t) + amp_b * std::sin(2 * M_PI * hz_b * t + 0.3), 0,
          0};
    });
  };
  const double slow = measure_cues(wave(2, 0.05, 2, 0)).high_frequency_share;
  const double fast = measure_cues(wave(15, 0.005, 15, 0)).high_frequency_share;
  EXPECT_LT(slow, 1e-3);
  EXPECT_GT(fast, 0.999);
  // Equal velocity amplitude at 2 Hz and 15 Hz (the frame difference of A sin(2 pi f t) has
  // amplitude 2 A sin(pi f / fps)): half the power is above 8 Hz.
  const double a15 = 0.005, a2 = a15 * std::sin(M_PI * 15 / 60) / std::sin(M_PI * 2 / 60);
  EXPECT_NEAR(measure_cues(wave(2, a2, 15, a15)).high_frequency_share, 0.5, 0.02);
  // A still pose has no velocity power at all.
  EXPECT_EQ(measure_cues(still(240)).high_frequency_share, 0.0);
  // The cut-off is an option: 2 Hz motion is all "high" above 1 Hz.
  CueOptions o;
  o.high_frequency_hz = 1.0;
  EXPECT_GT(measure_cues(wave(2, 0.05, 2, 0), o).high_frequency_share, 0.99);
}

TEST(NaturalnessCues, RootJitterIsTheRmsOfTheHipsAcceleration) {
  // Constant acceleration (1.2, 0, 1.6) m/s²: |a| = 2 on every frame.
  Motion m = posed(60, [](int f, int) {
    const double t = f / 60.0;
    return Vec3{0.5 * 1.2 * t * t, 0, 0.5 * 1.6 * t * t};
  });
  EXPECT_NEAR(measure_cues(m).root_jitter, 2.0, 0.01);
  // Constant velocity: no acceleration.
  Motion v = posed(60, [](int f, int) { return Vec3{1.0 * f / 60.0, 0, 0}; });
  EXPECT_NEAR(measure_cues(v).root_jitter, 0.0, 0.01);
  // Hips bobbing up and down: y = A sin(w t) has RMS acceleration A w² / sqrt(2) over whole periods.
  const double A = 0.01, w = 2 * M_PI * 2;
  Motion bob = posed(601, [=](int f, int j) {
    return Vec3{0, j == joint::Hips ? A * std::sin(w * f / 60.0) : 0.0, 0};
  });
  EXPECT_NEAR(measure_cues(bob).root_jitter, A * w * w / std::sqrt(2.0), 0.01);
}

TEST(NaturalnessCues, FrozenFramesCountRunsOfRepeatedPoses) {
  // Every joint moves 1 mm per frame, except that frame 50 is repeated 10 times (frames 50..60
  // are the same pose): 10 frozen steps, 11 frozen frames.
  auto held = [](int first, int repeats) {
    return posed(240, [=](int f, int) {
      const int g = f <= first ? f : f <= first + repeats ? first : f - repeats;
      return Vec3{0.001 * g, 0, 0};
    });
  };
  EXPECT_EQ(measure_cues(held(50, 10)).frozen_frames, 11);
  EXPECT_EQ(count_frozen_frames(held(50, 10)), 11);
  EXPECT_EQ(measure_cues(held(50, 5)).frozen_frames, 6);   // 5 steps: the shortest run
  EXPECT_EQ(measure_cues(held(50, 4)).frozen_frames, 0);   // 4 steps: not a run
  EXPECT_EQ(measure_cues(held(0, 42)).frozen_frames, 43);  // padding at the start
  // Padding at both ends, as a short take padded with its first and last frames.
  Motion padded = posed(240, [](int f, int) { return Vec3{0.001 * std::clamp(f, 42, 197), 0, 0}; });
  EXPECT_EQ(measure_cues(padded).frozen_frames, 2 * 43);
  // A whole clip of one pose: every frame.
  EXPECT_EQ(measure_cues(still(240)).frozen_frames, 240);
  // Standing still with sway is not frozen; nor is moving motion.
  EXPECT_EQ(measure_cues(posed(240, sway)).frozen_frames, 0);
  EXPECT_EQ(measure_cues(held(50, 0)).frozen_frames, 0);
  // The step threshold is an option.
  CueOptions o;
  o.frozen_step = 0.002;
  EXPECT_EQ(measure_cues(held(50, 0), o).frozen_frames, 240);
}

TEST(NaturalnessCues, BoneLengthsAndJerkAsBefore) {
  Motion m = posed(60, [](int f, int) { return Vec3{0.5 * f / 60.0, 0, 0}; });
  NaturalnessCues c = measure_cues(m);
  EXPECT_NEAR(c.bone_length_cv, 0.0, 1e-6);
  EXPECT_NEAR(c.mean_jerk, 0.0, 0.05);  // float32 rounding, amplified by fps³
  for (int f = 0; f < 60; ++f) m.set(f, joint::Head, {0.5 * f / 60.0, 1.6 + 0.2 * (f % 2), 0});
  c = measure_cues(m);
  EXPECT_GT(c.bone_length_cv_max, 0.1);
  EXPECT_GT(c.mean_jerk, 100.0);
}

TEST(NaturalnessCues, JsonNamesAndErrors) {
  nlohmann::json j = measure_cues(posed(240, sway)).to_json();
  for (const char* key :
       {"planted_foot_speed_m_per_s", "planted_fraction", "high_frequency_share",
        "root_jitter_m_per_s2", "bone_length_cv", "bone_length_cv_max", "mean_jerk_m_per_s3",
        "frozen_frames", "planted_foot_vertical_speed_m_per_s", "odd_even_acceleration_ratio"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.size(), 10u);
  EXPECT_TRUE(j["frozen_frames"].is_number_integer());
  EXPECT_THROW(measure_cues(Motion(60.0, 10, 5)), Error);
  // Too short for any difference: all zero, no throw.
  NaturalnessCues c = measure_cues(still(1));
  EXPECT_EQ(c.planted_foot_speed, 0.0);
  EXPECT_EQ(c.high_frequency_share, 0.0);
  EXPECT_EQ(c.frozen_frames, 0);
}

TEST(NaturalnessCues, PairwiseDistanceIsMeasuredInTheBodyFrame) {
  // A figure that sways and turns slowly.
  Motion a = posed(240, [](int f, int j) {
    const double h = 0.4 * std::sin(f / 60.0);
    const Vec3 p = standing(j) + sway(f, j);
    const double c = std::cos(h), s = std::sin(h);
    return Vec3{c * p.x + s * p.z, p.y, -s * p.x + c * p.z} - standing(j);
  });
  // Raised by 0.1 m (heights are kept in the body frame) and moved on the floor (removed).
  Motion up = a, up3 = a;
  for (int f = 0; f < a.frames; ++f)
    for (int j = 0; j < a.joints; ++j) {
      up.set(f, j, a.position(f, j) + Vec3{0.7, 0.1, -0.3});
      up3.set(f, j, a.position(f, j) + Vec3{-2.0, 0.3, 1.0});
    }
  EXPECT_NEAR(mean_pairwise_distance_mm({&a, &up}), 100.0, 0.01);
  EXPECT_NEAR(mean_pairwise_distance_mm({&a, &up, &up3}), (100.0 + 300.0 + 200.0) / 3, 0.01);
  // Turned about the vertical by 90 degrees: the same body-local motion.
  Motion turned = a;
  for (int f = 0; f < a.frames; ++f)
    for (int j = 0; j < a.joints; ++j) {
      Vec3 p = a.position(f, j);
      turned.set(f, j, {p.z, p.y, -p.x});
    }
  EXPECT_NEAR(mean_pairwise_distance_mm({&a, &turned}), 0.0, 0.01);
  EXPECT_TRUE(std::isnan(mean_pairwise_distance_mm({&a})));
  EXPECT_TRUE(std::isnan(mean_pairwise_distance_mm({})));
}

TEST(NaturalnessCues, RealTakesLookReal) {
  const std::string root = test::shared_data().empty() ? "" : test::shared_data() + "/bandai-namco";
  if (root.empty() || !std::filesystem::is_directory(root))
    GTEST_SKIP() << "../shared/data/bandai-namco is absent";
  // One take where the person stands and gestures: feet planted, smooth, never frozen.
  NaturalnessCues bow = measure_cues(import_bvh(root + "/dataset-1/dataset-1_bow_normal_001.bvh"));
  EXPECT_LT(bow.planted_foot_speed, 0.03);
  EXPECT_LT(bow.high_frequency_share, 0.03);
  EXPECT_EQ(bow.frozen_frames, 0);
  EXPECT_LT(bow.root_jitter, 1.5);
  // A walk: the ankle rolls heel to toe within 2 cm of the floor, a few cm/s (measured 0.04).
  NaturalnessCues walk =
      measure_cues(import_bvh(root + "/dataset-1/dataset-1_walk_normal_001.bvh"));
  EXPECT_LT(walk.planted_foot_speed, 0.06);
  EXPECT_LT(walk.high_frequency_share, 0.03);
  EXPECT_EQ(walk.frozen_frames, 0);
  // Every take of the corpus: no frozen frames; medians as real motion capture scores them.
  std::vector<double> planted, high;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".bvh") continue;
    NaturalnessCues c = measure_cues(import_bvh(e.path().string()));
    EXPECT_EQ(c.frozen_frames, 0) << e.path();
    planted.push_back(c.planted_foot_speed);
    high.push_back(c.high_frequency_share);
  }
  ASSERT_GT(planted.size(), 10u);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  EXPECT_LT(median(planted), 0.03);
  EXPECT_LT(median(high), 0.03);
  std::cout << planted.size() << " takes: median planted-foot speed " << median(planted)
            << " m/s, high-frequency share " << median(high) << "\n";
}
