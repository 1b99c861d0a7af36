// Foot lock: contacts, the leg IK (and the optional root correction) on synthetic walks with a
// known slide, clips that must come back unchanged, and a real take that barely changes. The lock
// must add no motion of its own: no new high-frequency power, no vertical motion of a planted
// foot, no root offset, and no snap where a leg is too short.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "motion/foot_lock.hpp"
#include "motion/import.hpp"
#include "motion/naturalness_cues.hpp"
#include "motion/skeleton.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

constexpr double kFps = 60.0;
constexpr double kThigh = 0.45, kShin = 0.45;
constexpr int kPeriod = 60, kStance = 36;  // frames per stride, of which the foot is planted

// The knee of a leg in the sagittal (y-z) plane, bent forward (+Z).
Vec3 knee_of(const Vec3& hip, const Vec3& ankle) {
  Vec3 v = ankle - hip;
  double d = v.norm(), a = (kThigh * kThigh - kShin * kShin + d * d) / (2 * d);
  double h = std::sqrt(std::max(0.0, kThigh * kThigh - a * a));
  Vec3 u = v * (1.0 / d), n{0, -u.z, u.y};
  if (n.z < 0) n = n * -1.0;
  return hip + u * a + n * h;
}

// The whole body but the legs, relative to the Hips (a figure facing +Z: its left is +X).
void upper_body(Motion& m, int f, const Vec3& hips) {
  auto put = [&](int j, double x, double y, double z = 0) { m.set(f, j, hips + Vec3{x, y, z}); };
  put(joint::Hips, 0, 0);
  put(joint::Spine, 0, 0.1), put(joint::Spine1, 0, 0.25), put(joint::Neck1, 0, 0.5),
      put(joint::Head, 0, 0.65);
  put(joint::LeftShoulder, 0.05, 0.45), put(joint::LeftArm, 0.18, 0.45),
      put(joint::LeftForeArm, 0.2, 0.2), put(joint::LeftHand, 0.2, 0.0);
  put(joint::RightShoulder, -0.05, 0.45), put(joint::RightArm, -0.18, 0.45),
      put(joint::RightForeArm, -0.2, 0.2), put(joint::RightHand, -0.2, 0.0);
}

void leg(Motion& m, int f, int side, const Vec3& hips, const Vec3& ankle) {
  const int up = side ? joint::RightUpLeg : joint::LeftUpLeg;
  Vec3 hip = hips + Vec3{side ? -0.1 : 0.1, -0.05, 0};
  m.set(f, up, hip);
  m.set(f, up + 1, knee_of(hip, ankle));
  m.set(f, up + 2, ankle);
  m.set(f, up + 3, ankle + Vec3{0, -0.06, 0.12});
}

// A walk along +Z at 1 m/s: each foot planted for 36 of every 60 frames (the right half a
// stride after the left), during which it slides forward at `slide` m/s, then swung forward
// in 24 frames. Legs of 0.45 + 0.45 m, toes 0.02 m above the floor when planted.
Motion walk(double slide, int frames = 240) {
  const double v = 1.0;
  Motion m(kFps, frames, joint::count);
  for (int f = 0; f < frames; ++f) {
    Vec3 hips{0, 0.95, v * f / kFps};
    upper_body(m, f, hips);
    for (int side = 0; side < 2; ++side) {
      int shifted = f + side * kPeriod / 2, t = shifted % kPeriod,
          f0 = f - t;  // f0: this stride's plant frame
      double plant = v * f0 / kFps + 0.3, z, y = 0.08;
      if (t < kStance) {
        z = plant + slide * t / kFps;
      } else {
        double end = plant + slide * (kStance - 1) / kFps, next = plant + v * kPeriod / kFps;
        double s = (t - (kStance - 1)) / double(kPeriod - kStance + 1);
        z = end + (next - end) * s, y += 0.12 * std::sin(M_PI * s);
      }
      leg(m, f, side, hips, {side ? -0.1 : 0.1, y, z});
    }
  }
  return m;
}

