#include "motion/motion_measures.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.hpp"
#include "motion/representation.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

nlohmann::json MotionMeasures::to_json() const {
  return {{"travel_m", travel_m},
          {"path_m", path_m},
          {"root_speed_m_per_s", root_speed_m_per_s},
          {"forward_m", forward_m},
          {"foot_speed_m_per_s", foot_speed_m_per_s},
          {"gait_periodicity", gait_periodicity},
          {"standing", standing},
          {"moving", moving},
          {"backwards", backwards}};
}

namespace {

// Largest normalised autocorrelation of s (mean removed) over lags [lo, hi]; 0 for a flat signal.
double autocorrelation_peak(std::vector<double> s, int lo, int hi) {
  const int n = static_cast<int>(s.size());
  const double mean = std::accumulate(s.begin(), s.end(), 0.0) / std::max(n, 1);
  for (double& v : s) v -= mean;
  double best = 0;
  bool any = false;
  for (int lag = std::max(lo, 1); lag <= hi && lag < n - 1; ++lag) {
    double sab = 0, saa = 0, sbb = 0;
    for (int t = 0; t + lag < n; ++t) {
      const double a = s[static_cast<std::size_t>(t)], b = s[static_cast<std::size_t>(t + lag)];
      sab += a * b, saa += a * a, sbb += b * b;
    }
    if (saa <= 1e-12 || sbb <= 1e-12) continue;
    const double r = sab / std::sqrt(saa * sbb);
    if (!any || r > best) best = r, any = true;
  }
  return any ? best : 0.0;
}

}  // namespace

MotionMeasures measure_motion(const Motion& m, const MotionMeasureOptions& o) {
  if (m.joints != joint::count)
    throw Error("measure_motion: motion has " + std::to_string(m.joints) +
                " joints, the standard skeleton has 21");
  MotionMeasures r;
  if (m.frames < 2) return r;
  const double fps = m.fps;
  auto hips = [&](int f) { return m.position(f, joint::Hips); };
  const Vec3 first = hips(0), last = hips(m.frames - 1);
  r.travel_m = std::hypot(last.x - first.x, last.z - first.z);
  // Path at 4 Hz, so frame-to-frame jitter does not add length.
  const int step = std::max(1, static_cast<int>(std::lround(fps / 4)));
  for (int f = step, prev = 0; f < m.frames + step - 1; prev = f, f += step) {
    const int g = std::min(f, m.frames - 1);
    r.path_m += std::hypot(hips(g).x - hips(prev).x, hips(g).z - hips(prev).z);
    if (g == m.frames - 1) break;
  }
  r.root_speed_m_per_s = r.path_m / ((m.frames - 1) / fps);
  const auto heading = facing_angles(m, o.facing_smoothing_frames * fps / 60.0);
  for (int f = 0; f + 1 < m.frames; ++f) {
    const double h = heading[static_cast<std::size_t>(f)];  // 0 faces +Z
    r.forward_m +=
        (hips(f + 1).x - hips(f).x) * std::sin(h) + (hips(f + 1).z - hips(f).z) * std::cos(h);
  }
  const int feet[] = {joint::LeftFoot, joint::LeftToeBase, joint::RightFoot, joint::RightToeBase};
  double foot = 0;
  for (int j : feet)
    for (int f = 0; f + 1 < m.frames; ++f) {
      const Vec3 a = m.position(f, j), b = m.position(f + 1, j);
      foot += std::hypot(b.x - a.x, b.z - a.z) * fps;
    }
  r.foot_speed_m_per_s = foot / (4.0 * (m.frames - 1));
  std::vector<double> height_difference;
  for (int f = 0; f < m.frames; ++f)
    height_difference.push_back(m.position(f, joint::LeftFoot).y -
                                m.position(f, joint::RightFoot).y);
  r.gait_periodicity = autocorrelation_peak(
      std::move(height_difference), static_cast<int>(std::lround(o.gait_min_period_s * fps)),
      static_cast<int>(std::lround(o.gait_max_period_s * fps)));
  r.standing =
      r.travel_m < o.standing_travel_m && r.foot_speed_m_per_s < o.standing_foot_speed_m_per_s;
  r.moving = r.travel_m >= o.moving_travel_m;
  r.backwards = r.moving && r.forward_m < 0;
  return r;
}

// ---------------------------------------------------------------- sets of clips

std::vector<float> representation_features(const float* clip, int frames, int dims, int block) {
  if (block < 1 || frames < block) throw Error("clip_features: blocks longer than the clip");
  const int blocks = frames / block;
  std::vector<float> out(static_cast<std::size_t>(blocks) * dims, 0.0f);
  for (int b = 0; b < blocks; ++b)
    for (int t = b * block; t < (b + 1) * block; ++t)
      for (int d = 0; d < dims; ++d)
        out[static_cast<std::size_t>(b) * dims + d] +=
            clip[static_cast<std::size_t>(t) * dims + d] / static_cast<float>(block);
  return out;
}

