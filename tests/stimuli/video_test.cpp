// H.264 MP4 output read back with libavformat: codec, pixel format, size, frame rate and one
// video frame per motion frame; the pipelined motion → video path; errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "core/error.hpp"
#include "stimuli/render_video.hpp"
#include "stimuli/video.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

Motion swaying_figure(int frames) {
  Motion m(60.0, frames, joint::count);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < joint::count; ++j)
      m.set(f, j, {0.3 * std::sin(j + f * 0.05), 0.08 * j, 0.02 * f});
  return m;
}

TEST(Video, WriterProducesH264Yuv420pAt60FpsWithEveryFrame) {
  test::TempDir dir;
  std::vector<std::uint8_t> rgba(64 * 48 * 4);
  {
    VideoWriter w(dir / "a.mp4", 64, 48, {60, 23, "ultrafast", 1});
    for (int f = 0; f < 240; ++f) {
      for (std::size_t i = 0; i < rgba.size(); ++i) rgba[i] = static_cast<std::uint8_t>(i + f);
      w.write_rgba(rgba.data());
    }
    w.finish();
    EXPECT_EQ(w.frames_written(), 240);
  }
  VideoInfo info = probe_video(dir / "a.mp4");
  EXPECT_EQ(info.codec, "h264");
  EXPECT_EQ(info.pixel_format, "yuv420p");
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 48);
  EXPECT_DOUBLE_EQ(info.fps, 60.0);
  EXPECT_EQ(info.frames, 240);
  EXPECT_NEAR(info.duration, 4.0, 0.02);
  EXPECT_NE(info.container.find("mp4"), std::string::npos);
}

TEST(Video, MotionVideoHasOneFramePerMotionFrame) {
  test::TempDir dir;
  RenderStyle s;
  s.width = 320, s.height = 180;
  VideoOptions v;
  v.preset = "ultrafast";
  int reported = 0;
  render_motion_video(swaying_figure(240), dir / "m.mp4", CameraOptions{}, s, v,
                      [&](int done, int) { reported = done; });
  EXPECT_EQ(reported, 240);
  VideoInfo info = probe_video(dir / "m.mp4");
  EXPECT_EQ(info.frames, 240);
  EXPECT_DOUBLE_EQ(info.fps, 60.0);
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 180);
  EXPECT_EQ(info.pixel_format, "yuv420p");
}

TEST(Video, FaststartPutsTheMoovAtomBeforeTheMediaData) {
  test::TempDir dir;
  std::vector<std::uint8_t> rgba(32 * 32 * 4, 128);
  VideoWriter w(dir / "f.mp4", 32, 32, {60, 23, "ultrafast", 1});
  for (int f = 0; f < 10; ++f) w.write_rgba(rgba.data());
  w.finish();
  std::FILE* fp = std::fopen((dir / "f.mp4").c_str(), "rb");
  ASSERT_TRUE(fp);
  std::vector<char> bytes(4096);
  std::size_t n = std::fread(bytes.data(), 1, bytes.size(), fp);
  std::fclose(fp);
  std::string head(bytes.data(), n);
  auto moov = head.find("moov"), mdat = head.find("mdat");
  ASSERT_NE(moov, std::string::npos);
  EXPECT_TRUE(mdat == std::string::npos || moov < mdat);
}

TEST(Video, ErrorsSayWhatIsWrong) {
  test::TempDir dir;
  try {
    VideoWriter w(dir / "odd.mp4", 33, 32);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("even"), std::string::npos) << e.what();
  }
  VideoOptions v;
  v.crf = 60;
  EXPECT_THROW(v.validate(), Error);
  v = {};
  v.preset = "fastest";
  EXPECT_THROW(v.validate(), Error);
  EXPECT_THROW(VideoWriter(dir / "no/such/dir/x.mp4", 32, 32), Error);
  EXPECT_THROW(probe_video(dir / "missing.mp4"), Error);
  // A motion at another rate than the video is refused, before any file is made.
  Motion m = swaying_figure(10);
  m.fps = 30;
  RenderStyle s;
  s.width = 64, s.height = 64;
  EXPECT_THROW_MSG(render_motion_video(m, dir / "r.mp4", {}, s, {}),
                   "motion is at 30.000000 fps but the video at 60 fps; resample it first");
  EXPECT_FALSE(std::filesystem::exists(dir / "r.mp4"));
}

TEST(Video, UnfinishedFileIsRemoved) {
  test::TempDir dir;
  {
    std::vector<std::uint8_t> rgba(32 * 32 * 4, 0);
    VideoWriter w(dir / "u.mp4", 32, 32, {60, 23, "ultrafast", 1});
    w.write_rgba(rgba.data());
    ASSERT_TRUE(std::filesystem::exists(dir / "u.mp4"));  // the writer made it; no finish()
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "u.mp4"));
}

TEST(Video, RenderThatFailsHalfWayRemovesItsFile) {
  test::TempDir dir;
  const std::string path = dir / "half.mp4";
  RenderStyle s;
  s.width = 64, s.height = 64;
  VideoOptions v;
  v.preset = "ultrafast";
  bool existed = false;
  auto stop_after_5 = [&](int done, int) {
    existed = existed || std::filesystem::exists(path);
    if (done == 5) throw Error("stopped after 5 frames");
  };
  EXPECT_THROW_MSG(render_motion_video(swaying_figure(20), path, {}, s, v, stop_after_5),
                   "stopped after 5 frames");
  EXPECT_TRUE(existed);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace natlab