double horizontal_step(const Motion& m, int f, int j) {  // m/s from frame f - 1 to f
  Vec3 d = m.position(f, j) - m.position(f - 1, j);
  return std::hypot(d.x, d.z) * m.fps;
}

// Planted-foot speed as the naturalness cue measures it: median horizontal speed (central differences) of
// the ankle and toe joints over the frames in which each is within 2 cm of its lowest height.
double planted_foot_speed(const Motion& m) {
  std::vector<double> v;
  for (int j : {joint::LeftFoot, joint::LeftToeBase, joint::RightFoot, joint::RightToeBase}) {
    double floor = 1e30;
    for (int f = 0; f < m.frames; ++f) floor = std::min(floor, m.position(f, j).y);
    for (int f = 1; f + 1 < m.frames; ++f) {
      if (m.position(f, j).y > floor + 0.02) continue;
      Vec3 d = m.position(f + 1, j) - m.position(f - 1, j);
      v.push_back(std::hypot(d.x, d.z) * m.fps / 2);
    }
  }
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double bone(const Motion& m, int f, int a, int b) {
  return (m.position(f, a) - m.position(f, b)).norm();
}

void expect_leg_bones_kept(const Motion& before, const Motion& after) {
  for (int f = 0; f < before.frames; ++f)
    for (int up : {joint::LeftUpLeg, joint::RightUpLeg}) {
      ASSERT_NEAR(bone(after, f, up, joint::Hips), bone(before, f, up, joint::Hips), 1e-4) << f;
      for (int j = up; j < up + 3; ++j)
        ASSERT_NEAR(bone(after, f, j, j + 1), bone(before, f, j, j + 1), 1e-4) << f << " " << j;
    }
}

// Frames of `foot` further than `margin` frames from any of its contact frames.
std::vector<int> far_from_contact(const FootContacts& c, int foot, int margin) {
  const auto& v = c.contact[static_cast<std::size_t>(foot)];
  std::vector<int> out;
  for (int f = 0; f < static_cast<int>(v.size()); ++f) {
    bool near = false;
    for (int g = std::max(0, f - margin); g <= std::min(static_cast<int>(v.size()) - 1, f + margin);
         ++g)
      near = near || v[static_cast<std::size_t>(g)];
    if (!near) out.push_back(f);
  }
  return out;
}

// The largest horizontal speed of each foot's ankle between two consecutive contact frames.
double max_planted_step(const Motion& m, const FootContacts& c) {
  double worst = 0;
  for (int foot = 0; foot < 2; ++foot)
    for (int f = 1; f < m.frames; ++f)
      if (c.contact[static_cast<std::size_t>(foot)][static_cast<std::size_t>(f - 1)] &&
          c.contact[static_cast<std::size_t>(foot)][static_cast<std::size_t>(f)])
        worst = std::max(worst, horizontal_step(m, f, foot ? joint::RightFoot : joint::LeftFoot));
  return worst;
}

double max_diff(const Motion& a, const Motion& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.xyz.size(); ++i)
    d = std::max(d, std::abs(double(a.xyz[i]) - b.xyz[i]));
  return d;
}

TEST(FootLock, DetectsTheStanceOfASyntheticWalk) {
  FootContacts c = detect_foot_contacts(walk(0.2));
  for (int foot = 0; foot < 2; ++foot) {
    EXPECT_EQ(c.runs(foot), 4 + foot)
        << foot;  // the right foot's first stance is cut by the clip's start
    EXPECT_GT(c.frames(foot), 110)
        << foot;  // 4 × 36 stance frames, less the 2 at each end where the
    EXPECT_LT(c.frames(foot), 150) << foot;  // smoothed speed already sees the swing
  }
  EXPECT_TRUE(c.contact[0][10]);   // left stance
  EXPECT_FALSE(c.contact[0][48]);  // left swing
  EXPECT_TRUE(c.contact[1][48]);   // right stance
}

