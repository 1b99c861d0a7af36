#include "motion/naturalness_cues.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/median.hpp"
#include "motion/representation.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

namespace {

void planted_feet(const Motion& m, const CueOptions& o, NaturalnessCues& c) {
  if (m.frames < 3) return;
  std::vector<double> speeds, vertical;
  long pairs = 0;
  const double half_fps = m.fps / 2;
  for (int j : {joint::LeftFoot, joint::LeftToeBase, joint::RightFoot, joint::RightToeBase}) {
    double floor = std::numeric_limits<double>::infinity();
    for (int f = 0; f < m.frames; ++f) floor = std::min(floor, static_cast<double>(m.at(f, j)[1]));
    for (int f = 1; f + 1 < m.frames; ++f) {
      ++pairs;
      if (m.at(f, j)[1] > floor + o.planted_height) continue;
      const float* a = m.at(f - 1, j);
      const float* b = m.at(f + 1, j);
      speeds.push_back(
          std::hypot(static_cast<double>(b[0]) - a[0], static_cast<double>(b[2]) - a[2]) *
          half_fps);
      vertical.push_back(std::abs(static_cast<double>(b[1]) - a[1]) * half_fps);
    }
  }
  c.planted_foot_vertical_speed = vertical.empty() ? 0.0 : median(vertical);
  c.planted_fraction = pairs ? static_cast<double>(speeds.size()) / static_cast<double>(pairs) : 0;
  c.planted_foot_speed = speeds.empty() ? 0.0 : median(speeds);
}

// Share of joint-velocity power above the cut-off: Hann-windowed, mean-removed frame
// differences per channel, one-sided DFT power, summed over channels before dividing.
void high_frequency(const Motion& m, const CueOptions& o, NaturalnessCues& c) {
  const int n = m.frames - 1;  // velocity samples
  if (n < 4) return;
  const std::size_t N = static_cast<std::size_t>(n);
  std::vector<double> window(N), cos_t(N), sin_t(N);
  for (std::size_t i = 0; i < N; ++i) {
    window[i] =
        0.5 * (1.0 - std::cos(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(N - 1)));
    cos_t[i] = std::cos(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(N));
    sin_t[i] = std::sin(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(N));
  }
  const std::size_t bins = N / 2 + 1;
  std::vector<double> weight(bins, 2.0);
  weight[0] = 1.0;
  if (N % 2 == 0) weight[bins - 1] = 1.0;
  double high = 0, total = 0;
  std::vector<double> x(N);
  for (int j = 0; j < m.joints; ++j)
    for (int a = 0; a < 3; ++a) {
      double mean = 0;
      for (std::size_t i = 0; i < N; ++i) {
        const int f = static_cast<int>(i);
        x[i] = static_cast<double>(m.at(f + 1, j)[a]) - m.at(f, j)[a];
        mean += x[i];
      }
      mean /= static_cast<double>(N);
      for (std::size_t i = 0; i < N; ++i) x[i] = (x[i] - mean) * window[i];
      for (std::size_t k = 0; k < bins; ++k) {
        double re = 0, im = 0;
        std::size_t idx = 0;  // k * i mod N
        for (std::size_t i = 0; i < N; ++i) {
          re += x[i] * cos_t[idx];
          im -= x[i] * sin_t[idx];
          idx += k;
          if (idx >= N) idx -= N;
        }
        const double p = weight[k] * (re * re + im * im);
        total += p;
        if (static_cast<double>(k) * m.fps / static_cast<double>(N) > o.high_frequency_hz)
          high += p;
      }
    }
  c.high_frequency_share = total > 0 ? high / total : 0;
}

// Mean |second difference| over all joints on odd frames, over that on even frames.
void odd_even_acceleration(const Motion& m, NaturalnessCues& c) {
  double sum[2] = {0, 0};
  for (int f = 1; f + 1 < m.frames; ++f)
    for (int j = 0; j < m.joints; ++j)
      sum[f % 2] += (m.position(f - 1, j) + m.position(f + 1, j) - m.position(f, j) * 2).norm();
  c.odd_even_acceleration_ratio = sum[0] > 0 ? sum[1] / sum[0] : 1.0;
}

void root_acceleration(const Motion& m, NaturalnessCues& c) {
  if (m.frames < 3) return;
  const double fps2 = m.fps * m.fps;
  double sum = 0;
  for (int f = 1; f + 1 < m.frames; ++f) {
    double e2 = 0;
    for (int a = 0; a < 3; ++a) {
      double d = (static_cast<double>(m.at(f + 1, joint::Hips)[a]) - 2.0 * m.at(f, joint::Hips)[a] +
                  m.at(f - 1, joint::Hips)[a]) *
                 fps2;
      e2 += d * d;
    }
    sum += e2;
  }
  c.root_jitter = std::sqrt(sum / (m.frames - 2));
}

void bone_lengths(const Motion& m, NaturalnessCues& c) {
  auto bones = standard_skeleton().bones();
  double cv_sum = 0;
  for (auto [child, parent] : bones) {
    double s = 0, s2 = 0;
    for (int f = 0; f < m.frames; ++f) {
      double l = (m.position(f, child) - m.position(f, parent)).norm();
      s += l, s2 += l * l;
    }
    double mean = m.frames ? s / m.frames : 0;
    double var = m.frames ? std::max(0.0, s2 / m.frames - mean * mean) : 0;
    double cv = mean > 1e-9 ? std::sqrt(var) / mean : 0;
    cv_sum += cv;
    c.bone_length_cv_max = std::max(c.bone_length_cv_max, cv);
  }
  c.bone_length_cv = bones.empty() ? 0 : cv_sum / static_cast<double>(bones.size());
}

void jerk(const Motion& m, NaturalnessCues& c) {
  if (m.frames < 4) return;
  const double fps3 = m.fps * m.fps * m.fps;
  double sum = 0;
  long n = 0;
  for (int f = 0; f + 3 < m.frames; ++f)
    for (int j = 0; j < m.joints; ++j) {
      double e2 = 0;
      for (int a = 0; a < 3; ++a) {
        double d =
            m.at(f + 3, j)[a] - 3.0 * m.at(f + 2, j)[a] + 3.0 * m.at(f + 1, j)[a] - m.at(f, j)[a];
        e2 += d * d;
      }
      sum += std::sqrt(e2) * fps3;
      ++n;
    }
  c.mean_jerk = n ? sum / static_cast<double>(n) : 0;
}

}  // namespace

