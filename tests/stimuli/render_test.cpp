// The stick-figure renderer, offscreen: a known pose against an image computed by hand (capsules
// of the configured pixel width around the projected bones, with a 1 px anti-aliasing band),
// bent joints without seams, bone width in pixels, smooth edges without MSAA, the head marker,
// camera options, the floor/shadow options, PNG files and figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "stimuli/figure.hpp"
#include "stimuli/gl_context.hpp"
#include "motion/import.hpp"
#include "stimuli/render.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

// A standing figure facing +Z, arms out sideways (a T-pose), feet on the floor.
Motion t_pose(int frames = 1) {
  Motion m(60.0, frames, joint::count);
  const Vec3 p[joint::count] = {
      {0, 0.95, 0},                                                             // Hips
      {0.1, 0.9, 0},    {0.1, 0.5, 0},   {0.1, 0.08, 0},   {0.1, 0.02, 0.12},   // left leg
      {-0.1, 0.9, 0},   {-0.1, 0.5, 0},  {-0.1, 0.08, 0},  {-0.1, 0.02, 0.12},  // right leg
      {0, 1.1, 0},      {0, 1.3, 0},     {0, 1.5, 0},      {0, 1.65, 0},        // spine, neck, head
      {0.05, 1.45, 0},  {0.2, 1.45, 0},  {0.48, 1.45, 0},  {0.72, 1.45, 0},     // left arm
      {-0.05, 1.45, 0}, {-0.2, 1.45, 0}, {-0.48, 1.45, 0}, {-0.72, 1.45, 0},    // right arm
  };
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < joint::count; ++j) m.set(f, j, p[j] + Vec3{0.01 * f, 0, 0});
  return m;
}

CameraOptions front_ortho() {
  CameraOptions c;
  c.azimuth_deg = 0;
  c.elevation_deg = 0;
  c.projection = Projection::orthographic;
  c.ortho_height = 2.0;
  c.target_height = 0.9;
  return c;
}

RenderStyle small_style() {
  RenderStyle s;
  s.width = 320, s.height = 240;
  s.bone_width_px = 8;
  s.head_diameter_px = 20;
  s.background = {0, 0, 0};
  s.figure = {1, 1, 1};
  return s;
}

double segment_distance(double px, double py, std::array<double, 2> a, std::array<double, 2> b) {
  double dx = b[0] - a[0], dy = b[1] - a[1], l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? std::clamp(((px - a[0]) * dx + (py - a[1]) * dy) / l2, 0.0, 1.0) : 0.0;
  double ex = a[0] + t * dx - px, ey = a[1] + t * dy - py;
  return std::sqrt(ex * ex + ey * ey);
}

// Distance from pixel centre (x, y) to the drawn figure's outline, negative inside.
double figure_distance(const Motion& m, const CameraFrame& cam, const RenderStyle& s, double x,
                       double y) {
  double best = 1e9;
  for (auto [c, p] : standard_skeleton().bones()) {
    auto a = cam.to_pixel(m.position(0, p), s.width, s.height),
         b = cam.to_pixel(m.position(0, c), s.width, s.height);
    best = std::min(best, segment_distance(x, y, a, b) - s.bone_width_px / 2);
  }
  if (s.head_marker) {
    auto h = cam.to_pixel(m.position(0, joint::Head), s.width, s.height);
    best = std::min(best, std::hypot(x - h[0], y - h[1]) - s.head_diameter_px / 2);
  }
  return best;
}

int grey(const Image& img, int x, int y) { return img.pixel(x, y)[1]; }

// Compares an image with the hand-computed figure: white more than 1 px inside the outline,
// background more than 1 px outside it, and in the 1 px anti-aliasing band between them the grey
// of the covered fraction (0.5 − signed distance, clamped), which is what the eye sees as a
// smooth edge. Where bones overlap (joints) the outline is that of their union: no seams, no
// brighter rim.
struct Comparison {
  long inside = 0, outside = 0, band = 0, wrong = 0, band_off = 0;
};
Comparison compare_with_hand_computed(const Image& img, const Motion& m, const CameraOptions& cam,
                                      const RenderStyle& s) {
  CameraFrame cf = camera_frame(cam, m, 0, static_cast<double>(s.width) / s.height);
  Comparison c;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      double d = figure_distance(m, cf, s, x + 0.5, y + 0.5);
      int g = grey(img, x, y);
      if (d < -1.0) {
        ++c.inside;
        if (g < 250) ++c.wrong;
      } else if (d > 1.0) {
        ++c.outside;
        if (g > 5) ++c.wrong;
      } else {
        ++c.band;
        double expected = 255 * std::clamp(0.5 - d, 0.0, 1.0);
        if (std::abs(g - expected) > 12) ++c.band_off;
      }
    }
  return c;
}

