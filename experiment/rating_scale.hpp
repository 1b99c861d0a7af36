#pragma once
// The rating scale's geometry, shared by drawing, clicking and the simulated participant: one
// box per point, centred, below the middle of the screen.
#include <algorithm>
#include <cmath>

namespace natlab::experiment {

struct ScaleLayout {
  float box = 0, gap = 0, left = 0, top = 0;
  int points = 5;
  float box_x(int k) const {
    return left + static_cast<float>(k - 1) * (box + gap);
  }  // k = 1..points
  int hit(int x, int y) const {
    for (int k = 1; k <= points; ++k)
      if (x >= box_x(k) && x < box_x(k) + box && y >= top && y < top + box) return k;
    return 0;
  }
};

inline ScaleLayout scale_layout(int width, int height, int points) {
  ScaleLayout l;
  l.points = points;
  l.box = std::floor(
      std::min(static_cast<float>(width) / (points * 1.8f), static_cast<float>(height) / 7.0f));
  l.gap = std::floor(l.box * 0.6f);
  float total = points * l.box + (points - 1) * l.gap;
  l.left = std::floor((static_cast<float>(width) - total) / 2);
  l.top = std::floor(static_cast<float>(height) * 0.42f);
  return l;
}

}  // namespace natlab::experiment
