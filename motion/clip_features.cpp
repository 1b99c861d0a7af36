#include "motion/clip_features.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/median.hpp"
#include "motion/motion_measures.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

namespace {

using J = std::vector<int>;

const J kLegs = {joint::LeftUpLeg,  joint::LeftLeg,  joint::LeftFoot,  joint::LeftToeBase,
                 joint::RightUpLeg, joint::RightLeg, joint::RightFoot, joint::RightToeBase};
const J kArms = {joint::LeftShoulder,  joint::LeftArm,  joint::LeftForeArm,  joint::LeftHand,
                 joint::RightShoulder, joint::RightArm, joint::RightForeArm, joint::RightHand};
const J kSpine = {joint::Spine, joint::Spine1, joint::Neck1, joint::Head};
const J kFeet = {joint::LeftFoot, joint::LeftToeBase, joint::RightFoot, joint::RightToeBase};

struct Part {
  const char* key;
  const char* words;
  const J* joints;
};
const std::array<Part, 3> kParts = {{{"legs", "the legs", &kLegs},
                                     {"arms", "the arms", &kArms},
                                     {"spine", "spine and head", &kSpine}}};

// The bone that ends at each joint (index = child joint), in words.
const char* bone_words(int child) {
  static const char* words[] = {"",
                                "left hip bone",
                                "left thigh",
                                "left shin",
                                "left foot",
                                "right hip bone",
                                "right thigh",
                                "right shin",
                                "right foot",
                                "lower back",
                                "upper back",
                                "chest to neck",
                                "neck",
                                "left collarbone",
                                "left shoulder",
                                "left upper arm",
                                "left forearm",
                                "right collarbone",
                                "right shoulder",
                                "right upper arm",
                                "right forearm"};
  return words[child];
}

std::string snake(std::string s) {
  for (char& c : s) c = c == ' ' ? '_' : c;
  return s;
}

// Collects names, words and values in one pass, so the list and the values cannot disagree.
struct Sink {
  std::vector<ClipFeatureInfo> info;
  std::vector<double> values;
  void add(std::string name, std::string label, std::string unit, std::string higher,
           std::string lower, double value) {
    info.push_back(
        {std::move(name), std::move(label), std::move(unit), std::move(higher), std::move(lower)});
    values.push_back(std::isfinite(value) ? value : 0.0);
  }
};

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double std_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double at = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(at);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (at - static_cast<double>(lo));
}

Vec3 horizontal(const Vec3& v) { return {v.x, 0, v.z}; }

// Bone lengths over the clip: per bone the coefficient of variation and the largest deviation
// from the bone's median length (mm), then the mean and largest CV over bones.
void bone_features(const Motion& m, Sink& out) {
  std::vector<double> cvs;
  for (auto [child, parent] : standard_skeleton().bones()) {
    std::vector<double> len(static_cast<std::size_t>(m.frames));
    for (int f = 0; f < m.frames; ++f)
      len[static_cast<std::size_t>(f)] = (m.position(f, child) - m.position(f, parent)).norm();
    const double mean = mean_of(len), med = median(len);
    double dev = 0;
    for (double l : len) dev = std::max(dev, std::abs(l - med));
    const double cv = mean > 0 ? std_of(len) / mean : 0;
    cvs.push_back(cv);
    const std::string w = bone_words(child);
    out.add("bone_cv_" + snake(w), w + " length CV", "", "the " + w + " changes length more",
            "the " + w + " changes length less", cv);
    out.add("bone_max_dev_" + snake(w), w + " length, largest deviation from its median", "mm",
            "the " + w + " strays further from its usual length",
            "the " + w + " stays closer to its usual length", dev * 1000);
  }
  out.add("bone_cv_mean", "bone length CV, mean over bones", "", "bones change length more",
          "bones change length less", mean_of(cvs));
  out.add("bone_cv_max", "bone length CV, largest over bones", "",
          "the most variable bone changes length more",
          "the most variable bone changes length less", *std::max_element(cvs.begin(), cvs.end()));
}

