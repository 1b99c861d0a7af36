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

// A figure of panels in a grid (row by row, `columns` wide), each an x–y plot with linear axes
// (or a log₁₀ y axis), and one legend for the whole figure on the right: the model's latent,
// trajectory and training figures. A series is a line, markers or both, in one of the 8 palette
// colours; series with the same label share a legend entry.
enum class PanelMark { none, filled, cross };
struct PanelSeries {
  std::string label;         // legend entry; empty: none
  std::vector<double> x, y;  // a non-finite value: no point, and a line breaks there
  std::size_t colour = 0;    // palette index (Okabe-Ito, 7 is black)
  std::size_t shape = 0;     // of filled markers: 0 circle, 1 square, 2 triangle, 3 diamond
  bool line = true, dashed = false;
  PanelMark mark = PanelMark::none;
  double marker_size = 3.0;
  int layer = 0;  // series are drawn by increasing layer (in order within one): lower is behind
};
struct Panel {
  std::string title, x_label, y_label;
  std::vector<PanelSeries> series;
  bool log_y = false;             // values ≤ 0 are left out
  std::optional<double> guide_x;  // a dashed grey vertical line there (e.g. the chosen epoch)
  std::string guide_label;        // written beside the guide line
};
struct PanelFigureSpec {
  std::vector<Panel> panels;
  int columns = 2;
  double panel_width_pt = 250, panel_height_pt = 190;
  std::string title;  // above the panels
};
void write_panels_svg(const PanelFigureSpec& f, const std::string& path);
void write_panels_png(const PanelFigureSpec& f, const std::string& path, double scale = 3.0);
// Either of the two by the file's extension (.svg, else PNG).
void write_panels(const PanelFigureSpec& f, const std::string& path, double png_scale = 3.0);

}  // namespace natlab::analysis
