#pragma once
// The study's figure: mean per level with standard-error bars, and brackets with asterisks over
// the pairs that Tukey's HSD finds different (* p < .05, ** p < .01, *** p < .001). Black, white
// and grey only, DejaVu Sans, drawn once by cairo onto an SVG or a PNG surface.
#include <string>
#include <vector>

#include "analysis/study.hpp"

namespace natlab::analysis {

struct FigureBar {
  std::string label;
  double mean = 0, se = 0;
};
struct FigureBracket {
  std::size_t a = 0, b = 0;  // bar indices
  std::string stars;
};
struct FigureSpec {
  std::vector<FigureBar> bars;
  std::vector<FigureBracket> brackets;
  std::string x_label = "Category";
  std::string y_label = "Mean rating (\u00B1 SE)";
  double y_max = 5;  // top tick of the axis; brackets may rise above it
  double width_pt = 340, height_pt = 300;
};

FigureSpec figure_spec(const StudyResults& r);  // y_max: the largest rating seen, rounded up
void write_figure_svg(const FigureSpec& f, const std::string& path);
void write_figure_png(const FigureSpec& f, const std::string& path, double scale = 3.0);  // 3x: ~216 dpi

}  // namespace natlab::analysis