TEST(FootLock, RootCorrectionStopsASlidingWalk) {
  const Motion m = walk(0.2);
  const double before = planted_foot_speed(m);
  EXPECT_NEAR(before, 0.2, 0.02);
  FootLockOptions with_root;
  with_root.root_correction = true;
  FootLockResult r = lock_feet(m, with_root);
  const double after = planted_foot_speed(r.motion);
  std::printf(
      "synthetic walk sliding at 0.2 m/s: planted-foot speed %.4f -> %.4f m/s; mean correction "
      "%.4f m\n",
      before, after, r.report.mean_correction);
  EXPECT_LT(after, 0.005);
  FootContacts c = detect_foot_contacts(m);
  EXPECT_LT(max_planted_step(r.motion, c), 1e-3);
  expect_leg_bones_kept(m, r.motion);
  // Far from contacts only the root offset applies: the pose relative to the Hips is unchanged.
  auto rel = [](const Motion& x, int f, int j) {
    return x.position(f, j) - x.position(f, joint::Hips);
  };
  for (int foot = 0; foot < 2; ++foot)
    for (int f : far_from_contact(c, foot, FootLockOptions{}.blend_frames + 1))
      for (int j = (foot ? joint::RightLeg : joint::LeftLeg);
           j <= (foot ? joint::RightToeBase : joint::LeftToeBase); ++j)
        ASSERT_LT((rel(r.motion, f, j) - rel(m, f, j)).norm(), 1e-5) << f << " " << j;
  for (int f = 0; f < m.frames; ++f)
    for (int j = joint::Spine; j < joint::count; ++j)
      ASSERT_LT((rel(r.motion, f, j) - rel(m, f, j)).norm(), 1e-5);
  EXPECT_GT(r.report.root_offset_max, 0.3);  // 0.2 m/s for about 4 s of planted feet
  EXPECT_EQ(r.report.contact_frames[0], c.frames(0));
  EXPECT_EQ(r.report.out_of_reach_frames, 0);
}

double root_acceleration_rms(const Motion& m) {  // m/s², the Hips
  double sum = 0;
  for (int f = 1; f + 1 < m.frames; ++f) {
    Vec3 a = (m.position(f + 1, joint::Hips) - m.position(f, joint::Hips) * 2.0 +
              m.position(f - 1, joint::Hips)) *
             (m.fps * m.fps);
    sum += a.dot(a);
  }
  return std::sqrt(sum / (m.frames - 2));
}

TEST(FootLock, JitteryFeetDoNotShakeTheBody) {
  Motion m = walk(0.2);
  unsigned state = 12345;
  for (int f = 0; f < m.frames; ++f)
    for (int foot = 0; foot < 2; ++foot) {  // ±3 mm of horizontal jitter per frame, foot as a whole
      state = state * 1103515245u + 12345u;
      Vec3 d{0.003 * (((state >> 8) % 2001) / 1000.0 - 1.0), 0,
             0.003 * (((state >> 16) % 2001) / 1000.0 - 1.0)};
      for (int j : {foot ? joint::RightFoot : joint::LeftFoot,
                    foot ? joint::RightToeBase : joint::LeftToeBase})
        m.set(f, j, m.position(f, j) + d);
    }
  FootLockOptions smoothed, raw;
  smoothed.root_correction = raw.root_correction = true;
  raw.root_smoothing = 0;
  const double smooth = root_acceleration_rms(lock_feet(m, smoothed).motion),
               rough = root_acceleration_rms(lock_feet(m, raw).motion);
  std::printf(
      "jittery sliding walk: root acceleration RMS %.2f m/s² unlocked, %.2f locked, %.2f without "
      "root smoothing\n",
      root_acceleration_rms(m), smooth, rough);
  EXPECT_LT(smooth, 0.3 * rough);
  EXPECT_LT(planted_foot_speed(lock_feet(m).motion), 0.01);  // the leg IK takes up the jitter
}

