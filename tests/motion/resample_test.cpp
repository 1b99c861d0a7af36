// Resampling any source rate to 60 fps.
#include <gtest/gtest.h>

#include "motion/resample.hpp"

using namespace natlab;

namespace {
// One joint moving along x at 1 m/s (and y = frame index, to see which frames are taken).
Motion ramp(double fps, int frames) {
  Motion m(fps, frames, 1);
  for (int f = 0; f < frames; ++f) m.set(f, 0, {f / fps, static_cast<double>(f), 0});
  return m;
}
}  // namespace

TEST(Resample, ThirtyToSixtyInterpolatesBetweenFrames) {
  Motion out = resample(ramp(30, 31), 60);
  ASSERT_EQ(out.frames, 61);  // 1 s span at 60 fps
  EXPECT_DOUBLE_EQ(out.fps, 60);
  EXPECT_FLOAT_EQ(out.at(10, 0)[1], 5.0f);  // source frame 5
  EXPECT_FLOAT_EQ(out.at(11, 0)[1], 5.5f);  // halfway to frame 6
  for (int f = 0; f < out.frames; ++f) EXPECT_NEAR(out.at(f, 0)[0], f / 60.0, 1e-6);
}

TEST(Resample, OneTwentyToSixtyKeepsEveryOtherFrame) {
  Motion out = resample(ramp(120, 241), 60);
  ASSERT_EQ(out.frames, 121);
  for (int f = 0; f < out.frames; ++f) EXPECT_FLOAT_EQ(out.at(f, 0)[1], 2.0f * f);
}

TEST(Resample, OddRatesKeepTimeExact) {
  for (double fps : {24.0, 25.0, 29.97, 50.0, 100.0, 119.88}) {
    Motion src = ramp(fps, 200);
    Motion out = resample(src, 60);
    double span = 199 / fps;
    EXPECT_EQ(out.frames, static_cast<int>(std::floor(span * 60 + 1e-6)) + 1) << fps;
    for (int f = 0; f < out.frames; ++f) EXPECT_NEAR(out.at(f, 0)[0], f / 60.0, 1e-5) << fps;
  }
}

TEST(Resample, SameRateIsACopy) {
  Motion src = ramp(60, 10);
  Motion out = resample(src, 60);
  EXPECT_EQ(out.xyz, src.xyz);
}
