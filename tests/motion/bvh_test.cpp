// BVH import: the formats real tools write, and every kind of bad input a user meets.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>

#include "core/error.hpp"
#include "motion/bvh.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

// Two joints and an End Site; root 6 channels in an unusual order, child 3 channels.
const char* kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Xrotation Zrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 5 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "1 2 3 0 0 0 0 0 0\n"
    "4 5 6 90 0 0 0 0 1.5e1\n";

std::string error_of(const std::string& text) {
  return test::thrown_message([&] { parse_bvh(text, "x.bvh"); });
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

}  // namespace

TEST(Bvh, ParsesHierarchyChannelsAndFrames) {
  BvhClip c = parse_bvh(kSmall, "small.bvh");
  ASSERT_EQ(c.joints.size(), 3u);
  EXPECT_EQ(c.joints[0].name, "Hips");
  EXPECT_EQ(c.joints[1].name, "Chest");
  EXPECT_EQ(c.joints[1].parent, 0);
  EXPECT_TRUE(c.joints[2].end_site);
  EXPECT_EQ(c.joints[2].name, "Chest_End");
  EXPECT_EQ(c.joints[2].parent, 1);
  EXPECT_EQ(c.channels_per_frame, 9);
  EXPECT_EQ(c.joints[1].first_channel, 6);
  EXPECT_EQ(c.joints[0].channels[3], BvhChannel::Yrotation);
  EXPECT_EQ(c.frames, 2);
  EXPECT_NEAR(c.fps(), 30.0, 1e-4);
  EXPECT_DOUBLE_EQ(c.frame(1)[8], 15.0);  // exponent notation
}

TEST(Bvh, AcceptsTabsCrlfLeadingDotAndGluedColons) {
  std::string text = kSmall;
  for (std::size_t p = 0; (p = text.find('\n', p)) != std::string::npos; p += 2)
    text.replace(p, 1, "\r\n");
  for (std::size_t p = 0; (p = text.find("  ", p)) != std::string::npos;) text.replace(p, 2, "\t");
  text = replace(text, "Frame Time: 0.0333333", "Frame Time:\t.0083333");
  text = replace(text, "Frames: 2", "Frames:2");
  BvhClip c = parse_bvh(text, "crlf.bvh");
  EXPECT_EQ(c.frames, 2);
  EXPECT_NEAR(c.fps(), 120.0, 1e-3);
  EXPECT_DOUBLE_EQ(c.frame(1)[3], 90.0);
}

TEST(Bvh, RejectsNonBvhFile) {
  EXPECT_EQ(error_of("{\"json\": true}"),
            "x.bvh:1: not a BVH file: expected 'HIERARCHY', found '{\"json\":'");
  EXPECT_EQ(error_of(""), "x.bvh:1: unexpected end of file, expected HIERARCHY");
}

TEST(Bvh, RejectsTruncatedFile) {
  std::string text = kSmall;
  text.resize(text.find("4 5 6"));
  EXPECT_EQ(error_of(text),
            "x.bvh:19: file ends after 1 of the 2 frames that 'Frames:' declares (truncated?)");
  EXPECT_EQ(error_of(text.substr(0, text.find("MOTION") - 3)),
            "x.bvh:14: unexpected end of file, expected '}'");
}

TEST(Bvh, RejectsFrameCountThatDisagreesWithData) {
  EXPECT_EQ(error_of(replace(kSmall, "Frames: 2", "Frames: 1")),
            "x.bvh:20: more frame rows than the 1 that 'Frames:' declares");
  EXPECT_EQ(error_of(replace(kSmall, "Frames: 2", "Frames: 3")),
            "x.bvh:20: file ends after 2 of the 3 frames that 'Frames:' declares (truncated?)");
}

TEST(Bvh, RejectsRowWithWrongNumberOfValues) {
  EXPECT_EQ(error_of(replace(kSmall, "4 5 6 90 0 0 0 0 1.5e1", "4 5 6 90 0 0 0 0")),
            "x.bvh:20: frame 2 has 8 values, the hierarchy declares 9 channels");
  EXPECT_EQ(error_of(replace(kSmall, "4 5 6 90 0 0 0 0 1.5e1", "4 5 6 90 0 0 0 0 1 2")),
            "x.bvh:20: frame 2 has more than 9 values, the hierarchy declares 9 channels");
}

TEST(Bvh, RejectsNanAndGarbageValues) {
  EXPECT_EQ(error_of(replace(kSmall, "1 2 3 0", "1 nan 3 0")),
            "x.bvh:19: frame 1: value 2 is not a finite number: 'nan'");
  EXPECT_EQ(error_of(replace(kSmall, "1 2 3 0", "1 2 inf 0")),
            "x.bvh:19: frame 1: value 3 is not a finite number: 'inf'");
  EXPECT_EQ(error_of(replace(kSmall, "1 2 3 0", "1 2 3x 0")),
            "x.bvh:19: frame 1: value 3 is not a finite number: '3x'");
  EXPECT_EQ(error_of(replace(kSmall, "OFFSET 0 10 0", "OFFSET 0 ten 0")),
            "x.bvh:8: expected OFFSET y, found 'ten'");
}

