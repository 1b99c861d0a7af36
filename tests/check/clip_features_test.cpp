// Per-clip features of the stimulus check (motion/clip_features.hpp) on real clips and on motions
// with a known property.
#include "motion/clip_features.hpp"

#include <cmath>
#include <set>

#include "motion/skeleton.hpp"
#include "real_clips.hpp"

namespace natlab {
namespace {

std::size_t feature_index(const std::string& name) {
  const auto& info = clip_feature_info();
  for (std::size_t i = 0; i < info.size(); ++i)
    if (info[i].name == name) return i;
  ADD_FAILURE() << "no feature " << name;
  return 0;
}

// Every other frame replaced by the mean of its neighbours: a 30 fps motion brought to 60 fps
// by linear interpolation.
Motion linear_in_between(const Motion& m) {
  Motion out = m;
  for (int f = 1; f + 1 < m.frames; f += 2)
    for (int j = 0; j < m.joints; ++j)
      out.set(f, j, (m.position(f - 1, j) + m.position(f + 1, j)) * 0.5);
  return out;
}

TEST(ClipFeatures, NamedDescribedAndFiniteOnRealClips) {
  const auto& info = clip_feature_info();
  EXPECT_GE(info.size(), 60u);
  EXPECT_LE(info.size(), 160u);
  std::set<std::string> names;
  for (const auto& f : info) {
    EXPECT_TRUE(names.insert(f.name).second) << f.name << " twice";
    EXPECT_FALSE(f.label.empty() || f.higher.empty() || f.lower.empty()) << f.name;
    EXPECT_NE(f.higher, f.lower) << f.name;
  }
  const auto& clips = test::real_clips();
  ASSERT_GE(clips.size(), 20u);
  for (std::size_t c = 0; c < 20; ++c) {
    const auto v = measure_clip_features(clips[c]).values;
    ASSERT_EQ(v.size(), info.size());
    for (std::size_t i = 0; i < v.size(); ++i) EXPECT_TRUE(std::isfinite(v[i])) << info[i].name;
  }
}

TEST(ClipFeatures, RealClipsHaveRigidBonesAndTheirTravelDirection) {
  // The per-frame share of travel backwards agrees with motion_measures' net displacement along
  // the facing: walks (forwards and backwards, the test split has both) are one or the other.
  const auto& clips = test::real_clips();
  int walks = 0;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    const auto v = measure_clip_features(clips[c]).values;
    EXPECT_LT(v[feature_index("bone_cv_max")], 0.02) << "clip " << c;
    const double along = v[feature_index("travel_along_facing")];
    if (v[feature_index("root_moving_share")] < 0.9 || std::abs(along) < 0.8) continue;
    ++walks;
    EXPECT_NEAR(v[feature_index("travel_backwards_share")], along < 0 ? 1 : 0, 0.1) << "clip " << c;
  }
  EXPECT_GE(walks, 10);
}

// Every joint on its own smooth path: sinusoids of 0.3-3 Hz around the rest pose.
Motion smooth_motion() {
  Motion m(60, 240, joint::count);
  const auto& parents = standard_skeleton().parents;
  for (int f = 0; f < m.frames; ++f) {
    const double t = f / 60.0;
    for (int j = 0; j < m.joints; ++j) {
      const Vec3 base = j ? m.position(f, parents[static_cast<std::size_t>(j)]) : Vec3{0, 1, 0};
      const double hz = 0.3 + 0.13 * j, phase = 0.7 * j;
      m.set(f, j,
            base + Vec3{0.05 * std::sin(2 * M_PI * hz * t + phase), -0.1,
                        0.04 * std::cos(2 * M_PI * 1.3 * hz * t)});
    }
  }
  return m;
}

TEST(ClipFeatures, OddEvenRatioSeesLinearResampling) {
  const Motion smooth = smooth_motion();
  const std::vector<int> joints = {joint::Hips, joint::LeftHand, joint::RightFoot};
  EXPECT_GT(odd_even_acceleration_ratio(smooth, joints), 0.9);
  EXPECT_LT(odd_even_acceleration_ratio(linear_in_between(smooth), joints), 0.05);
  const std::size_t k = feature_index("odd_even_acceleration_ratio");
  EXPECT_GT(measure_clip_features(smooth).values[k], 0.9);
  EXPECT_LT(measure_clip_features(linear_in_between(smooth)).values[k], 0.05);
  EXPECT_EQ(odd_even_acceleration_ratio(Motion(60, 30, 21), joints), 1.0);  // no acceleration
}

TEST(ClipFeatures, ScaledForearmShowsInItsBone) {
  Motion m = test::real_clips()[0];
  for (int f = 0; f < m.frames; ++f) {  // the forearm 20 % longer in every other frame
    const Vec3 elbow = m.position(f, joint::LeftForeArm);
    m.set(f, joint::LeftHand, elbow + (m.position(f, joint::LeftHand) - elbow) * (f % 2 ? 1.2 : 1));
  }
  const auto v = measure_clip_features(m).values;
  EXPECT_GT(v[feature_index("bone_cv_left_forearm")], 0.05);
  EXPECT_LT(v[feature_index("bone_cv_right_forearm")], 0.02);
  EXPECT_GT(v[feature_index("bone_max_dev_left_forearm")], 20);  // mm
}

TEST(ClipFeatures, RejectsOtherSkeletonsAndShortClips) {
  EXPECT_THROW_MSG(measure_clip_features(Motion(60, 30, 17)),
                   "clip features need the 21-joint standard skeleton, not 17 joints");
  EXPECT_THROW_MSG(measure_clip_features(Motion(60, 5, 21)),
                   "clip features need at least 8 frames, not 5");
}

}  // namespace
}  // namespace natlab
