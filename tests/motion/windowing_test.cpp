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

TEST(Windowing, ShortTakesArePaddedWithReversedCopiesThenEndFrames) {
  // 3 frames into 10: forward, reversed, forward (9 frames), then one copy of the last frame.
  auto w = make_windows(3, {10, 5});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(w[0].padded);
  EXPECT_EQ(w[0].frame_indices, (std::vector<int>{0, 1, 2, 2, 1, 0, 0, 1, 2, 2}));
  // 4 frames into 10: forward + reversed (8), then one first frame before and one last after.
  EXPECT_EQ(make_windows(4, {10, 5})[0].frame_indices, (std::vector<int>{0, 0, 1, 2, 3, 3, 2, 1, 0, 0}));
  // 200 frames into 240: no whole reversed copy fits; 20 repeats at each end.
  auto p = make_windows(200)[0].frame_indices;
  ASSERT_EQ(p.size(), 240u);
  EXPECT_EQ(p[19], 0);
  EXPECT_EQ(p[20], 0);
  EXPECT_EQ(p[21], 1);
  EXPECT_EQ(p[219], 199);
  EXPECT_EQ(p[239], 199);
}

TEST(Windowing, EmptyTakeHasNoWindows) { EXPECT_TRUE(make_windows(0).empty()); }