TEST(Render, KnownPoseMatchesTheImageComputedByHand) {
  Motion m = t_pose();
  RenderStyle s = small_style();
  CameraOptions cam = front_ortho();
  for (int samples : {0, 4}) {  // analytic anti-aliasing alone (the default) and with MSAA on top
    s.samples = samples;
    Image img = render_frame(m, 0, cam, s);
    ASSERT_EQ(img.width, 320);
    ASSERT_EQ(img.height, 240);
    Comparison c = compare_with_hand_computed(img, m, cam, s);
    EXPECT_GT(c.inside, 1500) << samples;
    EXPECT_GT(c.outside, 60000) << samples;
    EXPECT_GT(c.band, 600) << samples;
    EXPECT_EQ(c.wrong, 0) << samples;
    EXPECT_EQ(c.band_off, 0) << samples;
  }
}

TEST(Render, BentJointsHaveNoSeamsOrRims) {
  // Elbows and knees bent, so the capsules of two bones overlap at an angle around each joint.
  Motion m = t_pose();
  m.set(0, joint::LeftForeArm, {0.42, 1.62, 0});
  m.set(0, joint::LeftHand, {0.5, 1.85, 0});
  m.set(0, joint::RightForeArm, {-0.4, 1.25, 0});
  m.set(0, joint::RightHand, {-0.2, 1.1, 0});
  m.set(0, joint::LeftLeg, {0.22, 0.5, 0});
  RenderStyle s = small_style();
  s.bone_width_px = 12;
  Comparison c =
      compare_with_hand_computed(render_frame(m, 0, front_ortho(), s), m, front_ortho(), s);
  EXPECT_GT(c.band, 600);
  EXPECT_EQ(c.wrong, 0);
  EXPECT_EQ(c.band_off, 0);
}

TEST(Render, FigureIsUprightAndWhereTheCameraPutsIt) {
  Motion m = t_pose();
  RenderStyle s = small_style();
  Image img = render_frame(m, 0, front_ortho(), s);
  // 2 m visible over 240 px, target at 0.9 m in the centre: the head (1.65 m) is near the top,
  // the feet (0.02 m) near the bottom.
  auto row_of = [&](double metres) { return static_cast<int>((0.5 - (metres - 0.9) / 2.0) * 240); };
  EXPECT_GT(grey(img, 160, row_of(1.65)), 250);  // head
  EXPECT_GT(grey(img, 160, row_of(1.2)), 250);   // spine
  EXPECT_LT(grey(img, 160, row_of(0.5)), 5);     // between the legs
  // Both arms reach out sideways (the camera on +Z looking towards −Z has +X on the right).
  int arm_row = row_of(1.45);
  EXPECT_GT(grey(img, 160 + 60, arm_row), 250);
  EXPECT_GT(grey(img, 160 - 60, arm_row), 250);
  for (int x = 0; x < 320; ++x) EXPECT_LT(grey(img, x, 2), 5) << x;  // nothing at the top edge
}

TEST(Render, BoneWidthIsInPixelsAsConfigured) {
  Motion m = t_pose();
  for (double width : {4.0, 8.0, 14.0}) {
    RenderStyle s = small_style();
    s.bone_width_px = width;
    Image img = render_frame(m, 0, front_ortho(), s);
    // Across the left thigh (x = 0.1 m, vertical bone) at 0.7 m height: summed coverage.
    int row = static_cast<int>((0.5 - (0.7 - 0.9) / 2.0) * 240);
    double coverage = 0;
    for (int x = 160; x < 240; ++x) coverage += grey(img, x, row) / 255.0;
    EXPECT_NEAR(coverage, width, 0.75) << "bone width " << width;
  }
}