TEST(FootLock, LegIkAloneStopsASlidingWalk) {
  const Motion m = walk(0.2);
  FootLockOptions o;  // the default: no root correction
  FootLockResult r = lock_feet(m, o);
  EXPECT_LT(planted_foot_speed(r.motion), 0.005);
  FootContacts c = detect_foot_contacts(m, o);
  EXPECT_LT(max_planted_step(r.motion, c), 1e-3);
  expect_leg_bones_kept(m, r.motion);
  EXPECT_EQ(r.report.root_offset_max, 0.0);
  // The foot is held where it is on average over the stance: half a stance of slide either way.
  EXPECT_NEAR(r.report.foot_correction_max, 0.5 * 0.2 * (kStance + 1) / kFps, 0.015);
  EXPECT_EQ(r.report.out_of_reach_frames, 0);
  for (int foot = 0; foot < 2; ++foot)
    for (int f : far_from_contact(c, foot, o.blend_frames + 1))
      for (int j = (foot ? joint::RightLeg : joint::LeftLeg);
           j <= (foot ? joint::RightToeBase : joint::LeftToeBase); ++j)
        ASSERT_EQ(r.motion.position(f, j).z, m.position(f, j).z) << f << " " << j;
  for (int f = 0; f < m.frames; ++f)
    for (int j : {0, 1, 5, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20})
      for (int a = 0; a < 3; ++a) ASSERT_EQ(r.motion.at(f, j)[a], m.at(f, j)[a]);
  // The release after a run is blended: no frame moves the ankle much faster than the swing does.
  double swing = 0, locked = 0;
  for (int f = 1; f < m.frames; ++f)
    for (int j : {joint::LeftFoot, joint::RightFoot})
      swing = std::max(swing, horizontal_step(m, f, j)),
      locked = std::max(locked, horizontal_step(r.motion, f, j));
  EXPECT_LT(locked, 2 * swing);
}

TEST(FootLock, AClipWithoutContactIsUnchanged) {
  Motion m = walk(0.0, 60);
  const Motion pose = walk(0.0, 1);
  for (int f = 0; f < m.frames; ++f)  // the same pose, gliding at 1 m/s: no foot is ever slow
    for (int j = 0; j < m.joints; ++j)
      m.set(f, j, pose.position(0, j) + Vec3{0, 0, 1.0 * f / kFps});
  FootLockResult r = lock_feet(m);
  EXPECT_EQ(r.motion.xyz, m.xyz);
  EXPECT_EQ(r.report.contact_frames[0] + r.report.contact_frames[1], 0);
  EXPECT_EQ(r.report.max_correction, 0.0);
  Motion one = walk(0.2, 1), none(kFps, 0, joint::count);
  EXPECT_EQ(lock_feet(one).motion.xyz, one.xyz);
  EXPECT_EQ(lock_feet(none).motion.frames, 0);
}

TEST(FootLock, APlantedClipIsUnchanged) {
  const Motion m = walk(0.0);
  FootLockResult r = lock_feet(m);
  EXPECT_LT(max_diff(r.motion, m), 1e-6);
  EXPECT_LT(r.report.max_correction, 1e-6);
  EXPECT_GT(r.report.contact_frames[0], 100);
}

TEST(FootLock, FillsShortGapsAndDropsShortRuns) {
  // Standing still; the left foot lifts 10 cm (straight up) in frames 20-21 (a gap of 2: filled),
  // 60-99 and 103-139, so frames 100-102 are a contact run of 3: dropped.
  Motion m(kFps, 140, joint::count);
  for (int f = 0; f < m.frames; ++f) {
    Vec3 hips{0, 0.95, 0};
    upper_body(m, f, hips);
    bool up = (f >= 20 && f < 22) || (f >= 60 && f < 100) || f >= 103;
    leg(m, f, 0, hips, {0.1, 0.08 + (up ? 0.1 : 0.0), 0.05});
    leg(m, f, 1, hips, {-0.1, 0.08, 0.05});
  }
  FootContacts c = detect_foot_contacts(m);
  EXPECT_EQ(c.runs(0), 1);
  EXPECT_EQ(c.frames(0), 60);
  EXPECT_TRUE(c.contact[0][20]);
  EXPECT_FALSE(c.contact[0][101]);
  EXPECT_EQ(c.runs(1), 1);
  EXPECT_EQ(c.frames(1), 140);
  FootLockOptions o;
  o.min_gap_frames = 0, o.min_contact_frames = 1;
  FootContacts raw = detect_foot_contacts(m, o);
  EXPECT_EQ(raw.runs(0), 3);
  EXPECT_EQ(raw.frames(0), 58 + 3);
}

