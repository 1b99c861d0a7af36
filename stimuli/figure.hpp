#pragma once
// Paper figures of a motion (SPEC §4), drawn with cairo as vector graphics (SVG) or PNG: an
// orthographic side view — horizontal axis along the figure's mean facing, vertical axis up —
// with the floor as a thin line.
//   stroboscopic: poses at chosen times side by side along the path (spread apart where the
//                 figure moves less than `min_spacing` between two of them);
//   rotoscopic:   every `stride`-th pose overlaid in place, lighter early, darker late.
#include <string>
#include <vector>

#include "motion/motion.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

enum class FigureStyle { stroboscopic, rotoscopic };

struct FigureOptions {
  FigureStyle style = FigureStyle::stroboscopic;
  std::vector<double> times;  // seconds, stroboscopic; empty: `poses` evenly spaced over the clip
  int poses = 8;
  double min_spacing = 0.6;  // metres between stroboscopic poses
  int stride = 4;            // frames between rotoscopic poses
  double pixels_per_metre = 160;
  double line_width_px = 3;
  double lightest = 0.82;  // grey level of the earliest pose (0 black, 1 white)
  double darkest = 0.0;    // grey level of the latest pose
  bool floor = true;
  void validate() const;
};

// Writes FILE.png or FILE.svg (chosen by the extension). Throws natlab::Error.
void write_figure(const Motion& motion, const std::string& path, const FigureOptions& options,
                  const Skeleton& skeleton = standard_skeleton());

}  // namespace natlab
