// The steps a decoded motion goes through before participants see it: bone lengths of the
// standard character (two-bone IK keeps hands and feet; rescaling does not), and one floor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "motion/bone_conform.hpp"
#include "motion/import.hpp"
#include "motion/reference_skeleton.hpp"
#include "motion/skeleton.hpp"
#include "motion/stimulus_steps.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

const Motion& real_take() {
  static const Motion m =
      import_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh"));
  return m;
}

// What a decoder does to a skeleton: every joint's offset from its parent scaled per frame and
// per bone by up to ±30 %, smoothly in time, so limbs shrink and stretch as in a model sample.
Motion rubber_limbs(const Motion& m) {
  const auto& parents = standard_skeleton().parents;
  Motion out = m;
  for (int f = 0; f < m.frames; ++f)
    for (int j = 1; j < joint::count; ++j) {
      const int p = parents[static_cast<std::size_t>(j)];
      const double s = 1.0 + 0.3 * std::sin(0.05 * f + 1.7 * j);
      out.set(f, j, out.position(f, p) + (m.position(f, j) - m.position(f, p)) * s);
    }
  return out;
}

double max_distance(const Motion& a, const Motion& b, int j) {
  double d = 0;
  for (int f = 0; f < a.frames; ++f) d = std::max(d, (a.position(f, j) - b.position(f, j)).norm());
  return d;
}

double mean_distance(const Motion& a, const Motion& b, int j) {
  double d = 0;
  for (int f = 0; f < a.frames; ++f) d += (a.position(f, j) - b.position(f, j)).norm();
  return d / a.frames;
}

}  // namespace

TEST(BoneConform, GivesEveryFrameTheReferenceBonesAndKeepsTheRoot) {
  const Motion rubber = rubber_limbs(real_take());
  EXPECT_GT(max_bone_length_error(rubber, standard_reference()), 0.25);
  for (ConformMethod method : {ConformMethod::ik, ConformMethod::rescale}) {
    BoneConformReport report;
    const Motion c = conform_bone_lengths(rubber, standard_reference(), method, &report);
    EXPECT_LT(max_bone_length_error(c, standard_reference()), 1e-4) << conform_method_name(method);
    EXPECT_LT(report.max_bone_error_after, 1e-4);
    EXPECT_GT(report.max_bone_error_before, 0.25);
    EXPECT_EQ(max_distance(c, rubber, joint::Hips), 0.0);
  }
}

TEST(BoneConform, IkKeepsHandsAndFeetWhereTheyWere) {
  // Rescaling from the root outwards moves the ankles and wrists by the length errors above them,
  // which makes planted feet slide; the limb IK leaves them where the motion put them.
  const Motion rubber = rubber_limbs(real_take());
  const Motion ik = conform_bone_lengths(rubber, standard_reference(), ConformMethod::ik);
  const Motion rescaled =
      conform_bone_lengths(rubber, standard_reference(), ConformMethod::rescale);
  for (int j : {joint::LeftFoot, joint::RightFoot, joint::LeftHand, joint::RightHand}) {
    std::printf("joint %2d: moved %.1f mm on average by rescaling, %.1f mm by the IK\n", j,
                1e3 * mean_distance(rescaled, rubber, j), 1e3 * mean_distance(ik, rubber, j));
    EXPECT_GT(mean_distance(rescaled, rubber, j), 0.02) << j;
    EXPECT_LT(mean_distance(ik, rubber, j), 0.5 * mean_distance(rescaled, rubber, j)) << j;
  }
}

TEST(BoneConform, ARealTakeIsAlmostUnchanged) {
  BoneConformReport report;
  const Motion c =
      conform_bone_lengths(real_take(), standard_reference(), ConformMethod::ik, &report);
  EXPECT_LT(report.max_bone_error_before, 0.002);
  EXPECT_LT(report.max_end_shift, 0.002);
  EXPECT_EQ(report.out_of_reach_frames, 0);
  EXPECT_THROW(conform_bone_lengths(Motion(60, 3, 5), standard_reference()), Error);
  EXPECT_THROW(parse_conform_method("stretch"), Error);
}

TEST(StimulusSteps, PutEveryClipOnOneFloor) {
  Motion low = real_take(), high = real_take();
  for (std::size_t i = 1; i < low.xyz.size(); i += 3) low.xyz[i] -= 0.02f, high.xyz[i] += 0.05f;
  StimulusSteps steps;
  for (const Motion* m : {&low, &high}) {
    const PreparedMotion p = prepare_stimulus_motion(*m, steps, "Gen");
    EXPECT_NEAR(lowest_foot_height(p.motion), steps.floor.height, 1e-6);
    EXPECT_TRUE(p.report.contains("conform"));
    EXPECT_TRUE(p.report.contains("floor"));
    EXPECT_FALSE(p.report.contains("foot_lock"));
  }
  // Conform only for the categories listed; the thesis's steps change nothing.
  steps.conform.categories = {"Gen"};
  EXPECT_FALSE(prepare_stimulus_motion(low, steps, "Orig").report.contains("conform"));
  const PreparedMotion thesis = prepare_stimulus_motion(low, StimulusSteps::thesis(), "Bln");
  EXPECT_EQ(thesis.motion.xyz, low.xyz);
  EXPECT_TRUE(thesis.report.empty());
}

TEST(StimulusSteps, RoundTripThroughTheManifest) {
  StimulusSteps steps;
  steps.foot_lock = true;
  steps.foot_lock_options.contact_speed = 0.6;
  steps.conform.method = ConformMethod::rescale;
  steps.floor.height = 0.05;
  nlohmann::json header = {{"steps", steps.to_json()}};
  EXPECT_EQ(StimulusSteps::from_manifest(header).to_json(), steps.to_json());
  // A set written before conform and floor existed records only its foot lock.
  nlohmann::json old = {
      {"foot_lock", {{"enabled", true}, {"options", steps.foot_lock_options.to_json()}}}};
  const StimulusSteps o = StimulusSteps::from_manifest(old);
  EXPECT_TRUE(o.foot_lock);
  EXPECT_FALSE(o.conform.enabled);
  EXPECT_FALSE(o.floor.enabled);
  EXPECT_DOUBLE_EQ(o.foot_lock_options.contact_speed, 0.6);
  header["steps"]["conform"].erase("method");
  EXPECT_THROW(StimulusSteps::from_manifest(header), Error);
}
