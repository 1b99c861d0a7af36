#pragma once
// The study's figure: mean per level with standard-error bars, and brackets with asterisks over
// the pairs that Tukey's HSD finds different (* p < .05, ** p < .01, *** p < .001). Black, white
// and grey only, DejaVu Sans, drawn once by cairo onto an SVG or a PNG surface. And the cue
// figure of the section on ratings and motion cues (a scatter plot, below).
#include <optional>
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
  std::size_t brackets_left_out = 0;  // significant pairs not drawn (more than max_figure_brackets)
};

// A bar per level fits up to max_figure_levels; past that no figure is drawn (the report says
// so). Brackets are drawn for up to max_figure_brackets significant pairs, none beyond (a stack
// of hundreds would push the bars off the page); FigureSpec::brackets_left_out counts them.
constexpr std::size_t max_figure_levels = 24;
constexpr std::size_t max_figure_brackets = 10;
bool figure_fits(const StudyResults& r);
FigureSpec figure_spec(const StudyResults& r);  // y_max: the largest rating seen, rounded up
void write_figure_svg(const FigureSpec& f, const std::string& path);
void write_figure_png(const FigureSpec& f, const std::string& path,
                      double scale = 3.0);  // 3x: ~216 dpi

// The cue figure: one point per stimulus, mean rating against a motion cue, coloured (and shaped,
// so that it prints in grey) by category, with the least-squares line and a legend. Colours are
// the Okabe-Ito palette, safe for colour-blind readers.
struct ScatterPoint {
  double x = 0, y = 0;
  std::size_t group = 0;  // index into ScatterSpec::groups
};
struct ScatterSpec {
  std::vector<std::string> groups;
  std::vector<ScatterPoint> points;
  std::string x_label;
  std::string y_label = "Mean rating";
  std::string title;  // above the plot, e.g. "r = -0.95, n = 45"
  double width_pt = 380, height_pt = 300;
};

// Mean rating against the cue with the largest |r|; nullopt when r.cues has none.
std::optional<ScatterSpec> cue_figure_spec(const StudyResults& r);
void write_scatter_svg(const ScatterSpec& f, const std::string& path);
void write_scatter_png(const ScatterSpec& f, const std::string& path, double scale = 3.0);

// A line plot: one line with markers per series (Okabe-Ito colours and shapes as above) against
// a logarithmic x axis with a tick at every x of the data, y from y_min to y_max, an optional
// dashed reference line, a legend on the right. `natlab power` draws power against participants.
struct LineSeries {
  std::string label;
  std::vector<double> x, y;  // y NaN: no point
};
struct LinePlotSpec {
  std::vector<LineSeries> series;
  std::string x_label, y_label, title;
  double y_min = 0, y_max = 1;
  std::optional<double> reference_y;
  double width_pt = 440, height_pt = 300;
};
void write_line_plot_svg(const LinePlotSpec& f, const std::string& path);
void write_line_plot_png(const LinePlotSpec& f, const std::string& path, double scale = 3.0);

// The item figure of the mixed-model section: each stimulus's mean rating as a point in its
// level's column (sorted left to right, markers as the cue figure's), a black line at the mean of
// the column, so that a reader sees how far the stimuli of a level spread (what the stimulus
// variance of the mixed model measures). y from the scale's ends (wider if a mean lies outside).
struct ItemFigureSpec {
  std::vector<std::string> levels;
  std::vector<std::vector<double>> means;  // per level: its stimuli's means
  std::string x_label = "Category";
  std::string y_label = "Mean rating per stimulus";
  std::string title;
  double y_min = 1, y_max = 5;
  double width_pt = 340, height_pt = 300;
};
// nullopt without stimuli or with more than max_figure_levels levels.
std::optional<ItemFigureSpec> item_figure_spec(const StudyResults& r);
void write_item_figure_svg(const ItemFigureSpec& f, const std::string& path);
void write_item_figure_png(const ItemFigureSpec& f, const std::string& path, double scale = 3.0);

}  // namespace natlab::analysis