// Facing per frame: the horizontal across-vector (left minus right, hips and shoulders) crossed
// with up; a unit vector, or zero where the across-vector vanishes.
std::vector<Vec3> facing_vectors(const Motion& m) {
  std::vector<Vec3> out(static_cast<std::size_t>(m.frames));
  const Vec3 up{0, 1, 0};
  for (int f = 0; f < m.frames; ++f) {
    const Vec3 across = m.position(f, joint::LeftUpLeg) - m.position(f, joint::RightUpLeg) +
                        m.position(f, joint::LeftArm) - m.position(f, joint::RightArm);
    out[static_cast<std::size_t>(f)] = horizontal(across).cross(up).normalised();
  }
  return out;
}

double wrapped_angle(double a) { return std::remainder(a, 2 * M_PI); }

double degrees_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalised().dot(b.normalised()), -1.0, 1.0)) * 180.0 / M_PI;
}

// The root's path: horizontal speed, vertical motion, the curvature of the path and the turning
// of the facing (deg/s), and the travel direction relative to the facing.
void root_features(const Motion& m, Sink& out) {
  constexpr double kMoving = 0.15;  // m/s: slower frames have no travel direction
  const std::vector<Vec3> facing = facing_vectors(m);
  std::vector<double> speed, vertical, height, turn_path, turn_facing, rel_angle;
  double last_heading = std::nan("");
  for (int f = 1; f + 1 < m.frames; ++f) {
    const Vec3 v = (m.position(f + 1, joint::Hips) - m.position(f - 1, joint::Hips)) * (m.fps / 2);
    const Vec3 h = horizontal(v);
    speed.push_back(h.norm());
    vertical.push_back(v.y);
    height.push_back(m.position(f, joint::Hips).y);
    const Vec3& fa = facing[static_cast<std::size_t>(f)];
    const Vec3& fb = facing[static_cast<std::size_t>(f + 1)];
    if (fa.norm() > 0 && fb.norm() > 0)
      turn_facing.push_back(
          std::abs(wrapped_angle(std::atan2(fb.x, fb.z) - std::atan2(fa.x, fa.z))) * m.fps * 180.0 /
          M_PI);
    if (h.norm() < kMoving) {
      last_heading = std::nan("");
      continue;
    }
    const double heading = std::atan2(h.x, h.z);
    if (std::isfinite(last_heading))
      turn_path.push_back(std::abs(wrapped_angle(heading - last_heading)) * m.fps * 180.0 / M_PI);
    last_heading = heading;
    if (fa.norm() > 0) rel_angle.push_back(degrees_between(h, fa));
  }
  const double moving = static_cast<double>(rel_angle.size());
  auto share = [&](double lo, double hi) {
    if (rel_angle.empty()) return 0.0;
    return static_cast<double>(std::count_if(rel_angle.begin(), rel_angle.end(),
                                             [&](double a) { return a > lo && a <= hi; })) /
           moving;
  };
  const MotionMeasures measured = measure_motion(m);  // motion/motion_measures.hpp
  out.add("root_speed", "root speed along its path (sampled every 0.25 s)", "m/s",
          "the body travels faster", "the body travels slower", measured.root_speed_m_per_s);
  out.add("travel_along_facing", "displacement along the facing per metre of path", "",
          "the body travels more the way it faces", "the body travels less the way it faces",
          measured.forward_m / std::max(measured.path_m, 0.05));
  out.add("gait_periodicity", "periodicity of the steps (autocorrelation of foot heights)", "",
          "the steps are more regular", "the steps are less regular", measured.gait_periodicity);
  out.add("feet_speed_mean", "horizontal speed of ankles and toes, mean", "m/s",
          "the feet move faster over the floor", "the feet move slower over the floor",
          measured.foot_speed_m_per_s);
  out.add("root_speed_sd", "root speed, standard deviation", "m/s",
          "the travelling speed varies more", "the travelling speed varies less", std_of(speed));
  out.add("root_moving_share", "share of frames travelling (> 0.15 m/s)", "",
          "the body travels more of the time", "the body stands in place more of the time",
          moving / static_cast<double>(std::max<std::size_t>(speed.size(), 1)));
  out.add("root_vertical_speed_sd", "root vertical speed, standard deviation", "m/s",
          "the hips bob up and down faster", "the hips bob up and down slower", std_of(vertical));
  out.add("root_height_sd", "root height, standard deviation", "m", "the hips change height more",
          "the hips change height less", std_of(height));
  out.add("root_path_curvature", "turning of the travel direction, mean", "deg/s",
          "the path curves more", "the path runs straighter", mean_of(turn_path));
  out.add("facing_turn_rate", "turning of the facing direction, mean", "deg/s",
          "the body turns faster", "the body turns slower", mean_of(turn_facing));
  out.add("travel_angle_mean", "angle between travel and facing, mean", "deg",
          "the body travels less in the direction it faces",
          "the body travels more in the direction it faces", mean_of(rel_angle));
  out.add("travel_backwards_share", "share of travel backwards (> 120 deg from facing)", "",
          "the body travels backwards more often", "the body travels backwards less often",
          share(120, 180.1));
  out.add("travel_sideways_share", "share of travel sideways (60-120 deg from facing)", "",
          "the body travels sideways more often", "the body travels sideways less often",
          share(60, 120));
}

