// The natlab dataset commands as a user runs them.
#include <gtest/gtest.h>

#include <fstream>

#include "test_support.hpp"

using natlab::test::run_natlab;

TEST(DatasetCli, BuildsFromFixturesAndPrintsInfo) {
  natlab::test::TempDir dir;
  auto r = run_natlab("dataset build " + natlab::test::fixture("bvh/bandai-namco") + " --out " + (dir / "d.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("13 clips of 240 frames × 66 channels"), std::string::npos) << r.output;
  auto info = run_natlab("dataset info " + (dir / "d.npz"));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("wave-both-hands"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("LeftToeBase"), std::string::npos) << info.output;
}

TEST(DatasetCli, ImportsTheCmuTakeWithAJointMapFile) {
  natlab::test::TempDir dir;
  std::string fix = natlab::test::fixture("bvh/cmu-cc-rig");
  auto r = run_natlab("dataset build " + fix + "/002_03.bvh --joint-map " + fix + "/cc-rig.toml --label folder --out " + (dir / "c.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 clips of 240 frames"), std::string::npos) << r.output;
  auto bad = run_natlab("dataset build " + fix + "/002_03.bvh --out " + (dir / "c.npz"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("no built-in joint map fits this rig"), std::string::npos) << bad.output;
}

TEST(DatasetCli, BadInputExitsNonZeroWithTheFileAndLine) {
  natlab::test::TempDir dir;
  std::ofstream(dir / "broken.bvh") << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 zero\n";
  auto r = run_natlab("dataset build " + (dir / "broken.bvh") + " --out " + (dir / "x.npz"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("natlab: error: " + (dir / "broken.bvh") + ":4: expected OFFSET z, found 'zero'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.npz"));
  auto help = run_natlab("dataset build --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--joint-map"), std::string::npos);
}
