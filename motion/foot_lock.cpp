#include "motion/foot_lock.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/field_check.hpp"
#include "motion/skeleton.hpp"
#include "motion/two_bone_ik.hpp"
#include "motion/vec3.hpp"

namespace natlab {

namespace {

constexpr int kHip[2] = {joint::LeftUpLeg, joint::RightUpLeg};
constexpr int kKnee[2] = {joint::LeftLeg, joint::RightLeg};
constexpr int kAnkle[2] = {joint::LeftFoot, joint::RightFoot};
constexpr int kToe[2] = {joint::LeftToeBase, joint::RightToeBase};

void check(const Motion& m, const FootLockOptions& o) {
  if (m.joints != joint::count)
    throw Error("foot lock needs the 21-joint standard skeleton, not " + std::to_string(m.joints) +
                " joints");
  if (!(m.fps > 0)) throw Error("foot lock needs a positive frame rate");
  try {
    o.validate();
  } catch (const FieldError& e) {
    throw Error(std::string("foot lock: ") + e.what());
  }
}

// Horizontal speed (m/s) of one joint per frame: central differences, one-sided at the ends,
// then a centred moving average of `window` frames (truncated at the ends).
std::vector<double> smoothed_speed(const Motion& m, int j, int window) {
  const int n = m.frames;
  std::vector<double> v(static_cast<std::size_t>(n), 0.0);
  if (n < 2) return v;
  for (int f = 0; f < n; ++f) {
    int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    const float* p = m.at(a, j);
    const float* q = m.at(b, j);
    v[static_cast<std::size_t>(f)] =
        std::hypot(double(q[0]) - p[0], double(q[2]) - p[2]) * m.fps / (b - a);
  }
  const int half = window / 2;
  if (half == 0) return v;
  std::vector<double> s(v.size());
  for (int f = 0; f < n; ++f) {
    double sum = 0;
    int k = 0;
    for (int g = std::max(0, f - half); g <= std::min(n - 1, f + half); ++g)
      sum += v[static_cast<std::size_t>(g)], ++k;
    s[static_cast<std::size_t>(f)] = sum / k;
  }
  return s;
}

// The per-joint contact test and, per foot, which joint carries the contact in each frame.
struct FootState {
  std::vector<bool> ankle, toe;  // raw per-joint contact (low and slow)
  std::vector<double> ankle_speed, toe_speed;
  std::vector<bool> contact;  // after filling and dropping
  int contact_joint(int foot, int f) const {
    auto i = static_cast<std::size_t>(f);
    if (toe[i]) return kToe[foot];
    if (ankle[i]) return kAnkle[foot];
    return toe_speed[i] <= ankle_speed[i] ? kToe[foot] : kAnkle[foot];
  }
};

std::vector<bool> joint_contact(const Motion& m, int j, const std::vector<double>& speed,
                                const FootLockOptions& o) {
  double floor = 1e30;
  for (int f = 0; f < m.frames; ++f) floor = std::min(floor, static_cast<double>(m.at(f, j)[1]));
  std::vector<bool> c(static_cast<std::size_t>(m.frames));
  for (int f = 0; f < m.frames; ++f)
    c[static_cast<std::size_t>(f)] = m.at(f, j)[1] <= floor + o.contact_height &&
                                     speed[static_cast<std::size_t>(f)] < o.contact_speed;
  return c;
}

// Runs [first, last] of true values.
std::vector<std::pair<int, int>> runs_of(const std::vector<bool>& c) {
  std::vector<std::pair<int, int>> r;
  const int n = static_cast<int>(c.size());
  for (int f = 0; f < n;) {
    if (!c[static_cast<std::size_t>(f)]) {
      ++f;
      continue;
    }
    int g = f;
    while (g + 1 < n && c[static_cast<std::size_t>(g + 1)]) ++g;
    r.emplace_back(f, g);
    f = g + 1;
  }
  return r;
}

void clean(std::vector<bool>& c, const FootLockOptions& o) {
  auto r = runs_of(c);
  for (std::size_t k = 0; k + 1 < r.size();
       ++k)  // gaps between two runs only, not at the clip's ends
    if (r[k + 1].first - r[k].second - 1 < o.min_gap_frames)
      for (int f = r[k].second + 1; f < r[k + 1].first; ++f) c[static_cast<std::size_t>(f)] = true;
  for (auto [a, b] : runs_of(c))
    if (b - a + 1 < o.min_contact_frames)
      for (int f = a; f <= b; ++f) c[static_cast<std::size_t>(f)] = false;
}

std::array<FootState, 2> detect(const Motion& m, const FootLockOptions& o) {
  std::array<FootState, 2> s;
  for (int foot = 0; foot < 2; ++foot) {
    FootState& st = s[static_cast<std::size_t>(foot)];
    st.ankle_speed = smoothed_speed(m, kAnkle[foot], o.speed_smoothing);
    st.toe_speed = smoothed_speed(m, kToe[foot], o.speed_smoothing);
    st.ankle = joint_contact(m, kAnkle[foot], st.ankle_speed, o);
    st.toe = joint_contact(m, kToe[foot], st.toe_speed, o);
    st.contact.resize(static_cast<std::size_t>(m.frames));
    for (std::size_t f = 0; f < st.contact.size(); ++f) st.contact[f] = st.ankle[f] || st.toe[f];
    clean(st.contact, o);
  }
  return s;
}

// Horizontal step (x, z) of the foot's contact joint from frame f - 1 to f.
std::pair<double, double> step(const Motion& m, const FootState& st, int foot, int f) {
  int j = st.contact_joint(foot, f);
  const float* p = m.at(f - 1, j);
  const float* q = m.at(f, j);
  return {double(q[0]) - p[0], double(q[2]) - p[2]};
}

constexpr double kReachTolerance = 1e-3;  // metres: a shorter miss is not counted as out of reach
// A leg is let go of before it is straight: a fully stretched knee snaps visibly.
constexpr double kMaxStretch = 0.995;

// Gaussian smoothing (sigma in frames; 0: none) that keeps the sum: a step near the clip's
// ends is spread over the frames that exist.
std::vector<double> gaussian(const std::vector<double>& v, double sigma) {
  if (sigma <= 0 || v.size() < 2) return v;
  const int n = static_cast<int>(v.size()), r = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> out(v.size(), 0.0);
  for (int g = 0; g < n; ++g) {
    if (v[static_cast<std::size_t>(g)] == 0) continue;
    double total = 0;
    for (int f = std::max(1, g - r); f <= std::min(n - 1, g + r); ++f)
      total += std::exp(-0.5 * (f - g) * (f - g) / (sigma * sigma));
    for (int f = std::max(1, g - r); f <= std::min(n - 1, g + r); ++f)
      out[static_cast<std::size_t>(f)] += v[static_cast<std::size_t>(g)] *
                                          std::exp(-0.5 * (f - g) * (f - g) / (sigma * sigma)) /
                                          total;
  }
  return out;
}

// The correction that holds one contact run's contact joint still (x, y and z): the negative of
// its accumulated step, centred on the run so the foot stays where it is on average, carried on
// unchanged into the ramps around the run.
struct RunCorrection {
  int first, last;                // the run
  int ramp_in_from, ramp_out_to;  // the ramps' outer ends
  std::vector<Vec3> inside;       // per frame of the run
};

RunCorrection run_correction(const Motion& m, const FootState& fs, int foot, int a, int b) {
  RunCorrection r{a, b, a, b, std::vector<Vec3>(static_cast<std::size_t>(b - a + 1))};
  Vec3 mean;
  for (int f = a + 1; f <= b; ++f) {
    const int j = fs.contact_joint(foot, f);
    r.inside[static_cast<std::size_t>(f - a)] =
        r.inside[static_cast<std::size_t>(f - a - 1)] - (m.position(f, j) - m.position(f - 1, j));
  }
  for (const Vec3& c : r.inside) mean = mean + c * (1.0 / static_cast<double>(r.inside.size()));
  for (Vec3& c : r.inside) c = c - mean;
  return r;
}

// The ramps of neighbouring runs share the gap between them: each gets at most half.
void place_ramps(std::vector<RunCorrection>& runs, int frames, int blend) {
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const int before = k == 0 ? runs[k].first : (runs[k].first - runs[k - 1].last - 1) / 2;
    const int after = k + 1 == runs.size() ? frames - 1 - runs[k].last
                                           : (runs[k + 1].first - runs[k].last - 1) / 2;
    runs[k].ramp_in_from = runs[k].first - std::min(blend, before);
    runs[k].ramp_out_to = runs[k].last + std::min(blend, after);
  }
}

// Per frame, the correction of the foot. Inside a run it holds the contact joint still. In the
// ramps around it, a cubic Hermite curve takes it from its value and rate of change at the run's
// end to zero: the foot's velocity runs on continuously (from zero inside the run to its own
// path's), where fading a constant would stop a moving foot dead at the run's first frame; and a
// foot that was planted still is not changed at all.
std::vector<Vec3> foot_correction(const std::vector<RunCorrection>& runs, int frames) {
  std::vector<Vec3> c(static_cast<std::size_t>(frames));
  auto hermite = [](const Vec3& value, const Vec3& rate, int length, int i) {
    const double t = static_cast<double>(i) / (length + 1);
    return value * (2 * t * t * t - 3 * t * t + 1) +
           rate * ((t * t * t - 2 * t * t + t) * (length + 1));
  };
  for (const RunCorrection& r : runs) {
    const std::size_t n = r.inside.size();
    for (int f = r.first; f <= r.last; ++f)
      c[static_cast<std::size_t>(f)] = r.inside[static_cast<std::size_t>(f - r.first)];
    const Vec3 rate_in = n > 1 ? r.inside[0] - r.inside[1] : Vec3{};  // per frame, backwards
    const Vec3 rate_out = n > 1 ? r.inside[n - 1] - r.inside[n - 2] : Vec3{};
    const int in = r.first - r.ramp_in_from, out = r.ramp_out_to - r.last;
    for (int i = 1; i <= in; ++i)
      c[static_cast<std::size_t>(r.first - i)] = hermite(r.inside.front(), rate_in, in, i);
    for (int i = 1; i <= out; ++i)
      c[static_cast<std::size_t>(r.last + i)] = hermite(r.inside.back(), rate_out, out, i);
  }
  return c;
}

// Where the leg cannot reach the whole correction, the foot is let go of smoothly: per frame the
// reachable share, eroded (a running minimum over ±window) and then averaged over ±window, so the
// share falls before the frame that needs it and no frame gets more than it can reach by much.
std::vector<double> reach_weights(const std::vector<double>& share, int window) {
  const int n = static_cast<int>(share.size());
  std::vector<double> eroded(share.size()), smooth(share.size());
  for (int f = 0; f < n; ++f) {
    double lo = 1;
    for (int g = std::max(0, f - window); g <= std::min(n - 1, f + window); ++g)
      lo = std::min(lo, share[static_cast<std::size_t>(g)]);
    eroded[static_cast<std::size_t>(f)] = lo;
  }
  for (int f = 0; f < n; ++f) {
    double sum = 0;
    int k = 0;
    for (int g = std::max(0, f - window); g <= std::min(n - 1, f + window); ++g)
      sum += eroded[static_cast<std::size_t>(g)], ++k;
    smooth[static_cast<std::size_t>(f)] = sum / k;
  }
  return smooth;
}

void lock_one_foot(Motion& out, const FootState& fs, int foot, const FootLockOptions& o,
                   FootLockReport& rep) {
  const int n = out.frames;
  std::vector<RunCorrection> runs;
  for (auto [a, b] : runs_of(fs.contact)) runs.push_back(run_correction(out, fs, foot, a, b));
  if (runs.empty()) return;
  place_ramps(runs, n, o.blend_frames);
  std::vector<Vec3> c = foot_correction(runs, n);
  const double thigh = (out.position(0, kKnee[foot]) - out.position(0, kHip[foot])).norm();
  const double shin = (out.position(0, kAnkle[foot]) - out.position(0, kKnee[foot])).norm();
  std::vector<double> share(static_cast<std::size_t>(n), 1.0);
  for (int f = 0; f < n; ++f)
    share[static_cast<std::size_t>(f)] =
        reachable_share(out.position(f, kHip[foot]), out.position(f, kAnkle[foot]),
                        c[static_cast<std::size_t>(f)], kMaxStretch * (thigh + shin));
  const std::vector<double> weight = reach_weights(share, std::max(1, o.blend_frames));
  for (int f = 0; f < n; ++f) {
    const Vec3 d = c[static_cast<std::size_t>(f)] * weight[static_cast<std::size_t>(f)];
    if (d.norm() == 0) continue;
    rep.foot_correction_max = std::max(rep.foot_correction_max, d.norm());
    const Vec3 hip = out.position(f, kHip[foot]), knee0 = out.position(f, kKnee[foot]);
    const Vec3 ankle0 = out.position(f, kAnkle[foot]), toe0 = out.position(f, kToe[foot]);
    const Vec3 lateral = out.position(f, kHip[0]) - out.position(f, kHip[1]);  // towards the left
    const LimbPose leg = solve_two_bone(hip, (knee0 - hip).norm(), (ankle0 - knee0).norm(),
                                        ankle0 + d, knee0, lateral.cross({0, 1, 0}));
    if (leg.miss > kReachTolerance) ++rep.out_of_reach_frames;
    if (weight[static_cast<std::size_t>(f)] < 1 - 1e-9 &&
        c[static_cast<std::size_t>(f)].norm() > 0 && share[static_cast<std::size_t>(f)] < 1)
      ++rep.released_frames;
    out.set(f, kKnee[foot], leg.middle);
    out.set(f, kAnkle[foot], leg.end);
    out.set(f, kToe[foot], toe0 + (leg.end - ankle0));
  }
}

}  // namespace

