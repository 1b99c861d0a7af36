#pragma once
// The camera of the stick-figure renderer and of the figures: where it stands relative to the
// figure, and the view-projection matrix of each frame. No GL here (stimuli/render.hpp draws).
#include <array>

#include "motion/motion.hpp"
#include "motion/vec3.hpp"

namespace natlab {

enum class Projection { perspective, orthographic };
enum class CameraFollow { root, fixed };

// A camera orbiting a target point. Azimuth is measured about +Y from +Z towards +X (0: the
// camera stands on +Z looking towards −Z, i.e. facing a figure that faces +Z); elevation is
// above the horizon. The target is the root's floor position at `target_height` every frame
// (follow = root) or, with follow = fixed, the mean of the root's floor positions over the clip.
struct CameraOptions {
  double azimuth_deg = 30;
  double elevation_deg = 10;
  Projection projection = Projection::perspective;
  double distance = 5.0;       // metres from the target (perspective)
  double fov_deg = 30;         // vertical field of view (perspective)
  double ortho_height = 2.4;   // metres visible vertically (orthographic)
  double target_height = 0.9;  // metres above the floor
  CameraFollow follow = CameraFollow::root;

  void validate() const;  // throws natlab::FieldError naming the protocol key
};

// Column-major 4×4 view-projection matrix for one frame, plus what produced it.
struct CameraFrame {
  std::array<float, 16> view_proj{};
  Vec3 eye, target;
  // World point → pixel (x right, y down, origin top-left) in a width × height image.
  std::array<double, 2> to_pixel(const Vec3& world, int width, int height) const;
};
CameraFrame camera_frame(const CameraOptions& camera, const Motion& motion, int frame,
                         double aspect);

}  // namespace natlab
