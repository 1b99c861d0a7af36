#include "motion/representation.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "motion/skeleton.hpp"

namespace natlab {
namespace {

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a - M_PI;
}

// Rotation about +Y by `angle` radians, applied to (x, z).
void rotate_y(double angle, double x, double z, double& ox, double& oz) {
  double c = std::cos(angle), s = std::sin(angle);
  ox = c * x + s * z;
  oz = -s * x + c * z;
}

// Gaussian smoothing along time with edges held ("nearest"), as scipy's gaussian_filter1d.
std::vector<double> smooth(const std::vector<double>& v, double sigma) {
  if (sigma <= 0 || v.size() < 2) return v;
  int radius = static_cast<int>(std::ceil(4 * sigma));
  std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
  double sum = 0;
  for (int i = -radius; i <= radius; ++i)
    sum += kernel[static_cast<std::size_t>(i + radius)] = std::exp(-0.5 * i * i / (sigma * sigma));
  std::vector<double> out(v.size(), 0.0);
  int n = static_cast<int>(v.size());
  for (int t = 0; t < n; ++t) {
    double acc = 0;
    for (int i = -radius; i <= radius; ++i) {
      int k = std::clamp(t + i, 0, n - 1);
      acc += kernel[static_cast<std::size_t>(i + radius)] * v[static_cast<std::size_t>(k)];
    }
    out[static_cast<std::size_t>(t)] = acc / sum;
  }
  return out;
}

}  // namespace

std::vector<double> facing_angles(const Motion& m, double sigma) {
  std::vector<double> fx(static_cast<std::size_t>(m.frames)),
      fz(static_cast<std::size_t>(m.frames));
  for (int f = 0; f < m.frames; ++f) {
    Vec3 across = (m.position(f, joint::LeftUpLeg) - m.position(f, joint::RightUpLeg)) +
                  (m.position(f, joint::LeftShoulder) - m.position(f, joint::RightShoulder));
    // forward = across × up, with up = +Y: (-across.z, 0, across.x)
    double x = -across.z, z = across.x, len = std::hypot(x, z);
    if (len < 1e-9) x = 0, z = 1, len = 1;
    fx[static_cast<std::size_t>(f)] = x / len;
    fz[static_cast<std::size_t>(f)] = z / len;
  }
  fx = smooth(fx, sigma);
  fz = smooth(fz, sigma);
  std::vector<double> angle(static_cast<std::size_t>(m.frames));
  for (std::size_t f = 0; f < angle.size(); ++f) angle[f] = std::atan2(fx[f], fz[f]);
  return angle;
}

EncodedMotion encode_motion(const Motion& m, const RepresentationOptions& options) {
  if (m.joints != joint::count)
    throw Error("encode: motion has " + std::to_string(m.joints) +
                " joints, the standard skeleton has 21");
  if (m.frames < 1) throw Error("encode: motion has no frames");
  std::vector<double> heading = facing_angles(m, options.facing_smoothing_sigma * m.fps / 60.0);
  EncodedMotion out;
  out.frames.assign(static_cast<std::size_t>(m.frames) * kRepresentationDims, 0.0f);
  auto root = [&](int f) { return m.position(f, joint::Hips); };
  out.start = {root(0).x, root(0).z, heading[0]};
  for (int f = 0; f < m.frames; ++f) {
    float* row = &out.frames[static_cast<std::size_t>(f) * kRepresentationDims];
    Vec3 r = root(f);
    double h = heading[static_cast<std::size_t>(f)];
    for (int j = 0; j < joint::count; ++j) {
      Vec3 p = m.position(f, j);
      double lx, lz;
      rotate_y(-h, p.x - r.x, p.z - r.z, lx, lz);
      row[3 * j] = static_cast<float>(lx);
      row[3 * j + 1] = static_cast<float>(p.y);
      row[3 * j + 2] = static_cast<float>(lz);
    }
    // Velocities from frame f to f+1; the last frame repeats the one before it.
    int a = f + 1 < m.frames ? f : std::max(0, f - 1);
    int b = std::min(a + 1, m.frames - 1);
    Vec3 d = root(b) - root(a);
    double vx, vz;
    double ha = heading[static_cast<std::size_t>(a)];
    rotate_y(-ha, d.x, d.z, vx, vz);
    row[63] = static_cast<float>(vx);
    row[64] = static_cast<float>(vz);
    row[65] = static_cast<float>(wrap_angle(heading[static_cast<std::size_t>(b)] - ha));
  }
  return out;
}

Motion decode_motion(const float* frames, int count, double fps, const RootState& start) {
  Motion m(fps, count, joint::count);
  double x = start.x, z = start.z, h = start.heading;
  for (int f = 0; f < count; ++f) {
    const float* row = frames + static_cast<std::size_t>(f) * kRepresentationDims;
    for (int j = 0; j < joint::count; ++j) {
      double gx, gz;
      rotate_y(h, row[3 * j], row[3 * j + 2], gx, gz);
      m.set(f, j, {gx + x, row[3 * j + 1], gz + z});
    }
    double dx, dz;
    rotate_y(h, row[63], row[64], dx, dz);
    x += dx;
    z += dz;
    h += row[65];
  }
  return m;
}

}  // namespace natlab