// Foot contact and foot height. The floor is the clip's lowest foot height; a foot joint is
// planted in a frame when it is within 3 cm of the floor and moves slower than 0.3 m/s.
void foot_features(const Motion& m, Sink& out) {
  std::vector<double> lowest;
  for (int f = 0; f < m.frames; ++f) {
    double y = std::numeric_limits<double>::infinity();
    for (int j : kFeet) y = std::min(y, m.position(f, j).y);
    lowest.push_back(y);
  }
  const double floor = *std::min_element(lowest.begin(), lowest.end());
  long contact = 0, both = 0, frames = 0;
  std::vector<double> planted_height, slide, lift;
  for (int side = 0; side < 2; ++side) {
    double top = 0;
    for (int f = 0; f < m.frames; ++f)
      top = std::max(top, m.position(f, kFeet[static_cast<std::size_t>(2 * side)]).y - floor);
    lift.push_back(top);
  }
  for (int f = 1; f + 1 < m.frames; ++f, ++frames) {
    int feet_down = 0;
    for (int side = 0; side < 2; ++side) {
      bool down = false;
      for (int k = 0; k < 2; ++k) {
        const int j = kFeet[static_cast<std::size_t>(2 * side + k)];
        const double y = m.position(f, j).y;
        if (y > floor + 0.03) continue;
        const double v =
            horizontal(m.position(f + 1, j) - m.position(f - 1, j)).norm() * (m.fps / 2);
        slide.push_back(v);
        if (v < 0.3) {
          down = true;
          planted_height.push_back(y);
        }
      }
      feet_down += down;
    }
    contact += feet_down > 0;
    both += feet_down == 2;
  }
  const double n = static_cast<double>(std::max(frames, 1L));
  out.add("foot_contact_share", "share of frames with a planted foot", "",
          "a foot is planted more of the time", "a foot is planted less of the time",
          static_cast<double>(contact) / n);
  out.add("foot_double_support_share", "share of frames with both feet planted", "",
          "both feet are planted more of the time", "both feet are planted less of the time",
          static_cast<double>(both) / n);
  out.add("foot_lowest_height_mean", "height of the lowest foot joint, mean", "m",
          "the lowest foot is higher above y = 0",
          "the lowest foot is lower (nearer or below y = 0)", mean_of(lowest));
  out.add("foot_lowest_height_range", "height of the lowest foot joint, 5-95 % range", "m",
          "the lowest foot rises and sinks more", "the lowest foot stays at a steadier height",
          quantile(lowest, 0.95) - quantile(lowest, 0.05));
  out.add("planted_foot_height", "height of planted foot joints, median", "m",
          "planted feet are higher above y = 0", "planted feet are lower (nearer or below y = 0)",
          median(planted_height));
  out.add("planted_foot_slide", "horizontal speed of foot joints near the floor, median", "m/s",
          "feet near the floor slide more", "feet near the floor slide less", median(slide));
  out.add("foot_lift", "highest foot above the floor, mean of both feet", "m",
          "the feet are lifted higher", "the feet are lifted less", mean_of(lift));
}

