// Retargeting to the 21-joint standard skeleton: built-in maps, joint map files and errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.hpp"
#include "motion/bvh.hpp"
#include "motion/import.hpp"
#include "motion/kinematics.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

// True when `text` begins with `prefix` (gtest prints both when it fails).
::testing::AssertionResult starts_with(const std::string& text, const std::string& prefix) {
  if (text.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not start with '" << prefix << "'";
}

double bone_length(const Motion& m, int f, int a, int b) {
  return (m.position(f, a) - m.position(f, b)).norm();
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

TEST(Retarget, BandaiTakeBecomesStandardSkeletonInMetresYUp) {
  Motion m = import_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh"));
  ASSERT_EQ(m.joints, 21);
  EXPECT_DOUBLE_EQ(m.fps, 60.0);
  // A standing adult: the head joint (base of the skull) 1.2–1.8 m above the toes, hips ~0.9 m.
  double head = m.position(0, joint::Head).y, toe = m.position(0, joint::LeftToeBase).y;
  EXPECT_GT(head - toe, 1.2);
  EXPECT_LT(head - toe, 1.8);
  EXPECT_NEAR(m.position(0, joint::Hips).y, 0.9, 0.15);
  // Rigid bones: the thigh keeps its length over the take.
  double first = bone_length(m, 0, joint::LeftUpLeg, joint::LeftLeg);
  for (int f = 0; f < m.frames; f += 10)
    EXPECT_NEAR(bone_length(m, f, joint::LeftUpLeg, joint::LeftLeg), first, 1e-4);
  EXPECT_GT(first, 0.3);
}

TEST(Retarget, DetectsBuiltInMapsAndNamesMissingJoints) {
  BvhClip clip = load_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_bow_normal_001.bvh"));
  ASSERT_NE(detect_joint_map(clip.skeleton()), nullptr);
  EXPECT_EQ(detect_joint_map(clip.skeleton())->name, "bandai-namco");
  EXPECT_TRUE(starts_with(test::thrown_message([&] {
                            check_joint_map(builtin_joint_map("cmu"), clip.skeleton(), "bow.bvh");
                          }),
                          "bow.bvh: joint map 'cmu' names joints the file does not have: LeftUpLeg "
                          "(for LeftUpLeg), LeftLeg ("));
  EXPECT_THROW_MSG(
      builtin_joint_map("vicon"),
      "unknown joint map 'vicon' (built-in maps: bandai-namco, cmu; or give a .toml map file)");
}

TEST(Retarget, CmuCharacterCreatorTakeImportsWithAJointMapFile) {
  ImportOptions options;
  options.joint_map = load_joint_map(test::fixture("bvh/cmu-cc-rig/cc-rig.toml"));
  Motion m = import_bvh(test::fixture("bvh/cmu-cc-rig/002_03.bvh"), options);
  EXPECT_EQ(m.joints, 21);
  EXPECT_EQ(m.frames, 86);  // already 60 fps
  // Conformed to the standard character: its bones have the reference lengths in every frame.
  const auto& ref = standard_reference();
  for (int f = 0; f < m.frames; f += 5)
    for (auto [child, parent] : standard_skeleton().bones())
      ASSERT_NEAR((m.position(f, child) - m.position(f, parent)).norm(),
                  ref.bone_length[static_cast<std::size_t>(child)], 1e-5);
  double height = m.position(0, joint::Head).y - std::min(m.position(0, joint::LeftToeBase).y,
                                                          m.position(0, joint::RightToeBase).y);
  EXPECT_GT(height, 1.1);  // a jogging pose of a 1.6 m character
  EXPECT_LT(height, 1.6);
}

TEST(Retarget, UnmappedRigIsAClearError) {
  EXPECT_TRUE(starts_with(
      test::thrown_message([] { import_bvh(test::fixture("bvh/cmu-cc-rig/002_03.bvh")); }),
      test::fixture("bvh/cmu-cc-rig/002_03.bvh") +
          ": no built-in joint map fits this rig (joints like 'RL_BoneRoot')"));
}

TEST(Retarget, JointMapFileErrorsNameFileLineAndKey) {
  test::TempDir dir;
  std::string path = dir / "map.toml";
  std::ifstream in(test::fixture("bvh/cmu-cc-rig/cc-rig.toml"));
  std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  write(path, "sclae = 0.01\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: sclae: unknown key (did you mean 'scale'?)");
  write(path, "scale = \"cm\"\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: scale: expected a number");
  // Non-finite and absurd scales (TOML has nan and inf).
  write(path, "scale = nan\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: scale: must be a finite number, not nan");
  write(path, "scale = +inf\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: scale: must be a finite number, not inf");
  write(path, "scale = 0.0\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: scale: must be in [1e-06, 1000], not 0");
  write(path, "scale = 1e300\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: scale: must be in [1e-06, 1000], not 1e+300");
  write(path, "\nscale = 1e-9\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":2: scale: must be in [1e-06, 1000], not 1e-09");
  write(path, "up = \"x\"\n");
  EXPECT_THROW_MSG(load_joint_map(path), path + ":1: up: must be one of y, z, not 'x'");
  write(path, "[joints]\nHips = \"a\"\nLeftUpleg = \"b\"\n");
  EXPECT_THROW_MSG(load_joint_map(path),
                   path + ":3: joints.LeftUpleg: unknown key (did you mean 'LeftUpLeg'?)");
  write(path, "[joints]\nHips = \"a\"\nLeftKnee = \"b\"\n");
  EXPECT_TRUE(starts_with(test::thrown_message([&] { load_joint_map(path); }),
                          path + ":3: joints.LeftKnee: unknown key (known: Head, Hips,"));
  write(path, "[joints]\nHips = \"a\"\n");
  EXPECT_TRUE(starts_with(test::thrown_message([&] { load_joint_map(path); }),
                          path + ": [joints] lacks standard joints: LeftUpLeg, LeftLeg"));
  write(path, "name = \"x\"\nscale = [\n");
  EXPECT_TRUE(starts_with(test::thrown_message([&] { load_joint_map(path); }), path + ":2: "));

  // A map naming joints the file lacks lists all of them.
  std::string bad = good;
  bad.replace(bad.find("\"CC_Base_Head\""), 14, "\"CC_Base_Skull\"");
  bad.replace(bad.find("\"CC_Base_L_Hand\""), 16, "\"CC_Base_L_Palm\"");
  write(path, bad);
  ImportOptions options;
  options.joint_map = load_joint_map(path);
  EXPECT_THROW_MSG(import_bvh(test::fixture("bvh/cmu-cc-rig/002_03.bvh"), options),
                   test::fixture("bvh/cmu-cc-rig/002_03.bvh") +
                       ": joint map 'character-creator' names joints the file does not have: "
                       "CC_Base_Skull (for Head), CC_Base_L_Palm (for LeftHand)");
}

TEST(Retarget, ZUpSourcesAreTurnedYUp) {
  Motion src(60, 1, 2);
  src.set(0, 0, {0, 0, 0});
  src.set(0, 1, {0, 0, 170});  // a point 170 cm above the floor in a Z-up rig
  Skeleton skel{{"a", "b"}, {-1, 0}};
  JointMap map;
  map.scale = 0.01;
  map.up = 'z';
  for (auto& s : map.source) s = "a";
  map.source[joint::Head] = "b";
  Motion out = retarget(src, skel, map, "z.bvh");
  EXPECT_NEAR(out.position(0, joint::Head).y, 1.7, 1e-6);
  EXPECT_NEAR(out.position(0, joint::Head).z, 0.0, 1e-6);
}