namespace {

double squared_distance(const float* a, const float* b, int d) {
  float s0 = 0, s1 = 0, s2 = 0, s3 = 0;  // four sums: independent chains the CPU overlaps
  int i = 0;
  for (; i + 4 <= d; i += 4) {
    const float e0 = a[i] - b[i], e1 = a[i + 1] - b[i + 1], e2 = a[i + 2] - b[i + 2],
                e3 = a[i + 3] - b[i + 3];
    s0 += e0 * e0, s1 += e1 * e1, s2 += e2 * e2, s3 += e3 * e3;
  }
  for (; i < d; ++i) s0 += (a[i] - b[i]) * (a[i] - b[i]);
  return static_cast<double>(s0) + s1 + s2 + s3;
}

void check_set(const std::vector<float>& v, int n, int dims, const char* what) {
  if (n < 0 || dims < 1 || v.size() != static_cast<std::size_t>(n) * dims)
    throw Error(std::string("k-NN: the ") + what + " set is not " + std::to_string(n) + " × " +
                std::to_string(dims));
}

}  // namespace

std::vector<std::vector<int>> nearest_neighbours(const std::vector<float>& query, int nq,
                                                 const std::vector<float>& reference, int nr,
                                                 int dims, int m, bool exclude_self) {
  check_set(query, nq, dims, "query");
  check_set(reference, nr, dims, "reference");
  std::vector<std::vector<int>> out(static_cast<std::size_t>(nq));
  std::vector<std::pair<double, int>> d;
  for (int i = 0; i < nq; ++i) {
    d.clear();
    for (int j = 0; j < nr; ++j)
      if (!exclude_self || i != j)
        d.emplace_back(squared_distance(&query[static_cast<std::size_t>(i) * dims],
                                        &reference[static_cast<std::size_t>(j) * dims], dims),
                       j);
    const auto k = std::min<std::size_t>(static_cast<std::size_t>(std::max(m, 0)), d.size());
    std::partial_sort(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
    for (std::size_t r = 0; r < k; ++r) out[static_cast<std::size_t>(i)].push_back(d[r].second);
  }
  return out;
}

std::vector<double> knn_radii(const std::vector<float>& set, int n, int dims, int k) {
  check_set(set, n, dims, "radius");
  if (k < 1 || k >= n)
    throw Error("k-NN radii need more than k = " + std::to_string(k) + " points, got " +
                std::to_string(n));
  std::vector<double> radii(static_cast<std::size_t>(n));
  std::vector<double> d(static_cast<std::size_t>(n - 1));
  for (int i = 0; i < n; ++i) {
    std::size_t at = 0;
    for (int j = 0; j < n; ++j)
      if (j != i)
        d[at++] = squared_distance(&set[static_cast<std::size_t>(i) * dims],
                                   &set[static_cast<std::size_t>(j) * dims], dims);
    std::nth_element(d.begin(), d.begin() + (k - 1), d.end());
    radii[static_cast<std::size_t>(i)] = std::sqrt(d[static_cast<std::size_t>(k - 1)]);
  }
  return radii;
}

double manifold_share(const std::vector<float>& query, int nq, const std::vector<float>& manifold,
                      int nm, const std::vector<double>& radii, int dims) {
  check_set(query, nq, dims, "query");
  check_set(manifold, nm, dims, "manifold");
  if (radii.size() != static_cast<std::size_t>(nm)) throw Error("k-NN: one radius per point");
  if (nq == 0) return 0;
  int inside = 0;
  for (int i = 0; i < nq; ++i)
    for (int j = 0; j < nm; ++j) {
      const double r = radii[static_cast<std::size_t>(j)];
      if (squared_distance(&query[static_cast<std::size_t>(i) * dims],
                           &manifold[static_cast<std::size_t>(j) * dims], dims) <= r * r) {
        ++inside;
        break;
      }
    }
  return static_cast<double>(inside) / nq;
}

PrecisionRecall knn_precision_recall(const std::vector<float>& real, int nr,
                                     const std::vector<double>& real_radii,
                                     const std::vector<float>& generated, int ng, int dims, int k) {
  PrecisionRecall pr;
  pr.precision = manifold_share(generated, ng, real, nr, real_radii, dims);
  pr.recall = manifold_share(real, nr, generated, ng, knn_radii(generated, ng, dims, k), dims);
  return pr;
}

}  // namespace natlab