TEST(Render, AntiAliasedEdgesHaveIntermediateGreys) {
  Motion m = t_pose();
  RenderStyle s = small_style();
  ASSERT_EQ(s.samples, 0);  // the default: no multisampling, anti-aliased in the shader
  Motion tilted = m;
  tilted.set(0, joint::LeftForeArm, {0.45, 1.6, 0});  // a diagonal forearm
  tilted.set(0, joint::LeftHand, {0.65, 1.8, 0});
  Image img = render_frame(tilted, 0, front_ortho(), s);
  long partial = 0;
  for (std::size_t i = 0; i < img.rgba.size(); i += 4)
    partial += (img.rgba[i] > 20 && img.rgba[i] < 235);
  EXPECT_GT(partial, 40);
  // Along the diagonal forearm's upper edge, every column crossing the edge has a pixel strictly
  // between background and figure colour (a staircase would jump from 0 to 255).
  CameraFrame cf = camera_frame(front_ortho(), tilted, 0, 320.0 / 240.0);
  auto a = cf.to_pixel(tilted.position(0, joint::LeftForeArm), 320, 240);
  auto b = cf.to_pixel(tilted.position(0, joint::LeftHand), 320, 240);
  int columns = 0, smooth = 0;
  for (int x = static_cast<int>(a[0]) + 6; x < static_cast<int>(b[0]) - 6; ++x) {
    ++columns;
    bool mid = false;
    for (int y = 0; y < 240; ++y) {
      int g = grey(img, x, y);
      mid |= g > 20 && g < 235;
    }
    smooth += mid;
  }
  EXPECT_GE(columns, 10);
  EXPECT_EQ(smooth, columns);
  // MSAA still works and can be combined: coverage is computed at pixel centres and the quads end
  // where coverage is 0, so the image is the same (on llvmpipe: identical).
  s.samples = 4;
  Image msaa = render_frame(tilted, 0, front_ortho(), s);
  int max_diff = 0;
  for (std::size_t i = 0; i < img.rgba.size(); ++i)
    max_diff = std::max(max_diff, std::abs(int(img.rgba[i]) - int(msaa.rgba[i])));
  EXPECT_LE(max_diff, 2);
}

TEST(Render, ColoursAndHeadMarker) {
  Motion m = t_pose();
  RenderStyle s = small_style();
  s.background = parse_colour("#204060");
  s.figure = parse_colour("#ffcc00");
  Image img = render_frame(m, 0, front_ortho(), s);
  const std::uint8_t* bg = img.pixel(5, 5);
  EXPECT_EQ(bg[0], 0x20);
  EXPECT_EQ(bg[1], 0x40);
  EXPECT_EQ(bg[2], 0x60);
  int head_row = static_cast<int>((0.5 - (1.65 - 0.9) / 2.0) * 240);
  const std::uint8_t* head =
      img.pixel(160 + 8, head_row);  // inside the 20 px disc, outside the 8 px neck
  EXPECT_EQ(head[0], 0xff);
  EXPECT_EQ(head[1], 0xcc);
  EXPECT_EQ(head[2], 0x00);
  s.head_marker = false;
  Image none = render_frame(m, 0, front_ortho(), s);
  EXPECT_EQ(none.pixel(160 + 8, head_row)[0], 0x20);
  EXPECT_THROW(parse_colour("red"), Error);
}

TEST(Render, FloorAndShadowAreOffByDefaultAndDrawnWhenAsked) {
  Motion m = t_pose();
  RenderStyle s = small_style();
  CameraOptions cam = front_ortho();
  cam.elevation_deg = 20;
  cam.projection = Projection::perspective;
  cam.distance = 4;
  auto count_grey = [](const Image& img) {
    long n = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4)
      n += (img.rgba[i] > 100 && img.rgba[i] < 160);
    return n;
  };
  Image plain = render_frame(m, 0, cam, s);
  long edges = count_grey(plain);  // anti-aliased edge pixels only
  s.floor_line = true;
  s.floor_colour = {0.5f, 0.5f, 0.5f};
  Image floor = render_frame(m, 0, cam, s);
  EXPECT_GT(count_grey(floor), edges + 300);  // a 2 px line across the 320 px image
  s.floor_line = false;
  s.shadow = true;
  s.shadow_colour = {0.5f, 0.5f, 0.5f};
  Image shadow = render_frame(m, 0, cam, s);
  EXPECT_GT(count_grey(shadow), edges + 100);
}

