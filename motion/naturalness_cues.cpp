#include "motion/naturalness_cues.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

nlohmann::json NaturalnessCues::to_json() const {
  return {{"foot_skating_m_per_s", foot_skating},
          {"foot_contact_fraction", contact_fraction},
          {"bone_length_cv", bone_length_cv},
          {"bone_length_cv_max", bone_length_cv_max},
          {"mean_jerk_m_per_s3", mean_jerk}};
}

NaturalnessCues measure_cues(const Motion& m, const CueOptions& o) {
  if (m.joints != joint::count) throw Error("naturalness cues need the 21-joint standard skeleton");
  NaturalnessCues c;
  const double fps = m.fps;
  if (m.frames >= 3) {
    double speed_sum = 0;
    long contacts = 0, pairs = 0;
    for (int j : {joint::LeftFoot, joint::LeftToeBase, joint::RightFoot, joint::RightToeBase}) {
      double floor = 1e30;
      for (int f = 0; f < m.frames; ++f) floor = std::min(floor, static_cast<double>(m.at(f, j)[1]));
      for (int f = 1; f + 1 < m.frames; ++f) {
        ++pairs;
        if (m.at(f, j)[1] > floor + o.contact_height) continue;
        const float* a = m.at(f - 1, j);
        const float* b = m.at(f + 1, j);
        speed_sum += std::hypot(b[0] - a[0], b[2] - a[2]) * fps / 2;
        ++contacts;
      }
    }
    c.foot_skating = contacts ? speed_sum / contacts : 0;
    c.contact_fraction = pairs ? static_cast<double>(contacts) / pairs : 0;
  }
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
  if (m.frames >= 4) {
    double jerk = 0;
    long n = 0;
    for (int f = 0; f + 3 < m.frames; ++f)
      for (int j = 0; j < m.joints; ++j) {
        double e2 = 0;
        for (int a = 0; a < 3; ++a) {
          double d = m.at(f + 3, j)[a] - 3.0 * m.at(f + 2, j)[a] + 3.0 * m.at(f + 1, j)[a] - m.at(f, j)[a];
          e2 += d * d;
        }
        jerk += std::sqrt(e2) * fps * fps * fps;
        ++n;
      }
    c.mean_jerk = n ? jerk / n : 0;
  }
  return c;
}

}  // namespace natlab
