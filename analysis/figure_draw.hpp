#pragma once
// What the figures of analysis/ share (figure.cpp, figure_panels.cpp): cairo surfaces and
// their errors, text and lines, tick positions, the frame of a plot, the palette and markers.
// Internal to natlab::analysis; the figures themselves are declared in figure.hpp.
#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "analysis/format.hpp"
#include "core/error.hpp"

namespace natlab::analysis::plot {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const noexcept { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const noexcept { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

inline void check(cairo_status_t st, const std::string& what) {
  if (st != CAIRO_STATUS_SUCCESS) throw Error(what + ": " + cairo_status_to_string(st));
}

inline Context make_context(cairo_surface_t* s, const std::string& path) {
  check(cairo_surface_status(s), "cannot create figure '" + path + "'");
  Context cr(cairo_create(s));
  check(cairo_status(cr.get()), "cannot draw figure '" + path + "'");
  return cr;
}

inline void text_at(cairo_t* cr, const std::string& s, double x, double y, double size,
                    double align_x, double align_y, bool bold = false) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - e.x_bearing - align_x * e.width, y - e.y_bearing - align_y * e.height);
  cairo_show_text(cr, s.c_str());
}

inline void line(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  cairo_stroke(cr);
}

template <class Draw>
inline void write_svg(const std::string& path, double width_pt, double height_pt, Draw&& draw_on) {
  Surface s(cairo_svg_surface_create(path.c_str(), width_pt, height_pt));
  {
    Context cr = make_context(s.get(), path);
    draw_on(cr.get());
    check(cairo_status(cr.get()), "cannot draw figure '" + path + "'");
  }
  cairo_surface_finish(s.get());
  check(cairo_surface_status(s.get()), "cannot write figure '" + path + "'");
}

template <class Draw>
inline void write_png(const std::string& path, double width_pt, double height_pt, double scale,
                      Draw&& draw_on) {
  Surface s(cairo_image_surface_create(CAIRO_FORMAT_RGB24,
                                       static_cast<int>(std::lround(width_pt * scale)),
                                       static_cast<int>(std::lround(height_pt * scale))));
  {
    Context cr = make_context(s.get(), path);
    cairo_scale(cr.get(), scale, scale);
    draw_on(cr.get());
    check(cairo_status(cr.get()), "cannot draw figure '" + path + "'");
  }
  check(cairo_surface_write_to_png(s.get(), path.c_str()), "cannot write figure '" + path + "'");
}

// Round tick positions covering [lo, hi]: steps of 1, 2 or 5 times a power of ten.
inline std::vector<double> nice_ticks(double lo, double hi, int target = 5) {
  if (!(hi > lo)) {
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= pad, hi += pad;
  }
  const double raw = (hi - lo) / target, mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::floor(lo / step) * step; v <= hi + step * 1e-9; v += step)
    t.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  if (t.empty() || t.front() > lo) t.insert(t.begin(), t.front() - step);
  if (t.back() < hi) t.push_back(t.back() + step);
  return t;
}

inline std::string tick_text(double v, double step) {
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return format_fixed(v, decimals);
}

// A tick: where it is on its axis, in points, and its label.
struct Tick {
  double at;
  std::string text;
};

// Ticks at the values `t` (labels with as many decimals as their step needs), placed by `pos`;
// those outside [lo, hi] are left out.
template <class Pos>
std::vector<Tick> value_ticks(const std::vector<double>& t, Pos&& pos, double lo = -INFINITY,
                              double hi = INFINITY) {
  std::vector<Tick> out;
  const double step = t.size() > 1 ? t[1] - t[0] : 1;
  for (double v : t)
    if (v >= lo - 1e-12 && v <= hi + 1e-12) out.push_back({pos(v), tick_text(v, step)});
  return out;
}

// The plot area of the scatter, item and line plots, in points.
struct PlotArea {
  double left, top, width, height;
};

