#include "stimuli/camera.hpp"

#include <algorithm>
#include <cmath>

#include "core/field_check.hpp"

namespace natlab {

// The ranges of the protocol's [render.camera] keys.
void CameraOptions::validate() const {
  require_in_range("azimuth", azimuth_deg, -360.0, 360.0);
  require_in_range("elevation", elevation_deg, -89.0, 89.0);
  require_in_range("distance", distance, 0.5, 100.0);
  require_in_range("fov", fov_deg, 1.0, 150.0);
  require_in_range("ortho_height", ortho_height, 0.0, 100.0, true);
  require_in_range("target_height", target_height, -10.0, 10.0);
}

namespace {

using Mat4 = std::array<double, 16>;  // column-major

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k)
        s += a[static_cast<std::size_t>(k * 4 + row)] * b[static_cast<std::size_t>(c * 4 + k)];
      r[static_cast<std::size_t>(c * 4 + row)] = s;
    }
  return r;
}

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
  Vec3 f = (target - eye).normalised();
  Vec3 s = f.cross(up).normalised();
  Vec3 u = s.cross(f);
  return {s.x, u.x, -f.x, 0, s.y,         u.y,         -f.y,       0,
          s.z, u.z, -f.z, 0, -s.dot(eye), -u.dot(eye), f.dot(eye), 1};
}

Mat4 perspective(double fov_deg, double aspect, double near, double far) {
  double t = 1.0 / std::tan(fov_deg * M_PI / 360.0);
  return {t / aspect,
          0,
          0,
          0,
          0,
          t,
          0,
          0,
          0,
          0,
          (far + near) / (near - far),
          -1,
          0,
          0,
          2 * far * near / (near - far),
          0};
}

Mat4 orthographic(double height, double aspect, double near, double far) {
  double h = height / 2, w = h * aspect;
  return {1 / w,
          0,
          0,
          0,
          0,
          1 / h,
          0,
          0,
          0,
          0,
          -2 / (far - near),
          0,
          0,
          0,
          -(far + near) / (far - near),
          1};
}

}  // namespace

std::array<double, 2> CameraFrame::to_pixel(const Vec3& p, int width, int height) const {
  const auto& m = view_proj;
  double x = m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12];
  double y = m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13];
  double w = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
  return {(x / w * 0.5 + 0.5) * width, (0.5 - y / w * 0.5) * height};
}

CameraFrame camera_frame(const CameraOptions& camera, const Motion& motion, int frame,
                         double aspect) {
  CameraFrame out;
  Vec3 target{0, camera.target_height, 0};
  if (motion.frames > 0 && motion.joints > 0) {
    if (camera.follow == CameraFollow::root) {
      Vec3 r = motion.position(std::min(std::max(frame, 0), motion.frames - 1), 0);
      target.x = r.x, target.z = r.z;
    } else {
      double sx = 0, sz = 0;
      for (int f = 0; f < motion.frames; ++f) {
        Vec3 r = motion.position(f, 0);
        sx += r.x, sz += r.z;
      }
      target.x = sx / motion.frames, target.z = sz / motion.frames;
    }
  }
  double az = camera.azimuth_deg * M_PI / 180, el = camera.elevation_deg * M_PI / 180;
  Vec3 dir{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  double dist = camera.projection == Projection::perspective ? camera.distance : 20.0;
  Vec3 eye = target + dir * dist;
  Vec3 up = std::abs(std::sin(el)) > 0.999 ? Vec3{0, 0, -1} : Vec3{0, 1, 0};
  Mat4 proj = camera.projection == Projection::perspective
                  ? perspective(camera.fov_deg, aspect, 0.05, 200.0)
                  : orthographic(camera.ortho_height, aspect, 0.05, 200.0);
  Mat4 vp = multiply(proj, look_at(eye, target, up));
  for (std::size_t i = 0; i < 16; ++i) out.view_proj[i] = static_cast<float>(vp[i]);
  out.eye = eye, out.target = target;
  return out;
}

}  // namespace natlab
