// The trial schedule: counts, seeding, no stimulus twice in a row, resuming from any point.
#include <gtest/gtest.h>

#include <map>

#include "core/error.hpp"
#include "experiment/schedule.hpp"

using namespace natlab::experiment;

namespace {
ScheduleSpec thesis() { return {45, 3, 3, 45}; }  // 15 stimuli × 3 categories, 3 repetitions
}  // namespace

TEST(Schedule, EveryStimulusIsRatedRepetitionsTimes) {
  Schedule s = make_schedule(thesis(), 42);
  ASSERT_EQ(s.trials.size(), 135u);
  std::map<int, int> count;
  for (const auto& t : s.trials) {
    count[t.stimulus]++;
    EXPECT_EQ(t.repetition, count[t.stimulus]);
  }
  EXPECT_EQ(count.size(), 45u);
  for (auto [stimulus, n] : count) EXPECT_EQ(n, 3) << stimulus;
  for (std::size_t i = 0; i < s.trials.size(); ++i)
    EXPECT_EQ(s.trials[i].number, static_cast<int>(i) + 1);
  ASSERT_EQ(s.practice.size(), 3u);
  EXPECT_TRUE(s.practice[0].practice);
}

TEST(Schedule, NoStimulusTwiceInARowForManySeeds) {
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    for (ScheduleSpec spec : {thesis(), ScheduleSpec{2, 5, 0, 0}, ScheduleSpec{3, 3, 0, 0}}) {
      Schedule s = make_schedule(spec, seed);
      for (std::size_t i = 1; i < s.trials.size(); ++i)
        ASSERT_NE(s.trials[i].stimulus, s.trials[i - 1].stimulus)
            << "seed " << seed << " trial " << i + 1;
    }
  }
}

TEST(Schedule, SameSeedSameOrderOtherSeedOtherOrder) {
  auto order = [](const Schedule& s) {
    std::vector<int> v;
    for (const auto& t : s.trials) v.push_back(t.stimulus);
    return v;
  };
  EXPECT_EQ(order(make_schedule(thesis(), 7)), order(make_schedule(thesis(), 7)));
  EXPECT_NE(order(make_schedule(thesis(), 7)), order(make_schedule(thesis(), 8)));
  EXPECT_EQ(participant_seed(2017, "01", 1), participant_seed(2017, "01", 1));
  EXPECT_NE(participant_seed(2017, "01", 1), participant_seed(2017, "02", 1));
  EXPECT_NE(participant_seed(2017, "01", 1), participant_seed(2017, "01", 2));
}

TEST(Schedule, BreaksFallEveryNTrialsButNotAfterTheLast) {
  Schedule s = make_schedule({45, 3, 0, 40}, 1);
  std::vector<int> breaks;
  for (const auto& t : s.trials)
    if (break_after(t.number, static_cast<int>(s.trials.size()), 40)) breaks.push_back(t.number);
  EXPECT_EQ(breaks, (std::vector<int>{40, 80, 120}));
  EXPECT_EQ(s.trials[39].block, 1);
  EXPECT_EQ(s.trials[40].block, 2);
  Schedule exact = make_schedule({45, 3, 0, 45}, 1);
  int n = 0;
  for (const auto& t : exact.trials)
    n += break_after(t.number, static_cast<int>(exact.trials.size()), 45);
  EXPECT_EQ(n, 2);  // after 45 and 90, not after 135
}

TEST(Schedule, ImpossibleSchedulesAreErrors) {
  EXPECT_THROW(make_schedule({0, 3, 0, 0}, 1), natlab::Error);
  EXPECT_THROW(make_schedule({1, 2, 0, 0}, 1), natlab::Error);
  EXPECT_NO_THROW(make_schedule({1, 1, 0, 0}, 1));
}
