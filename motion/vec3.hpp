#pragma once
// The little 3-D math the motion code needs: vectors and rotation matrices, in double.
#include <array>
#include <cmath>

namespace natlab {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  double dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  Vec3 cross(const Vec3& o) const {
    return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x};
  }
  double norm() const { return std::sqrt(dot(*this)); }
  Vec3 normalised() const {  // unit length; the zero vector stays zero
    const double n = norm();
    return n > 0 ? *this * (1.0 / n) : *this;
  }
};

// Row-major 3x3 matrix.
struct Mat3 {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};
  Vec3 operator*(const Vec3& v) const {
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
            m[6] * v.x + m[7] * v.y + m[8] * v.z};
  }
  Mat3 operator*(const Mat3& o) const {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        r.m[i * 3 + j] = m[i * 3] * o.m[j] + m[i * 3 + 1] * o.m[3 + j] + m[i * 3 + 2] * o.m[6 + j];
    return r;
  }
};

// Rotation by `degrees` about axis 0 = X, 1 = Y, 2 = Z (right-handed).
inline Mat3 axis_rotation(int axis, double degrees) {
  double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  Mat3 r;
  if (axis == 0) r.m = {1, 0, 0, 0, c, -s, 0, s, c};
  if (axis == 1) r.m = {c, 0, s, 0, 1, 0, -s, 0, c};
  if (axis == 2) r.m = {c, -s, 0, s, c, 0, 0, 0, 1};
  return r;
}

}  // namespace natlab