int count_frozen_frames(const Motion& m, const CueOptions& o) {
  const double limit2 = o.frozen_step * o.frozen_step;
  int frames = 0;
  int run = 0;  // consecutive frozen steps so far
  auto close_run = [&] {
    if (run >= o.frozen_min_steps) frames += run + 1;
    run = 0;
  };
  for (int f = 0; f + 1 < m.frames; ++f) {
    bool still = true;
    for (int j = 0; j < m.joints && still; ++j) {
      const float* a = m.at(f, j);
      const float* b = m.at(f + 1, j);
      double e2 = 0;
      for (int k = 0; k < 3; ++k) {
        double d = static_cast<double>(b[k]) - a[k];
        e2 += d * d;
      }
      still = e2 < limit2;
    }
    if (still) {
      ++run;
    } else {
      close_run();
    }
  }
  close_run();
  return frames;
}

nlohmann::json NaturalnessCues::to_json() const {
  return {{"planted_foot_speed_m_per_s", planted_foot_speed},
          {"planted_foot_vertical_speed_m_per_s", planted_foot_vertical_speed},
          {"planted_fraction", planted_fraction},
          {"high_frequency_share", high_frequency_share},
          {"odd_even_acceleration_ratio", odd_even_acceleration_ratio},
          {"root_jitter_m_per_s2", root_jitter},
          {"bone_length_cv", bone_length_cv},
          {"bone_length_cv_max", bone_length_cv_max},
          {"mean_jerk_m_per_s3", mean_jerk},
          {"frozen_frames", frozen_frames}};
}

NaturalnessCues measure_cues(const Motion& m, const CueOptions& o) {
  if (m.joints != joint::count) throw Error("naturalness cues need the 21-joint standard skeleton");
  if (!(m.fps > 0)) throw Error("naturalness cues need a positive frame rate");
  NaturalnessCues c;
  planted_feet(m, o, c);
  high_frequency(m, o, c);
  odd_even_acceleration(m, c);
  root_acceleration(m, c);
  bone_lengths(m, c);
  jerk(m, c);
  c.frozen_frames = count_frozen_frames(m, o);
  return c;
}

double mean_pairwise_distance_mm(const std::vector<const Motion*>& motions) {
  if (motions.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  std::vector<EncodedMotion> enc;
  enc.reserve(motions.size());
  for (const Motion* m : motions) enc.push_back(encode_motion(*m));
  const int joints = joint::count;
  double sum = 0;
  long pairs = 0;
  for (std::size_t a = 0; a < enc.size(); ++a)
    for (std::size_t b = a + 1; b < enc.size(); ++b) {
      const int frames = std::min(enc[a].count(), enc[b].count());
      if (frames < 1) continue;
      double d = 0;
      for (int f = 0; f < frames; ++f) {
        const float* ra = &enc[a].frames[static_cast<std::size_t>(f) * kRepresentationDims];
        const float* rb = &enc[b].frames[static_cast<std::size_t>(f) * kRepresentationDims];
        for (int j = 0; j < joints; ++j) {
          double e2 = 0;
          for (int k = 0; k < 3; ++k) {
            double x = static_cast<double>(ra[3 * j + k]) - rb[3 * j + k];
            e2 += x * x;
          }
          d += std::sqrt(e2);
        }
      }
      sum += d / (static_cast<double>(frames) * joints);
      ++pairs;
    }
  return pairs ? 1000.0 * sum / static_cast<double>(pairs)
               : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace natlab