TEST(Bvh, RejectsUnknownChannelAndBadCounts) {
  EXPECT_EQ(
      error_of(replace(kSmall, "Xrotation Zrotation Yrotation", "Wrotation Zrotation Yrotation")),
      "x.bvh:9: unknown channel 'Wrotation' for joint 'Chest' (expected X/Y/Z position or "
      "rotation)");
  EXPECT_EQ(error_of(replace(kSmall, "CHANNELS 3", "CHANNELS 7")),
            "x.bvh:9: channel count must be 0 to 6, found '7'");
  EXPECT_EQ(
      error_of(replace(kSmall, "Xrotation Zrotation Yrotation", "Xrotation Xrotation Yrotation")),
      "x.bvh:9: channel 'Xrotation' listed twice");
  EXPECT_EQ(error_of(replace(kSmall, "Frame Time: 0.0333333", "Frame Time: -1")),
            "x.bvh:18: frame time must be a positive number of seconds, found '-1'");
}

TEST(Bvh, RejectsStructuralErrors) {
  EXPECT_EQ(error_of(replace(kSmall, "  JOINT Chest", "  BONE Chest")),
            "x.bvh:6: expected 'JOINT', 'End Site' or '}', found 'BONE'");
  EXPECT_EQ(error_of(replace(kSmall, "MOTION", "MOTIONS")),
            "x.bvh:16: expected 'MOTION' or 'ROOT', found 'MOTIONS'");
}

TEST(Bvh, LoadsRealFixturesOfBothRigs) {
  BvhClip bandai =
      load_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh"));
  EXPECT_EQ(bandai.joints.front().name, "joint_Root");
  EXPECT_NEAR(bandai.fps(), 30.0, 1e-3);
  EXPECT_EQ(bandai.channels_per_frame, 22 * 6);
  BvhClip cc = load_bvh(test::fixture("bvh/cmu-cc-rig/002_03.bvh"));
  EXPECT_EQ(cc.frames, 86);
  EXPECT_NEAR(cc.fps(), 60.0, 1e-2);
}

TEST(Bvh, MissingFileIsAClearError) {
  EXPECT_THROW(
      {
        try {
          load_bvh("/nonexistent/take.bvh");
        } catch (const Error& e) {
          EXPECT_STREQ(e.what(), "cannot open /nonexistent/take.bvh");
          throw;
        }
      },
      Error);
}

// A finite but absurd value (1e308) would overflow to inf in forward kinematics.
TEST(Bvh, RejectsAbsurdMagnitudesNamingJointAndChannel) {
  EXPECT_EQ(error_of(replace(kSmall, "1 2 3 0", "1 2 1e308 0")),
            "x.bvh:19: frame 1: Hips Zposition is 1e+308, out of range (|value| > 1e6)");
  EXPECT_EQ(error_of(replace(kSmall, "4 5 6 90 0 0 0 0 1.5e1", "4 5 6 90 0 0 0 0 -2e6")),
            "x.bvh:20: frame 2: Chest Yrotation is -2e+06, out of range (|value| > 1e6)");
  EXPECT_EQ(error_of(replace(kSmall, "OFFSET 0 10 0", "OFFSET 0 1e300 0")),
            "x.bvh:8: OFFSET y of joint 'Chest' is 1e+300, out of range (|value| > 1e6)");
  EXPECT_EQ(error_of(replace(kSmall, "Frame Time: 0.0333333", "Frame Time: 1e-300")),
            "x.bvh:18: frame time 1e-300 s is out of range (0.0001 to 10 seconds)");
  EXPECT_EQ(error_of(replace(kSmall, "Frame Time: 0.0333333", "Frame Time: 11")),
            "x.bvh:18: frame time 11 s is out of range (0.0001 to 10 seconds)");
  // 1e6 itself is still a value.
  EXPECT_EQ(parse_bvh(replace(kSmall, "1 2 3 0", "1 2 1e6 0"), "x.bvh").frame(0)[2], 1e6);
}

// Lines ended by '\r' alone are lines (the error used to say line 0).
TEST(Bvh, CountsLinesEndedByCarriageReturnOnly) {
  std::string text = kSmall;
  for (auto& c : text)
    if (c == '\n') c = '\r';
  BvhClip c = parse_bvh(text, "cr.bvh");
  EXPECT_EQ(c.frames, 2);
  EXPECT_DOUBLE_EQ(c.frame(1)[8], 15.0);
  std::string truncated = text.substr(0, text.find("4 5 6"));
  EXPECT_EQ(error_of(truncated),
            "x.bvh:19: file ends after 1 of the 2 frames that 'Frames:' declares (truncated?)");
  EXPECT_EQ(error_of(replace(text, "1 2 3 0", "1 nan 3 0")),
            "x.bvh:19: frame 1: value 2 is not a finite number: 'nan'");
}

TEST(Bvh, FolderOrFifoIsAClearError) {
  test::TempDir dir;
  EXPECT_THROW_MSG(load_bvh(dir.path.string()),
                   "cannot open " + dir.path.string() + ": it is a folder, not a BVH file");
  const std::string fifo = dir / "take.bvh";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW_MSG(load_bvh(fifo), "cannot open " + fifo + ": not a regular file");
}
