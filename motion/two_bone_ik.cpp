#include "motion/two_bone_ik.hpp"

#include <algorithm>
#include <cmath>

namespace natlab {

LimbPose solve_two_bone(const Vec3& base, double l1, double l2, const Vec3& target,
                        const Vec3& pole_hint, const Vec3& fallback_bend) {
  LimbPose pose;
  Vec3 v = target - base;
  const double distance = v.norm();
  if (distance < 1e-9) v = fallback_bend;  // the target on the base: any direction will do
  if (v.norm() < 1e-9) v = {0, -1, 0};
  const Vec3 u = v.normalised();
  const double d = std::clamp(distance, std::abs(l1 - l2), l1 + l2);
  const double a = d > 1e-12 ? (l1 * l1 - l2 * l2 + d * d) / (2 * d) : 0.0;
  const double h = std::sqrt(std::max(0.0, l1 * l1 - a * a));
  Vec3 pole = pole_hint - base;
  pole = pole - u * pole.dot(u);
  if (pole.norm() < 1e-6 * std::max(l1, 1e-3)) pole = fallback_bend - u * fallback_bend.dot(u);
  pose.middle = base + u * a + pole.normalised() * h;
  pose.end = base + u * d;
  pose.miss = (target - pose.end).norm();
  return pose;
}

double reachable_share(const Vec3& base, const Vec3& end, const Vec3& offset, double reach) {
  auto within = [&](double s) { return (end + offset * s - base).norm() <= reach; };
  if (within(1.0)) return 1.0;
  if (!within(0.0)) return 0.0;
  double lo = 0, hi = 1;
  for (int k = 0; k < 30; ++k) {
    const double mid = 0.5 * (lo + hi);
    (within(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace natlab
