// Resampling any source rate to 60 fps: smooth by default, linear on request.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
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

TEST(Resample, ThirtyToSixtyFollowsAStraightPath) {
  // Going up in rate, frames lie half an output frame late: t = (k + ½) / 60, so all are
  // interpolated alike and none copies a source frame.
  Motion out = resample(ramp(30, 31), 60);
  ASSERT_EQ(out.frames, 60);  // t = 1/120 … 119/120 s within the 1 s span
  EXPECT_DOUBLE_EQ(out.fps, 60);
  EXPECT_NEAR(out.at(10, 0)[1], 5.25, 1e-5);  // a quarter of the way from source frame 5 to 6
  EXPECT_NEAR(out.at(11, 0)[1], 5.75, 1e-5);
  for (int f = 0; f < out.frames; ++f) EXPECT_NEAR(out.at(f, 0)[0], (f + 0.5) / 60.0, 1e-6);
  // linear (for older datasets) keeps the source frames.
  Motion linear = resample(ramp(30, 31), 60, Interpolation::linear);
  ASSERT_EQ(linear.frames, 61);
  EXPECT_FLOAT_EQ(linear.at(10, 0)[1], 5.0f);
  EXPECT_FLOAT_EQ(linear.at(11, 0)[1], 5.5f);
}

TEST(Resample, OneTwentyToSixtyKeepsEveryOtherFrame) {
  Motion out = resample(ramp(120, 241), 60);
  ASSERT_EQ(out.frames, 121);
  for (int f = 0; f < out.frames; ++f) EXPECT_NEAR(out.at(f, 0)[1], 2.0f * f, 1e-4);
}

TEST(Resample, OddRatesKeepTimeExact) {
  for (double fps : {24.0, 25.0, 29.97, 50.0, 100.0, 119.88}) {
    Motion src = ramp(fps, 200);
    Motion out = resample(src, 60);
    const double span = 199 / fps, shift = fps < 60 ? 0.5 : 0.0;  // half a frame going up
    EXPECT_EQ(out.frames, static_cast<int>(std::floor(span * 60 - shift + 1e-6)) + 1) << fps;
    for (int f = 0; f < out.frames; ++f)
      EXPECT_NEAR(out.at(f, 0)[0], (f + shift) / 60.0, 1e-5) << fps;
  }
}

TEST(Resample, SameRateIsACopy) {
  Motion src = ramp(60, 10);
  Motion out = resample(src, 60);
  EXPECT_EQ(out.xyz, src.xyz);
}

namespace {
// One joint on a sinusoid of `hz` along x, sampled at `fps`.
Motion sine(double fps, int frames, double hz) {
  Motion m(fps, frames, 1);
  for (int f = 0; f < frames; ++f) m.set(f, 0, {std::sin(2 * M_PI * hz * f / fps + 0.3), 0, 0});
  return m;
}
// Mean |second difference| on odd frames over that on even frames, away from the ends.
double odd_even_ratio(const Motion& m) {
  double sum[2] = {0, 0};
  for (int f = 10; f + 10 < m.frames; ++f)
    sum[f % 2] += std::abs(m.at(f - 1, 0)[0] - 2 * m.at(f, 0)[0] + m.at(f + 1, 0)[0]);
  return sum[1] / sum[0];
}
}  // namespace

TEST(Resample, SmoothInterpolantGivesInBetweenFramesTheirAcceleration) {
  // Linear interpolation leaves the new frames without acceleration: a viewer sees every other
  // frame move differently. The default interpolant does not, up to 10 Hz at 30 fps.
  for (double hz : {0.5, 2.0, 4.0, 10.0}) {
    const Motion src = sine(30, 300, hz);
    EXPECT_LT(odd_even_ratio(resample(src, 60, Interpolation::linear)), 0.01) << hz;
    const Motion out = resample(src, 60);
    EXPECT_GT(odd_even_ratio(out), 0.85) << hz;
    EXPECT_LT(odd_even_ratio(out), 1.1) << hz;
    for (int f = 20; f + 20 < out.frames; ++f)  // and the frames lie on the sinusoid
      EXPECT_NEAR(out.at(f, 0)[0], std::sin(2 * M_PI * hz * (f + 0.5) / 60 + 0.3), 0.03)
          << hz << " " << f;
  }
}

TEST(Resample, CubicKeepsSourceFramesExactly) {
  const Motion src = sine(30, 90, 3.0);
  const Motion out = resample(src, 60, Interpolation::cubic);
  for (int f = 0; f < src.frames; ++f) EXPECT_EQ(out.at(2 * f, 0)[0], src.at(f, 0)[0]);
}

TEST(Resample, GoingDownInRateFiltersWhatTheNewRateCannotShow) {
  // 50 Hz at 240 fps would alias to 10 Hz at 60 fps; the scaled kernel removes most of it, while
  // a 2 Hz motion passes.
  Motion src(240, 960, 1);
  for (int f = 0; f < src.frames; ++f)
    src.set(f, 0,
            {std::sin(2 * M_PI * 2 * f / 240.0) + 0.2 * std::sin(2 * M_PI * 50 * f / 240.0), 0, 0});
  const Motion out = resample(src, 60);
  double worst = 0;
  for (int f = 30; f + 30 < out.frames; ++f)
    worst = std::max(worst, std::abs(out.at(f, 0)[0] - std::sin(2 * M_PI * 2 * f / 60.0)));
  EXPECT_LT(worst, 0.03);  // of the 0.2 m of 50 Hz, at most 15 % is left
}

TEST(Resample, NamesTheInterpolantsAndRejectsOthers) {
  for (const char* name : {"lanczos", "cubic", "linear"})
    EXPECT_STREQ(interpolation_name(parse_interpolation(name)), name);
  EXPECT_THROW(parse_interpolation("sinc"), Error);
}
