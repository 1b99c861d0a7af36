#pragma once
// Two-bone inverse kinematics for a limb (hip → knee → ankle, shoulder → elbow → wrist): where the
// middle and end joints go so that the end joint reaches a target with given bone lengths.
#include "motion/vec3.hpp"

namespace natlab {

struct LimbPose {
  Vec3 middle, end;
  double miss = 0;  // metres between `end` and the target (> 0 when the target is out of reach)
};

// The middle joint lies in the plane through the base, the target and `pole_hint` (usually the
// limb's own middle joint before the change), on the side of `pole_hint`; for a straight limb,
// where that plane is undefined, it bends towards `fallback_bend`. A target beyond reach gets the
// straight limb pointing at it; one nearer than |upper − lower| the folded limb.
LimbPose solve_two_bone(const Vec3& base, double upper, double lower, const Vec3& target,
                        const Vec3& pole_hint, const Vec3& fallback_bend);

// The largest share s in [0, 1] of `offset` such that base → end + s · offset is within
// `reach` (bisection; 1 when the whole offset is reachable, 0 when even `end` is not).
double reachable_share(const Vec3& base, const Vec3& end, const Vec3& offset, double reach);

}  // namespace natlab
