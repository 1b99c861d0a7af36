// Cutting takes into 240-frame windows with hop 120, and padding short takes (SPEC §1).
#include <gtest/gtest.h>

#include "motion/windowing.hpp"

using namespace natlab;

TEST(Windowing, LongTakesGiveHalfOverlappingWindows) {
  EXPECT_EQ(window_count(240), 1);
  EXPECT_EQ(window_count(359), 1);
  EXPECT_EQ(window_count(360), 2);
  EXPECT_EQ(window_count(1000), 7);
  auto w = make_windows(600);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[3].start, 360);
  EXPECT_EQ(w[3].end, 600);
  EXPECT_FALSE(w[3].padded);
  EXPECT_EQ(w[1].frame_indices.front(), 120);
  EXPECT_EQ(w[1].frame_indices.back(), 359);
}

TEST(Windowing, ShortTakesArePaddedByTurningBackAtEachEndNeverStandingStill) {
  // 3 frames into 10: forward, reversed, forward, … cut at 10; the turning frame is not doubled.
  auto w = make_windows(3, {10, 5});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(w[0].padded);
  EXPECT_EQ(w[0].frame_indices, (std::vector<int>{0, 1, 2, 1, 0, 1, 2, 1, 0, 1}));
  // 200 frames into 240: the take, then 40 frames of it played backwards from its end.
  auto p = make_windows(200)[0].frame_indices;
  ASSERT_EQ(p.size(), 240u);
  EXPECT_EQ(p[0], 0);
  EXPECT_EQ(p[199], 199);
  EXPECT_EQ(p[200], 198);
  EXPECT_EQ(p[239], 159);
  // No two neighbouring window frames show the same take frame: nothing freezes.
  for (int frames : {2, 3, 7, 100, 239})
    for (std::size_t i = 1; i < 240; ++i)
      ASSERT_NE(make_windows(frames)[0].frame_indices[i],
                make_windows(frames)[0].frame_indices[i - 1])
          << frames;
  // A single frame is all a one-frame take has.
  EXPECT_EQ(make_windows(1, {4, 2})[0].frame_indices, (std::vector<int>{0, 0, 0, 0}));
}

TEST(Windowing, EmptyTakeHasNoWindows) { EXPECT_TRUE(make_windows(0).empty()); }
