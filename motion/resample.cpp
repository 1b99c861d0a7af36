#include "motion/resample.hpp"

#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace natlab {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kLanczosA = 4;

double lanczos(double x) {
  if (x == 0) return 1.0;
  if (std::abs(x) >= kLanczosA) return 0.0;
  const double px = kPi * x;
  return kLanczosA * std::sin(px) * std::sin(px / kLanczosA) / (px * px);
}

// Source frame j of one coordinate, extended by point reflection about the first and last
// frames, so the extension continues the motion's velocity.
double extended(const Motion& in, int j, int joint, int axis) {
  const int n = in.frames;
  if (n == 1) return in.at(0, joint)[axis];
  if (j < 0) return 2.0 * in.at(0, joint)[axis] - extended(in, -j, joint, axis);
  if (j > n - 1)
    return 2.0 * in.at(n - 1, joint)[axis] - extended(in, 2 * (n - 1) - j, joint, axis);
  return in.at(j, joint)[axis];
}

// Weights of the source frames [first, first + weights.size()) for output time `src` (in source
// frames); they sum to 1.
struct Taps {
  int first = 0;
  std::vector<double> weights;
};

Taps taps_for(double src, Interpolation method, double scale) {
  Taps t;
  const int i = static_cast<int>(std::floor(src));
  const double u = src - i;
  if (method == Interpolation::linear) {
    t.first = i;
    t.weights = {1.0 - u, u};
  } else if (method == Interpolation::cubic) {  // Catmull–Rom: the Keys kernel with a = −0.5
    t.first = i - 1;
    const double u2 = u * u, u3 = u2 * u;
    t.weights = {0.5 * (-u3 + 2 * u2 - u), 0.5 * (3 * u3 - 5 * u2 + 2),
                 0.5 * (-3 * u3 + 4 * u2 + u), 0.5 * (u3 - u2)};
  } else {  // Lanczos, stretched by 1 / scale when going down in rate (a low-pass at the new Nyquist)
    const int reach = static_cast<int>(std::ceil(kLanczosA / scale));
    t.first = i - reach + 1;
    double sum = 0;
    for (int j = t.first; j <= i + reach; ++j) {
      const double w = lanczos((src - j) * scale);
      t.weights.push_back(w);
      sum += w;
    }
    // Normalised, the kernel keeps constants but, at offsets other than 0 and ½, not straight
    // lines: at 25 → 60 fps a steady walk would wobble at the 12 Hz beat of the two rates. Moving
    // the first moment's error onto the two frames either side of `src` makes lines exact.
    double moment = 0;
    for (std::size_t k = 0; k < t.weights.size(); ++k) {
      t.weights[k] /= sum;
      moment += t.weights[k] * (t.first + static_cast<int>(k) - src);
    }
    if (std::abs(moment) > 1e-12) {  // 0 at offset ½ (a symmetric kernel), up to rounding
      t.weights[static_cast<std::size_t>(i - t.first)] += moment;
      t.weights[static_cast<std::size_t>(i + 1 - t.first)] -= moment;
    }
  }
  return t;
}

}  // namespace

Interpolation parse_interpolation(const std::string& name) {
  if (name == "lanczos") return Interpolation::lanczos;
  if (name == "cubic") return Interpolation::cubic;
  if (name == "linear") return Interpolation::linear;
  throw Error("unknown resampling '" + name + "' (expected lanczos, cubic or linear)");
}

const char* interpolation_name(Interpolation method) {
  switch (method) {
    case Interpolation::lanczos: return "lanczos";
    case Interpolation::cubic: return "cubic";
    case Interpolation::linear: return "linear";
  }
  return "?";
}

Motion resample(const Motion& in, double fps, Interpolation method) {
  if (fps <= 0 || in.fps <= 0) throw Error("resample: frame rates must be positive");
  if (in.frames == 0) return Motion(fps, 0, in.joints);
  // BVH files round the frame time to 6 digits (0.016667 s is 59.9988 fps): a rate within
  // 0.01 % of the target is the target, and the frames are kept as they are.
  if (std::abs(in.fps - fps) <= 1e-4 * fps) {
    Motion same = in;
    same.fps = fps;
    return same;
  }
  const double span = (in.frames - 1) / in.fps;
  const double scale = std::min(1.0, fps / in.fps);
  // Going up in rate, the Lanczos output frames sit half a frame late (t = (k + ½) / fps), so
  // none falls on a source frame: a frame that copies its source keeps all of the capture's
  // noise while its neighbours are interpolated, and every other frame would move differently.
  const double shift = method == Interpolation::lanczos && scale == 1.0 ? 0.5 : 0.0;
  const int frames = static_cast<int>(std::floor(span * fps - shift + 1e-6)) + 1;
  Motion out(fps, frames, in.joints);
  for (int k = 0; k < frames; ++k) {
    const double src = (k + shift) * in.fps / fps;  // position in source frames
    const double nearest = std::round(src);
    if (std::abs(src - nearest) < 1e-9 && scale == 1.0) {  // a source frame: kept exactly
      const int j = std::min(static_cast<int>(nearest), in.frames - 1);
      for (int joint = 0; joint < in.joints; ++joint)
        for (int c = 0; c < 3; ++c) out.at(k, joint)[c] = in.at(j, joint)[c];
      continue;
    }
    const Taps taps = taps_for(src, method, scale);
    for (int joint = 0; joint < in.joints; ++joint)
      for (int c = 0; c < 3; ++c) {
        double v = 0;
        for (std::size_t w = 0; w < taps.weights.size(); ++w)
          v += taps.weights[w] * extended(in, taps.first + static_cast<int>(w), joint, c);
        out.at(k, joint)[c] = static_cast<float>(v);
      }
  }
  return out;
}

}  // namespace natlab