// Mean magnitude of the k-th finite difference (x fps^k) over the given joints.
double mean_derivative(const Motion& m, const J& joints, int order) {
  static const std::array<std::array<double, 4>, 3> kCoef = {
      {{-1, 1, 0, 0}, {1, -2, 1, 0}, {-1, 3, -3, 1}}};
  const auto& c = kCoef[static_cast<std::size_t>(order - 1)];
  double sum = 0;
  long n = 0;
  for (int j : joints)
    for (int f = 0; f + order < m.frames; ++f, ++n) {
      Vec3 d;
      for (int k = 0; k <= order; ++k)
        d = d + m.position(f + k, j) * c[static_cast<std::size_t>(k)];
      sum += d.norm();
    }
  return n ? sum / static_cast<double>(n) * std::pow(m.fps, order) : 0;
}

// Speed, acceleration and jerk per body part, and how far each part moves around the hips.
void kinematic_features(const Motion& m, Sink& out) {
  for (const Part& p : kParts) {
    const std::string k = p.key, w = p.words;
    out.add(k + "_speed", w + ": joint speed, mean", "m/s", w + " move faster", w + " move slower",
            mean_derivative(m, *p.joints, 1));
    out.add(k + "_acceleration", w + ": joint acceleration, mean", "m/s^2",
            w + " accelerate harder", w + " accelerate more gently",
            mean_derivative(m, *p.joints, 2));
    out.add(k + "_jerk", w + ": joint jerk, mean", "m/s^3", w + " move more jerkily",
            w + " move more smoothly", mean_derivative(m, *p.joints, 3));
    double spread = 0;
    for (int j : *p.joints) {
      std::array<std::vector<double>, 3> axis;
      for (int f = 0; f < m.frames; ++f) {
        const Vec3 r = m.position(f, j) - m.position(f, joint::Hips);
        axis[0].push_back(r.x), axis[1].push_back(r.y), axis[2].push_back(r.z);
      }
      const double s0 = std_of(axis[0]), s1 = std_of(axis[1]), s2 = std_of(axis[2]);
      spread += std::sqrt(s0 * s0 + s1 * s1 + s2 * s2);
    }
    out.add(k + "_spread", w + ": spread of joint positions around the hips", "m",
            w + " move through a larger space", w + " move through a smaller space",
            spread / static_cast<double>(p.joints->size()));
  }
}

// One-sided power spectrum (Hann window, mean removed) of a channel's frame differences;
// bin k is at k * fps / N Hz.
std::vector<double> velocity_power(const std::vector<double>& x, const std::vector<double>& cosine,
                                   const std::vector<double>& sine) {
  const std::size_t n = x.size(), bins = n / 2 + 1;
  std::vector<double> p(bins);
  for (std::size_t k = 0; k < bins; ++k) {
    double re = 0, im = 0;
    std::size_t idx = 0;
    for (std::size_t i = 0; i < n; ++i) {
      re += x[i] * cosine[idx];
      im -= x[i] * sine[idx];
      idx += k;
      if (idx >= n) idx -= n;
    }
    p[k] = (k == 0 || 2 * k == n ? 1.0 : 2.0) * (re * re + im * im);
  }
  return p;
}