nlohmann::json FootLockOptions::to_json() const {
  return {{"algorithm",
           "contacts + run-centred hold with Hermite ramps + two-bone leg IK (natlab "
           "foot_lock 2)"},
          {"contact_height", contact_height},
          {"contact_speed", contact_speed},
          {"speed_smoothing", speed_smoothing},
          {"min_gap_frames", min_gap_frames},
          {"min_contact_frames", min_contact_frames},
          {"blend_frames", blend_frames},
          {"root_correction", root_correction},
          {"root_smoothing", root_smoothing}};
}

nlohmann::json FootLockReport::to_json() const {
  return {{"contact_frames", {{"left", contact_frames[0]}, {"right", contact_frames[1]}}},
          {"contact_runs", {{"left", contact_runs[0]}, {"right", contact_runs[1]}}},
          {"mean_correction_m", mean_correction},
          {"max_correction_m", max_correction},
          {"root_offset_max_m", root_offset_max},
          {"foot_correction_max_m", foot_correction_max},
          {"out_of_reach_frames", out_of_reach_frames},
          {"released_frames", released_frames}};
}

int FootContacts::frames(int foot) const {
  const auto& c = contact.at(static_cast<std::size_t>(foot));
  return static_cast<int>(std::count(c.begin(), c.end(), true));
}