TEST(FootLock, AnUnreachableTargetIsStretchLimited) {
  // Standing; the left foot slides sideways at 0.4 m/s for 4 s: no leg reaches back 1.6 m.
  Motion m(kFps, 240, joint::count);
  for (int f = 0; f < m.frames; ++f) {
    Vec3 hips{0.4 * f / kFps, 0.95, 0};
    upper_body(m, f, hips);
    leg(m, f, 0, hips, {hips.x + 0.1, 0.08, 0.05});
    double a = 2 * M_PI * f / kFps;  // the right foot circles at 1.3 m/s: never in contact
    leg(m, f, 1, hips, {hips.x - 0.1 + 0.2 * std::cos(a), 0.3, 0.05 + 0.2 * std::sin(a)});
  }
  FootLockResult r = lock_feet(m);
  EXPECT_GT(r.report.released_frames, 50);
  EXPECT_EQ(r.report.out_of_reach_frames, 0);  // let go of, not stretched straight
  expect_leg_bones_kept(m, r.motion);
  double stretch = 0, fastest = 0;
  for (int f = 0; f < m.frames; ++f) {
    const Vec3 hip = r.motion.position(f, joint::LeftUpLeg),
               ankle = r.motion.position(f, joint::LeftFoot);
    stretch = std::max(stretch, (ankle - hip).norm() / (kThigh + kShin));
    if (f > 0) fastest = std::max(fastest, horizontal_step(r.motion, f, joint::LeftFoot));
  }
  std::printf(
      "unreachable slide: %d frames let go of, leg at most %.3f of its length, ankle at "
      "most %.2f m/s (slide 0.40)\n",
      r.report.released_frames, stretch, fastest);
  EXPECT_LT(stretch, 0.996);
  EXPECT_LT(fastest, 1.0);  // no snap back: the foot is let go of over blend_frames
  EXPECT_EQ(r.report.contact_runs[1], 0);
}

// Share of joint-velocity power above 8 Hz (NaturalnessCues::high_frequency_share).
double high_share(const Motion& m) { return measure_cues(m).high_frequency_share; }

TEST(FootLock, AddsNoMotionOfItsOwn) {
  // A walk whose planted feet slide at 0.2 m/s and bob 5 mm up and down: the lock holds them in
  // all three axes, adds no power above 8 Hz (within 10 % of the unlocked motion's), and leaves
  // the root path alone.
  Motion m = walk(0.2);
  const FootContacts contacts = detect_foot_contacts(m);
  for (int f = 0; f < m.frames; ++f)
    for (int foot = 0; foot < 2; ++foot)
      if (contacts.contact[static_cast<std::size_t>(foot)][static_cast<std::size_t>(f)])
        for (int j : {foot ? joint::RightFoot : joint::LeftFoot,
                      foot ? joint::RightToeBase : joint::LeftToeBase})
          m.at(f, j)[1] += static_cast<float>(0.005 * std::sin(2 * M_PI * 2 * f / kFps));
  const FootLockResult r = lock_feet(m);
  double vertical = 0;
  for (int foot = 0; foot < 2; ++foot)
    for (int f = 1; f < m.frames; ++f)
      if (contacts.contact[static_cast<std::size_t>(foot)][static_cast<std::size_t>(f - 1)] &&
          contacts.contact[static_cast<std::size_t>(foot)][static_cast<std::size_t>(f)]) {
        const int j = foot ? joint::RightToeBase : joint::LeftToeBase;
        vertical =
            std::max(vertical, std::abs(r.motion.at(f, j)[1] - r.motion.at(f - 1, j)[1]) * kFps);
      }
  std::printf(
      "bobbing sliding walk: >8 Hz share %.4f unlocked, %.4f locked; planted toe at most "
      "%.4f m/s vertically\n",
      high_share(m), high_share(r.motion), vertical);
  EXPECT_LT(vertical, 0.01);
  EXPECT_LT(high_share(r.motion), 1.1 * high_share(m));
  for (int f = 0; f < m.frames; ++f)
    ASSERT_EQ(r.motion.position(f, joint::Hips).z, m.position(f, joint::Hips).z);
  EXPECT_EQ(r.report.root_offset_max, 0.0);
}