// Shares of joint-velocity power above 4 and 8 Hz, per body part and over all joints.
void spectral_features(const Motion& m, Sink& out) {
  const std::size_t n = static_cast<std::size_t>(m.frames - 1);
  std::vector<double> hann(n), cosine(n), sine(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    hann[i] = 0.5 * (1 - std::cos(2 * M_PI * t / static_cast<double>(n - 1)));
    cosine[i] = std::cos(2 * M_PI * t / static_cast<double>(n));
    sine[i] = std::sin(2 * M_PI * t / static_cast<double>(n));
  }
  // power[j] = {total, above 4 Hz, above 8 Hz}
  std::vector<std::array<double, 3>> power(static_cast<std::size_t>(m.joints), {0, 0, 0});
  std::vector<double> x(n);
  for (int j = 0; j < m.joints; ++j)
    for (int a = 0; a < 3; ++a) {
      double mean = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const int f = static_cast<int>(i);
        x[i] = static_cast<double>(m.at(f + 1, j)[a]) - m.at(f, j)[a];
        mean += x[i];
      }
      mean /= static_cast<double>(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = (x[i] - mean) * hann[i];
      const std::vector<double> p = velocity_power(x, cosine, sine);
      auto& acc = power[static_cast<std::size_t>(j)];
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double hz = static_cast<double>(k) * m.fps / static_cast<double>(n);
        acc[0] += p[k];
        if (hz > 4) acc[1] += p[k];
        if (hz > 8) acc[2] += p[k];
      }
    }
  J all(static_cast<std::size_t>(m.joints));
  for (int j = 0; j < m.joints; ++j) all[static_cast<std::size_t>(j)] = j;
  std::vector<Part> parts(kParts.begin(), kParts.end());
  parts.push_back({"all", "all joints", &all});
  for (const Part& p : parts)
    for (int band = 1; band <= 2; ++band) {
      double total = 0, high = 0;
      for (int j : *p.joints) {
        total += power[static_cast<std::size_t>(j)][0];
        high += power[static_cast<std::size_t>(j)][static_cast<std::size_t>(band)];
      }
      const std::string hz = band == 1 ? "4" : "8", w = p.words;
      out.add(std::string(p.key) + "_velocity_above_" + hz + "hz",
              w + ": share of velocity power above " + hz + " Hz", "",
              w + " shake more (velocity above " + hz + " Hz)",
              w + " shake less (velocity above " + hz + " Hz)", total > 0 ? high / total : 0);
    }
}

// Angle (deg) between two segments a→b and b→c: 0 when straight.
double bend(const Motion& m, int f, int a, int b, int c) {
  return degrees_between(m.position(f, b) - m.position(f, a), m.position(f, c) - m.position(f, b));
}

// Knee, elbow and hip flexion: per joint the mean angle and its range (max - min) over the clip.
void angle_features(const Motion& m, Sink& out) {
  struct Angle {
    const char *key, *words;
    int a, b, c;  // bend at b; hip flexion: thigh against the trunk's downward axis
    bool hip;
  };
  const Angle angles[] = {
      {"left_knee", "left knee", joint::LeftUpLeg, joint::LeftLeg, joint::LeftFoot, false},
      {"right_knee", "right knee", joint::RightUpLeg, joint::RightLeg, joint::RightFoot, false},
      {"left_elbow", "left elbow", joint::LeftArm, joint::LeftForeArm, joint::LeftHand, false},
      {"right_elbow", "right elbow", joint::RightArm, joint::RightForeArm, joint::RightHand, false},
      {"left_hip", "left hip", joint::LeftUpLeg, joint::LeftLeg, 0, true},
      {"right_hip", "right hip", joint::RightUpLeg, joint::RightLeg, 0, true}};
  for (const Angle& g : angles) {
    std::vector<double> v;
    for (int f = 0; f < m.frames; ++f)
      v.push_back(g.hip ? degrees_between(m.position(f, joint::Hips) - m.position(f, joint::Spine),
                                          m.position(f, g.b) - m.position(f, g.a))
                        : bend(m, f, g.a, g.b, g.c));
    const std::string k = g.key, w = g.words;
    out.add(k + "_flexion_mean", w + " flexion, mean", "deg", "the " + w + " is bent more",
            "the " + w + " is held straighter", mean_of(v));
    out.add(k + "_flexion_range", w + " flexion, range over the clip", "deg",
            "the " + w + " bends through a wider range",
            "the " + w + " bends through a narrower range",
            *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end()));
  }
}