int FootContacts::runs(int foot) const {
  return static_cast<int>(runs_of(contact.at(static_cast<std::size_t>(foot))).size());
}

FootContacts detect_foot_contacts(const Motion& m, const FootLockOptions& o) {
  check(m, o);
  auto s = detect(m, o);
  FootContacts c;
  for (std::size_t k = 0; k < 2; ++k) c.contact[k] = std::move(s[k].contact);
  return c;
}

// The ranges of the protocol's [stimuli.foot_lock] keys, stated here once.
void FootLockOptions::validate() const {
  require_in_range("contact_height", contact_height, 0.0, 1.0);
  require_in_range("contact_speed", contact_speed, 0.0, 100.0, true);
  require_in_range("speed_smoothing", static_cast<long>(speed_smoothing), 1, 61);
  require_in_range("min_gap_frames", static_cast<long>(min_gap_frames), 0, 1000);
  require_in_range("min_contact_frames", static_cast<long>(min_contact_frames), 1, 1000);
  require_in_range("blend_frames", static_cast<long>(blend_frames), 0, 1000);
  require_in_range("root_smoothing", root_smoothing, 0.0, 60.0);
}

FootLockResult lock_feet(const Motion& m, const FootLockOptions& o) {
  check(m, o);
  FootLockResult r{m, {}};
  Motion& out = r.motion;
  FootLockReport& rep = r.report;
  const int n = m.frames;
  const auto st = detect(m, o);
  for (int foot = 0; foot < 2; ++foot) {
    const auto& c = st[static_cast<std::size_t>(foot)].contact;
    rep.contact_frames[static_cast<std::size_t>(foot)] =
        static_cast<int>(std::count(c.begin(), c.end(), true));
    rep.contact_runs[static_cast<std::size_t>(foot)] = static_cast<int>(runs_of(c).size());
  }
  auto planted = [&](int foot, int f) {  // planted from frame f - 1 to f
    const auto& c = st[static_cast<std::size_t>(foot)].contact;
    return c[static_cast<std::size_t>(f - 1)] && c[static_cast<std::size_t>(f)];
  };

  // Step 2: the shared slide out of the whole body: per frame the mean step of the planted
  // feet (0 where none is planted), smoothed, accumulated.
  if (o.root_correction) {
    std::vector<double> sx(static_cast<std::size_t>(n), 0.0), sz(static_cast<std::size_t>(n), 0.0);
    for (int f = 1; f < n; ++f) {
      int k = 0;
      for (int foot = 0; foot < 2; ++foot)
        if (planted(foot, f)) {
          auto [dx, dz] = step(m, st[static_cast<std::size_t>(foot)], foot, f);
          sx[static_cast<std::size_t>(f)] += dx, sz[static_cast<std::size_t>(f)] += dz, ++k;
        }
      if (k) sx[static_cast<std::size_t>(f)] /= k, sz[static_cast<std::size_t>(f)] /= k;
    }
    sx = gaussian(sx, o.root_smoothing), sz = gaussian(sz, o.root_smoothing);
    double ox = 0, oz = 0;
    for (int f = 1; f < n; ++f) {
      ox -= sx[static_cast<std::size_t>(f)], oz -= sz[static_cast<std::size_t>(f)];
      rep.root_offset_max = std::max(rep.root_offset_max, std::hypot(ox, oz));
      if (ox == 0 && oz == 0) continue;
      for (int j = 0; j < out.joints; ++j) {
        float* p = out.at(f, j);
        p[0] = static_cast<float>(p[0] + ox);
        p[2] = static_cast<float>(p[2] + oz);
      }
    }
  }

  // Step 3: each foot held where its contact joint is on average over the run, released and
  // caught again by smooth ramps, placed by the leg IK.
  for (int foot = 0; foot < 2; ++foot)
    lock_one_foot(out, st[static_cast<std::size_t>(foot)], foot, o, rep);

  double sum = 0;
  for (std::size_t i = 0; i < out.xyz.size(); i += 3) {
    double e = std::sqrt(std::pow(double(out.xyz[i]) - m.xyz[i], 2) +
                         std::pow(double(out.xyz[i + 1]) - m.xyz[i + 1], 2) +
                         std::pow(double(out.xyz[i + 2]) - m.xyz[i + 2], 2));
    sum += e;
    rep.max_correction = std::max(rep.max_correction, e);
  }
  rep.mean_correction = out.xyz.empty() ? 0 : sum / static_cast<double>(out.xyz.size() / 3);
  return r;
}

}  // namespace natlab
