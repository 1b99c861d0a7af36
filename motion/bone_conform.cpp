#include "motion/bone_conform.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.hpp"
#include "motion/skeleton.hpp"
#include "motion/two_bone_ik.hpp"

namespace natlab {

namespace {

constexpr double kReachTolerance = 1e-3;  // metres: a shorter miss is not counted

struct Limb {
  int base, middle, end;
};
constexpr std::array<Limb, 4> kLimbs = {{{joint::LeftUpLeg, joint::LeftLeg, joint::LeftFoot},
                                         {joint::RightUpLeg, joint::RightLeg, joint::RightFoot},
                                         {joint::LeftArm, joint::LeftForeArm, joint::LeftHand},
                                         {joint::RightArm, joint::RightForeArm, joint::RightHand}}};

bool is_limb_joint(int j) {
  for (const Limb& l : kLimbs)
    if (j == l.middle || j == l.end) return true;
  return false;
}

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

Motion conform_bone_lengths(const Motion& m, const ReferenceSkeleton& r, ConformMethod method,
                            BoneConformReport* report) {
  if (m.joints != joint::count)
    throw Error("conform: the motion is not on the 21-joint standard skeleton");
  BoneConformReport rep;
  rep.max_bone_error_before = max_bone_length_error(m, r);
  Motion out(m.fps, m.frames, m.joints);
  for (int f = 0; f < m.frames; ++f) {
    out.set(f, joint::Hips, m.position(f, joint::Hips));
    for (int j = 1; j < joint::count; ++j)  // parents come before children
      if (method == ConformMethod::rescale || !is_limb_joint(j))
        place_along_bone(m, out, f, j, length(r, j));
    if (method == ConformMethod::ik) {
      // Facing, for a straight limb's bend: forward = across-the-hips (towards the left) × up.
      const Vec3 lateral = m.position(f, joint::LeftUpLeg) - m.position(f, joint::RightUpLeg);
      const Vec3 forward = lateral.cross({0, 1, 0});
      for (std::size_t k = 0; k < kLimbs.size(); ++k) {
        const Limb& l = kLimbs[k];
        const Vec3 bend = k < 2 ? forward : forward * -1.0;  // knees bend forward, elbows back
        const LimbPose pose =
            solve_two_bone(out.position(f, l.base), length(r, l.middle), length(r, l.end),
                           m.position(f, l.end), m.position(f, l.middle), bend);
        if (pose.miss > kReachTolerance) ++rep.out_of_reach_frames;
        out.set(f, l.middle, pose.middle);
        out.set(f, l.end, pose.end);
      }
      place_along_bone(m, out, f, joint::LeftToeBase, length(r, joint::LeftToeBase));
      place_along_bone(m, out, f, joint::RightToeBase, length(r, joint::RightToeBase));
    }
    for (int j : {joint::LeftFoot, joint::RightFoot, joint::LeftHand, joint::RightHand})
      rep.max_end_shift =
          std::max(rep.max_end_shift, (out.position(f, j) - m.position(f, j)).norm());
  }
  rep.max_bone_error_after = max_bone_length_error(out, r);
  if (report) *report = rep;
  return out;
}

}  // namespace natlab
