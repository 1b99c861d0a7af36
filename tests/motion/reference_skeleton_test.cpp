// The standard character: every take is conformed to one set of bone lengths with its joint
// angles (bone directions) kept, its strides scaled with its legs and its feet on the floor.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "motion/import.hpp"
#include "motion/reference_skeleton.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

// A take of the fixture rig, imported with the performer's own proportions.
Motion source_take() {
  ImportOptions own;
  own.reference.reset();
  return import_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh"), own);
}

// The same motion on a rig 1.25 times as large, and 3 cm above the floor.
Motion enlarged(const Motion& m) {
  Motion out = m;
  for (std::size_t i = 0; i < out.xyz.size(); ++i)
    out.xyz[i] = out.xyz[i] * 1.25f + (i % 3 == 1 ? 0.03f : 0.0f);
  return out;
}

}  // namespace

TEST(ReferenceSkeleton, ConformedTakeHasTheReferenceBonesAndTheTakesBoneDirections) {
  Motion m = enlarged(source_take());
  ConformReport report;
  Motion c = conform_to_reference(m, standard_reference(), &report);
  EXPECT_NEAR(report.root_scale, 0.8, 2e-3);  // legs were 1.25 × the reference's
  for (int f = 0; f < m.frames; f += 11)
    for (auto [child, parent] : standard_skeleton().bones()) {
      Vec3 a = m.position(f, child) - m.position(f, parent),
           b = c.position(f, child) - c.position(f, parent);
      ASSERT_NEAR(b.norm(), standard_reference().bone_length[static_cast<std::size_t>(child)],
                  1e-5);
      ASSERT_NEAR(a.dot(b) / (a.norm() * b.norm()), 1.0,
                  1e-9);  // same direction: same joint angles
    }
  // The feet meet the reference floor height again.
  EXPECT_NEAR(measure_reference(c).floor_height, standard_reference().floor_height, 1e-4);
}

TEST(ReferenceSkeleton, RootPathScalesWithTheLegsSoStridesFit) {
  Motion m = enlarged(source_take());
  Motion c = conform_to_reference(m, standard_reference());
  const int last = m.frames - 1;
  Vec3 path_m = m.position(last, joint::Hips) - m.position(0, joint::Hips);
  Vec3 path_c = c.position(last, joint::Hips) - c.position(0, joint::Hips);
  EXPECT_NEAR(std::hypot(path_c.x, path_c.z), 0.8 * std::hypot(path_m.x, path_m.z),
              2e-3 * std::hypot(path_m.x, path_m.z));
}

TEST(ReferenceSkeleton, ATakeOfTheReferenceRigBarelyChanges) {
  Motion m = source_take();
  ConformReport report;
  Motion c = conform_to_reference(m, standard_reference(), &report);
  double worst = 0;
  for (std::size_t i = 0; i < m.xyz.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(m.xyz[i] - c.xyz[i])));
  EXPECT_LT(worst, 0.01);                    // metres: the Bandai rig is the reference
  EXPECT_LT(report.max_bone_change, 0.005);  // the Bandai rig varies by a few mm between takes
}

TEST(ReferenceSkeleton, JsonRoundTripAndBadFilesSayWhatIsWrong) {
  auto j = standard_reference().to_json();
  EXPECT_EQ(ReferenceSkeleton::from_json(j).bone_length, standard_reference().bone_length);
  auto bad = j;
  bad["bone_lengths"][3] = -1.0;
  EXPECT_EQ(test::thrown_message([&] { ReferenceSkeleton::from_json(bad); }),
            "reference skeleton: bone length of LeftFoot must be a positive number");
  bad = j;
  bad["bone_lengths"].erase(0);
  EXPECT_EQ(test::thrown_message([&] { ReferenceSkeleton::from_json(bad); }),
            "reference skeleton: 20 bone lengths, expected 21");
}