TEST(Render, CameraFollowsTheRootOrStaysFixed) {
  Motion m = t_pose(40);  // moves 0.39 m along +X
  CameraOptions cam = front_ortho();
  CameraFrame first = camera_frame(cam, m, 0, 4.0 / 3), last = camera_frame(cam, m, 39, 4.0 / 3);
  EXPECT_NEAR(first.to_pixel(m.position(0, 0), 320, 240)[0],
              last.to_pixel(m.position(39, 0), 320, 240)[0], 1e-6);
  cam.follow = CameraFollow::fixed;
  first = camera_frame(cam, m, 0, 4.0 / 3), last = camera_frame(cam, m, 39, 4.0 / 3);
  EXPECT_NEAR(
      last.to_pixel(m.position(39, 0), 320, 240)[0] - first.to_pixel(m.position(0, 0), 320, 240)[0],
      0.39 / 2.0 * 240, 1e-3);
  // Azimuth 90: the camera stands on +X looking towards −X, so +Z is on the image's left.
  cam.azimuth_deg = 90;
  CameraFrame side = camera_frame(cam, m, 0, 4.0 / 3);
  EXPECT_LT(side.to_pixel({0, 0, 1}, 320, 240)[0], side.to_pixel({0, 0, 0}, 320, 240)[0]);
}

TEST(Render, RejectsImpossibleStyles) {
  RenderStyle s = small_style();
  s.width = 321;
  EXPECT_THROW(s.validate(), Error);
  s = small_style();
  s.bone_width_px = 0;
  EXPECT_THROW(s.validate(), Error);
}

TEST(Render, PngRoundTripAndRealMotion) {
  test::TempDir dir;
  Motion walk =
      import_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh"));
  RenderStyle s;
  s.width = 640, s.height = 360;
  Image img = render_frame(walk, walk.frames / 2, CameraOptions{}, s);
  write_png(dir / "walk.png", img);
  Image back = read_png(dir / "walk.png");
  ASSERT_EQ(back.width, 640);
  ASSERT_EQ(back.height, 360);
  EXPECT_EQ(back.rgba, img.rgba);
  // The figure is centred and upright: white pixels span a height of about 1.7 m (perspective,
  // 30° field of view at 5 m: 360 px ≈ 2.68 m), more tall than wide.
  int top = 360, bottom = -1, left = 640, right = -1;
  for (int y = 0; y < 360; ++y)
    for (int x = 0; x < 640; ++x)
      if (img.pixel(x, y)[0] > 128)
        top = std::min(top, y), bottom = std::max(bottom, y), left = std::min(left, x),
        right = std::max(right, x);
  EXPECT_GT(bottom - top, 180);
  EXPECT_LT(bottom - top, 280);
  EXPECT_GT(bottom - top, right - left);
  EXPECT_NEAR((left + right) / 2.0, 320, 60);
  if (const char* keep = std::getenv("NATLAB_KEEP_RENDER"))
    write_png(std::string(keep) + "/walk.png", img);
}

TEST(Figure, StroboscopicAndRotoscopicFilesAreValidImages) {
  test::TempDir dir;
  Motion walk =
      import_bvh(test::fixture("bvh/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh"));
  FigureOptions o;
  write_figure(walk, dir / "strobe.png", o);
  Image strobe = read_png(dir / "strobe.png");
  EXPECT_GT(strobe.width, strobe.height);  // poses side by side
  o.style = FigureStyle::rotoscopic;
  write_figure(walk, dir / "roto.svg", o);
  std::ifstream svg(dir / "roto.svg");
  std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);
  write_figure(walk, dir / "roto.png", o);
  Image roto = read_png(dir / "roto.png");
  // Lighter early, darker late: both a light grey and black appear.
  bool light = false, dark = false;
  for (std::size_t i = 0; i < roto.rgba.size(); i += 4)
    light |= (roto.rgba[i] > 180 && roto.rgba[i] < 230), dark |= roto.rgba[i] < 30;
  EXPECT_TRUE(light);
  EXPECT_TRUE(dark);
  EXPECT_THROW(write_figure(walk, dir / "x.jpg", o), Error);
  o.style = FigureStyle::stroboscopic;
  o.times = {0.0, 100.0};
  EXPECT_THROW(write_figure(walk, dir / "y.png", o), Error);
  if (const char* keep = std::getenv("NATLAB_KEEP_RENDER")) {
    o.times.clear();
    write_figure(walk, std::string(keep) + "/strobe.png", o);
    o.style = FigureStyle::rotoscopic;
    write_figure(walk, std::string(keep) + "/roto.png", o);
  }
}

}  // namespace
}  // namespace natlab