void alternation_features(const Motion& m, Sink& out) {
  J all(static_cast<std::size_t>(m.joints));
  for (int j = 0; j < m.joints; ++j) all[static_cast<std::size_t>(j)] = j;
  double worst = 1;
  for (int j = 0; j < m.joints; ++j) worst = std::min(worst, odd_even_acceleration_ratio(m, {j}));
  const std::string more = "accelerations alternate less between odd and even frames";
  const std::string less = "accelerations alternate more between odd and even frames";
  out.add("odd_even_acceleration_ratio", "odd/even-frame acceleration ratio, all joints (1: none)",
          "", more, less, odd_even_acceleration_ratio(m, all));
  out.add("odd_even_acceleration_ratio_root", "odd/even-frame acceleration ratio of the hips", "",
          "the hips' " + more, "the hips' " + less, odd_even_acceleration_ratio(m, {joint::Hips}));
  out.add("odd_even_acceleration_ratio_min", "odd/even-frame acceleration ratio, lowest joint", "",
          "the most alternating joint's " + more, "the most alternating joint's " + less, worst);
}

Sink measure(const Motion& m) {
  if (m.joints != joint::count)
    throw Error("clip features need the 21-joint standard skeleton, not " +
                std::to_string(m.joints) + " joints");
  if (m.frames < 8)
    throw Error("clip features need at least 8 frames, not " + std::to_string(m.frames));
  Sink s;
  bone_features(m, s);
  root_features(m, s);
  foot_features(m, s);
  kinematic_features(m, s);
  spectral_features(m, s);
  angle_features(m, s);
  alternation_features(m, s);
  return s;
}

}  // namespace

double odd_even_acceleration_ratio(const Motion& m, const std::vector<int>& joints) {
  double odd = 0, even = 0;
  long n_odd = 0, n_even = 0;
  for (int j : joints)
    for (int f = 1; f + 1 < m.frames; ++f) {
      const double a = (m.position(f + 1, j) - m.position(f, j) * 2 + m.position(f - 1, j)).norm();
      (f % 2 ? odd : even) += a;
      ++(f % 2 ? n_odd : n_even);
    }
  if (n_odd == 0 || n_even == 0) return 1;
  odd /= static_cast<double>(n_odd), even /= static_cast<double>(n_even);
  if (odd <= 0 && even <= 0) return 1;
  return std::min(odd, even) / std::max(odd, even);
}

const std::vector<ClipFeatureInfo>& clip_feature_info() {
  static const std::vector<ClipFeatureInfo> info = [] {
    // A standing figure, still: every family reports its names without dividing by zero.
    Motion m(60, 8, joint::count);
    const auto& parents = standard_skeleton().parents;
    for (int f = 0; f < m.frames; ++f)
      for (int j = 1; j < m.joints; ++j) {
        const Vec3 p = m.position(f, parents[static_cast<std::size_t>(j)]);
        m.set(f, j, p + Vec3{0.01 * (j % 3), 0.1, 0.01 * (j % 5)});
      }
    return measure(m).info;
  }();
  return info;
}

ClipFeatures measure_clip_features(const Motion& motion) { return {measure(motion).values}; }

}  // namespace natlab
