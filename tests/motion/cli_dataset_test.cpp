// The natlab dataset commands as a user runs them.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "test_support.hpp"

using natlab::test::run_natlab;

TEST(DatasetCli, BuildsFromFixturesAndPrintsInfo) {
  natlab::test::TempDir dir;
  auto r = run_natlab("dataset build " + natlab::test::fixture("bvh/bandai-namco") + " --out " +
                      (dir / "d.npz"));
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
  auto r = run_natlab("dataset build " + fix + "/002_03.bvh --joint-map " + fix +
                      "/cc-rig.toml --label folder --out " + (dir / "c.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 clips of 240 frames"), std::string::npos) << r.output;
  auto bad = run_natlab("dataset build " + fix + "/002_03.bvh --out " + (dir / "c.npz"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("no built-in joint map fits this rig"), std::string::npos)
      << bad.output;
}

TEST(DatasetCli, BadInputExitsNonZeroWithTheFileAndLine) {
  natlab::test::TempDir dir;
  std::ofstream(dir / "broken.bvh") << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 zero\n";
  auto r = run_natlab("dataset build " + (dir / "broken.bvh") + " --out " + (dir / "x.npz"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("natlab: error: " + (dir / "broken.bvh") +
                          ":4: expected OFFSET z, found 'zero'"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.npz"));
  auto help = run_natlab("dataset build --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--joint-map"), std::string::npos);
}

// --out is never one of the inputs (a take, the joint map) and never a device, fifo or
// folder; refused before the import, the input untouched.
TEST(DatasetCli, OutNeverReplacesAnInputOrANonRegularFile) {
  natlab::test::TempDir dir;
  namespace fs = std::filesystem;
  const std::string take = natlab::test::fixture("bvh/cmu-cc-rig/002_03.bvh"),
                    map = natlab::test::fixture("bvh/cmu-cc-rig/cc-rig.toml");
  fs::create_directory(dir / "takes");
  fs::copy_file(take, dir / "takes/002_03.bvh");
  fs::copy_file(map, dir / "map.toml");
  auto before = fs::file_size(dir / "takes/002_03.bvh");
  auto r = run_natlab("dataset build " + (dir / "takes") + " --joint-map " + (dir / "map.toml") +
                      " --label folder --out " + (dir / "takes/002_03.bvh"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(
      r.output.find("natlab: error: --out " + (dir / "takes/002_03.bvh") + " is the BVH input"),
      std::string::npos)
      << r.output;
  EXPECT_EQ(fs::file_size(dir / "takes/002_03.bvh"), before);
  r = run_natlab("dataset build " + (dir / "takes") + " --joint-map " + (dir / "map.toml") +
                 " --out " + (dir / "map.toml"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is the --joint-map input"), std::string::npos) << r.output;
  r = run_natlab("dataset build " + (dir / "takes") + " --joint-map " + (dir / "map.toml") +
                 " --out /dev/full");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--out /dev/full exists and is a device, not a regular file"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
  ASSERT_EQ(mkfifo((dir / "fifo").c_str(), 0600), 0);
  r = run_natlab("dataset build " + (dir / "takes") + " --joint-map " + (dir / "map.toml") +
                 " --out " + (dir / "fifo"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("exists and is a fifo"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_fifo(dir / "fifo"));
  r = run_natlab("dataset build " + (dir / "takes") + " --joint-map " + (dir / "map.toml") +
                 " --out " + (dir / "takes"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is the BVH input"), std::string::npos) << r.output;
  fs::create_directory(dir / "d.npz");
  r = run_natlab("dataset build " + (dir / "takes") + " --joint-map " + (dir / "map.toml") +
                 " --out " + (dir / "d.npz"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("exists and is a folder"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_directory(dir / "d.npz"));
}

// A seed is 0..2^64-1, parsed exactly; -1 and 2^64 are errors, not 2^64-1.
TEST(DatasetCli, SeedIsAWholeNumberBelow2To64) {
  natlab::test::TempDir dir;
  const std::string fix = natlab::test::fixture("bvh/cmu-cc-rig");
  for (const char* seed : {"-1", "18446744073709551616", "1.5", "0x10"}) {
    auto r = run_natlab("dataset build " + fix + "/002_03.bvh --joint-map " + fix +
                        "/cc-rig.toml --label folder --seed " + seed + " --out " + (dir / "c.npz"));
    EXPECT_NE(r.exit_code, 0) << seed;
    EXPECT_NE(r.output.find("--seed: a seed is a whole number 0..2^64-1"), std::string::npos)
        << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "c.npz"));
  }
}

// natlab dataset convert: a --quantize build is version 2, converted to version 1 and back with
// the fingerprint unchanged; never over its input; clips off the grid cannot become version 2.
TEST(DatasetCli, ConvertWritesTheOtherVersionWithTheSameFingerprint) {
  natlab::test::TempDir dir;
  const std::string fix = natlab::test::fixture("bvh/bandai-namco"), q = dir / "q.npz",
                    v1 = dir / "v1.npz", v2 = dir / "v2.npz";
  auto r = run_natlab("dataset build " + fix + " --quantize --out " + q);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string head = "format natlab-dataset v2, fingerprint ";
  const auto at = r.output.find(head);
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string fingerprint = r.output.substr(at + head.size(), 16);

  r = run_natlab("dataset convert " + q + " --version 1 --out " + v1);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + v1 + ": format version 1, "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(the input: version 2, "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("; fingerprint " + fingerprint + " unchanged"), std::string::npos)
      << r.output;
  auto info = run_natlab("dataset info " + v1);
  EXPECT_NE(info.output.find("format natlab-dataset v1, fingerprint " + fingerprint),
            std::string::npos)
      << info.output;
  r = run_natlab("dataset convert " + v1 + " --out " + v2);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + v2 + ": format version 2, "), std::string::npos) << r.output;
  EXPECT_LT(std::filesystem::file_size(v2), std::filesystem::file_size(v1) / 2);

  const auto size = std::filesystem::file_size(v1);
  r = run_natlab("dataset convert " + v1 + " --out " + v1);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("is the dataset input"), std::string::npos) << r.output;
  EXPECT_EQ(std::filesystem::file_size(v1), size);

  const std::string plain = dir / "plain.npz", out = dir / "plain-v2.npz";
  ASSERT_EQ(run_natlab("dataset build " + fix + " --out " + plain).exit_code, 0);
  r = run_natlab("dataset convert " + plain + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("natlab: error: cannot write " + out +
                          " as dataset format version 2: its clips are not on the --quantize grid"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}
