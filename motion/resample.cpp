#include "motion/resample.hpp"

#include <cmath>

#include "core/error.hpp"

namespace natlab {

Motion resample(const Motion& in, double fps) {
  if (fps <= 0 || in.fps <= 0) throw Error("resample: frame rates must be positive");
  if (in.frames == 0) return Motion(fps, 0, in.joints);
  if (std::abs(in.fps - fps) < 1e-9) return in;
  double span = (in.frames - 1) / in.fps;
  int frames = static_cast<int>(std::floor(span * fps + 1e-6)) + 1;
  Motion out(fps, frames, in.joints);
  for (int k = 0; k < frames; ++k) {
    double src = k * in.fps / fps;  // position in source frames
    int a = std::min(static_cast<int>(std::floor(src)), in.frames - 1);
    int b = std::min(a + 1, in.frames - 1);
    double w = src - a;
    for (int j = 0; j < in.joints; ++j) {
      const float* pa = in.at(a, j);
      const float* pb = in.at(b, j);
      float* po = out.at(k, j);
      for (int c = 0; c < 3; ++c) po[c] = static_cast<float>((1.0 - w) * pa[c] + w * pb[c]);
    }
  }
  return out;
}

}  // namespace natlab
