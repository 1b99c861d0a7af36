#include "motion/bone_conform.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.hpp"
#include "motion/skeleton.hpp"
#include "motion/smoothing.hpp"
#include "motion/two_bone_ik.hpp"

namespace natlab {

namespace {

constexpr double kReachTolerance = 1e-3;  // metres: a shorter miss is not counted
constexpr double kCorrectionSigma = 2.0;  // frames: the IK correction's smoothing over time

struct Limb {
  int base, middle, end;
};
constexpr std::array<Limb, 4> kLimbs = {{{joint::LeftUpLeg, joint::LeftLeg, joint::LeftFoot},
                                         {joint::RightUpLeg, joint::RightLeg, joint::RightFoot},
                                         {joint::LeftArm, joint::LeftForeArm, joint::LeftHand},
                                         {joint::RightArm, joint::RightForeArm, joint::RightHand}}};

double length(const ReferenceSkeleton& r, int j) {
  return r.bone_length[static_cast<std::size_t>(j)];
}

// Joint j placed from its (already placed) parent along its own bone direction in `in`.
void place_along_bone(const Motion& in, Motion& out, int f, int j, double len) {
  const int p = standard_skeleton().parents[static_cast<std::size_t>(j)];
  const Vec3 bone = in.position(f, j) - in.position(f, p);
  const Vec3 dir = bone.norm() > 1e-9 ? bone.normalised() : Vec3{0, 1, 0};
  out.set(f, j, out.position(f, p) + dir * len);
}

}  // namespace

ConformMethod parse_conform_method(const std::string& name) {
  if (name == "ik") return ConformMethod::ik;
  if (name == "rescale") return ConformMethod::rescale;
  throw Error("unknown conform method '" + name + "' (expected ik or rescale)");
}

const char* conform_method_name(ConformMethod method) {
  return method == ConformMethod::ik ? "ik" : "rescale";
}

nlohmann::json BoneConformReport::to_json() const {
  return {{"max_bone_error_before", max_bone_error_before},
          {"max_bone_error_after", max_bone_error_after},
          {"max_end_shift_m", max_end_shift},
          {"out_of_reach_frames", out_of_reach_frames}};
}

double max_bone_length_error(const Motion& m, const ReferenceSkeleton& r) {
  if (m.joints != joint::count)
    throw Error("bone lengths: the motion is not on the 21-joint standard skeleton");
  const auto& parents = standard_skeleton().parents;
  double worst = 0;
  for (int f = 0; f < m.frames; ++f)
    for (int j = 1; j < joint::count; ++j) {
      const double len =
          (m.position(f, j) - m.position(f, parents[static_cast<std::size_t>(j)])).norm();
      worst = std::max(worst, std::abs(len / length(r, j) - 1.0));
    }
  return worst;
}

namespace {

// Every bone rebuilt from the root outwards along its direction in `in`, with the reference
// lengths; the root as in `in`.
Motion rescaled(const Motion& in, const ReferenceSkeleton& r) {
  Motion out(in.fps, in.frames, in.joints);
  for (int f = 0; f < in.frames; ++f) {
    out.set(f, joint::Hips, in.position(f, joint::Hips));
    for (int j = 1; j < joint::count; ++j) place_along_bone(in, out, f, j, length(r, j));
  }
  return out;
}

// The limbs of `in` solved by two-bone IK on the rescaled trunk: wrists and ankles where `in`
// has them, toes along their own direction.
Motion limbs_by_ik(const Motion& in, const ReferenceSkeleton& r, BoneConformReport& rep) {
  Motion out = rescaled(in, r);
  for (int f = 0; f < in.frames; ++f) {
    // Facing, for a straight limb's bend: forward = across-the-hips (towards the left) × up.
    const Vec3 lateral = in.position(f, joint::LeftUpLeg) - in.position(f, joint::RightUpLeg);
    const Vec3 forward = lateral.cross({0, 1, 0});
    for (std::size_t k = 0; k < kLimbs.size(); ++k) {
      const Limb& l = kLimbs[k];
      const Vec3 bend = k < 2 ? forward : forward * -1.0;  // knees bend forward, elbows back
      const LimbPose pose =
          solve_two_bone(out.position(f, l.base), length(r, l.middle), length(r, l.end),
                         in.position(f, l.end), in.position(f, l.middle), bend);
      if (pose.miss > kReachTolerance) ++rep.out_of_reach_frames;
      out.set(f, l.middle, pose.middle);
      out.set(f, l.end, pose.end);
    }
    place_along_bone(in, out, f, joint::LeftToeBase, length(r, joint::LeftToeBase));
    place_along_bone(in, out, f, joint::RightToeBase, length(r, joint::RightToeBase));
  }
  return out;
}

// Per joint, `from` moved towards `to` by the Gaussian-smoothed difference.
Motion smoothly_towards(const Motion& from, const Motion& to, double sigma) {
  Motion out = from;
  std::vector<Vec3> d(static_cast<std::size_t>(from.frames));
  for (int j = 1; j < from.joints; ++j) {
    for (int f = 0; f < from.frames; ++f)
      d[static_cast<std::size_t>(f)] = to.position(f, j) - from.position(f, j);
    d = gaussian_smoothed(d, sigma);
    for (int f = 0; f < from.frames; ++f)
      out.set(f, j, from.position(f, j) + d[static_cast<std::size_t>(f)]);
  }
  return out;
}

}  // namespace

Motion conform_bone_lengths(const Motion& m, const ReferenceSkeleton& r, ConformMethod method,
                            BoneConformReport* report) {
  if (m.joints != joint::count)
    throw Error("conform: the motion is not on the 21-joint standard skeleton");
  BoneConformReport rep;
  rep.max_bone_error_before = max_bone_length_error(m, r);
  // IK: near a straight limb the knee or elbow it solves for moves by centimetres for a tenth of
  // a millimetre of length, frame by frame, so its correction is smoothed over time first (no
  // power above ~5 Hz), and the bones are then given their exact lengths by a rescale, which now
  // moves the ends by the little the smoothing left.
  Motion out = method == ConformMethod::rescale
                   ? rescaled(m, r)
                   : rescaled(smoothly_towards(m, limbs_by_ik(m, r, rep), kCorrectionSigma), r);
  for (int f = 0; f < m.frames; ++f)
    for (int j : {joint::LeftFoot, joint::RightFoot, joint::LeftHand, joint::RightHand})
      rep.max_end_shift =
          std::max(rep.max_end_shift, (out.position(f, j) - m.position(f, j)).norm());
  rep.max_bone_error_after = max_bone_length_error(out, r);
  if (report) *report = rep;
  return out;
}

}  // namespace natlab