// What the scatter, item and line plots share: a white page, the x and y axis lines of the plot
// area, their ticks and labels, the axis titles and the title above the plot.
inline void draw_frame(cairo_t* cr, double page_height, const PlotArea& a,
                       const std::vector<Tick>& x_ticks, const std::vector<Tick>& y_ticks,
                       const std::string& x_label, const std::string& y_label,
                       const std::string& title) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  const double bottom = a.top + a.height;
  cairo_set_line_width(cr, 1.0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_SQUARE);
  line(cr, a.left, bottom, a.left + a.width, bottom);
  line(cr, a.left, a.top, a.left, bottom);
  for (const Tick& t : x_ticks) {
    line(cr, t.at, bottom, t.at, bottom + 4);
    text_at(cr, t.text, t.at, bottom + 7, 9.5, 0.5, 0.0);
  }
  for (const Tick& t : y_ticks) {
    line(cr, a.left - 4, t.at, a.left, t.at);
    text_at(cr, t.text, a.left - 7, t.at, 9.5, 1.0, 0.5);
  }
  text_at(cr, x_label, a.left + a.width / 2, page_height - 8, 11, 0.5, 1.0);
  cairo_save(cr);
  cairo_translate(cr, 14, a.top + a.height / 2);
  cairo_rotate(cr, -M_PI / 2);
  text_at(cr, y_label, 0, 0, 11, 0.5, 0.5);
  cairo_restore(cr);
  if (!title.empty()) text_at(cr, title, a.left + a.width / 2, 6, 10.5, 0.5, 0.0);
}

// Okabe-Ito colours.
inline constexpr double palette[][3] = {
    {0.0, 0.447, 0.698},   {0.902, 0.624, 0.0},   {0.835, 0.369, 0.0},   {0.0, 0.620, 0.451},
    {0.800, 0.475, 0.655}, {0.337, 0.706, 0.914}, {0.941, 0.894, 0.259}, {0.0, 0.0, 0.0}};

// A filled marker of palette colour `colour` and shape `shape` (0 circle, 1 square, 2 triangle,
// 3 diamond; modulo 4) with a thin black outline.
inline void marker_shape(cairo_t* cr, std::size_t colour, std::size_t shape, double x, double y,
                         double size) {
  const auto& c = palette[colour % std::size(palette)];
  switch (shape % 4) {
    case 0: cairo_arc(cr, x, y, size, 0, 2 * M_PI); break;
    case 1: cairo_rectangle(cr, x - size * 0.88, y - size * 0.88, size * 1.76, size * 1.76); break;
    case 2:
      cairo_move_to(cr, x, y - size * 1.15);
      cairo_line_to(cr, x + size * 1.05, y + size * 0.75);
      cairo_line_to(cr, x - size * 1.05, y + size * 0.75);
      cairo_close_path(cr);
      break;
    default:
      cairo_move_to(cr, x, y - size * 1.2);
      cairo_line_to(cr, x + size * 1.0, y);
      cairo_line_to(cr, x, y + size * 1.2);
      cairo_line_to(cr, x - size * 1.0, y);
      cairo_close_path(cr);
  }
  cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.85);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 0.6);
  cairo_stroke(cr);
}

// Colour and shape both follow the group: 8 colours, 4 shapes (the cue and item figures).
inline void marker(cairo_t* cr, std::size_t group, double x, double y, double size) {
  marker_shape(cr, group, group, x, y, size);
}

// An unfilled ×, in palette colour `colour`: stands apart from the filled markers.
inline void marker_cross(cairo_t* cr, std::size_t colour, double x, double y, double size) {
  const auto& c = palette[colour % std::size(palette)];
  cairo_set_source_rgb(cr, c[0], c[1], c[2]);
  cairo_set_line_width(cr, 0.9);
  line(cr, x - size, y - size, x + size, y + size);
  line(cr, x - size, y + size, x + size, y - size);
}

}  // namespace natlab::analysis::plot