TEST(FootLock, OptionsAndReportAsJson) {
  FootLockOptions o;
  nlohmann::json j = o.to_json();
  EXPECT_EQ(j["contact_height"], 0.03);
  EXPECT_EQ(j["contact_speed"], 0.5);
  EXPECT_EQ(j["blend_frames"], 10);
  EXPECT_EQ(j["min_contact_frames"], 4);
  EXPECT_EQ(j["min_gap_frames"], 3);
  EXPECT_EQ(j["root_correction"], false);
  EXPECT_EQ(j["root_smoothing"], 3.0);
  nlohmann::json rep = lock_feet(walk(0.2)).report.to_json();
  for (const char* k :
       {"contact_frames", "contact_runs", "mean_correction_m", "max_correction_m",
        "root_offset_max_m", "foot_correction_max_m", "out_of_reach_frames", "released_frames"})
    EXPECT_TRUE(rep.contains(k)) << k;
  EXPECT_GT(rep["contact_frames"]["left"].get<int>(), 0);
  o.contact_speed = 0;
  EXPECT_THROW(lock_feet(walk(0.2), o), Error);
  EXPECT_THROW(lock_feet(Motion(kFps, 10, 5)), Error);
}

// Mean distance (m) between the joints of two clips, each taken relative to its Hips.
double pose_change(const Motion& a, const Motion& b) {
  double sum = 0;
  for (int f = 0; f < a.frames; ++f)
    for (int j = 0; j < a.joints; ++j)
      sum += ((a.position(f, j) - a.position(f, joint::Hips)) -
              (b.position(f, j) - b.position(f, joint::Hips)))
                 .norm();
  return sum / (static_cast<double>(a.frames) * a.joints);
}

TEST(FootLock, ARealTakeBarelyChanges) {
  NATLAB_REQUIRE_SHARED_DATA();
  const std::string path =
      test::shared_data() + "/bandai-namco/dataset-1/dataset-1_walk_normal_001.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const Motion m = import_bvh(path);
  double travelled = 0;
  for (int f = 1; f < m.frames; ++f) travelled += horizontal_step(m, f, joint::Hips) / m.fps;
  FootLockOptions with_root;
  with_root.root_correction = true;
  FootLockResult r = lock_feet(m, with_root);
  FootLockResult k = lock_feet(m);
  const double before = planted_foot_speed(m), after = planted_foot_speed(r.motion);
  std::printf(
      "%s: %d frames, hips travel %.2f m; planted-foot speed %.4f m/s -> %.4f (root correction) / "
      "%.4f (default, leg IK only)\n"
      "  root correction: pose change %.2f mm, root offset max %.0f mm, foot correction max %.1f "
      "mm, "
      "contact frames %d/%d\n"
      "  leg IK only: mean correction %.2f mm, max %.1f mm\n",
      std::filesystem::path(path).filename().c_str(), m.frames, travelled, before, after,
      planted_foot_speed(k.motion), 1e3 * pose_change(m, r.motion), 1e3 * r.report.root_offset_max,
      1e3 * r.report.foot_correction_max, r.report.contact_frames[0], r.report.contact_frames[1],
      1e3 * k.report.mean_correction, 1e3 * k.report.max_correction);
  EXPECT_LE(after, before);
  EXPECT_GT(r.report.contact_frames[0], m.frames / 4);
  expect_leg_bones_kept(m, r.motion);
  expect_leg_bones_kept(m, k.motion);
  // Real feet barely slide: the pose moves by well under a millimetre on average. The root
  // correction does shift the path: the contact joints' few centimetres of roll at each landing
  // and take-off add up (about 3 cm a step, 4 % of the way here).
  EXPECT_LT(pose_change(m, r.motion), 0.001);
  EXPECT_LT(r.report.root_offset_max, 0.06 * travelled);
  EXPECT_LT(k.report.mean_correction, 0.005);  // the leg IK alone: a few millimetres
}

}  // namespace
