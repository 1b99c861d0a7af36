#include "analysis/figure.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "analysis/format.hpp"
#include "core/error.hpp"

namespace natlab::analysis {
namespace {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const noexcept { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const noexcept { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

void check(cairo_status_t st, const std::string& what) {
  if (st != CAIRO_STATUS_SUCCESS) throw Error(what + ": " + cairo_status_to_string(st));
}

Context make_context(cairo_surface_t* s, const std::string& path) {
  check(cairo_surface_status(s), "cannot create figure '" + path + "'");
  Context cr(cairo_create(s));
  check(cairo_status(cr.get()), "cannot draw figure '" + path + "'");
  return cr;
}

void text_at(cairo_t* cr, const std::string& s, double x, double y, double size, double align_x, double align_y,
             bool bold = false) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - e.x_bearing - align_x * e.width, y - e.y_bearing - align_y * e.height);
  cairo_show_text(cr, s.c_str());
}

void line(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  cairo_stroke(cr);
}

// Draws the whole figure in points onto `cr`.
void draw(cairo_t* cr, const FigureSpec& f) {
  const double W = f.width_pt, H = f.height_pt;
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_SQUARE);

  const double left = 58, right = 12, top = 10, bottom = 46;
  const double pw = W - left - right, ph = H - top - bottom;
  const std::size_t n = f.bars.size();

  // Bracket heights in data units: shortest spans first, each above the bars and brackets it spans.
  const double step = f.y_max * 0.09;
  std::vector<FigureBracket> br = f.brackets;
  std::stable_sort(br.begin(), br.end(), [](const FigureBracket& x, const FigureBracket& y) {
    return std::max(x.a, x.b) - std::min(x.a, x.b) < std::max(y.a, y.b) - std::min(y.a, y.b);
  });
  std::vector<double> level(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) level[i] = f.bars[i].mean + (std::isnan(f.bars[i].se) ? 0 : f.bars[i].se);
  std::vector<double> heights;
  double data_top = f.y_max;
  for (const auto& b : br) {
    const std::size_t lo = std::min(b.a, b.b), hi = std::max(b.a, b.b);
    double h = 0;
    for (std::size_t i = lo; i <= hi; ++i) h = std::max(h, level[i]);
    h += step;
    for (std::size_t i = lo; i <= hi; ++i) level[i] = h + step * 0.6;
    heights.push_back(h);
    data_top = std::max(data_top, h + step * 0.9);
  }
  auto Y = [&](double v) { return top + ph * (1.0 - v / data_top); };
  const double slot = pw / std::max<std::size_t>(n, 1);
  auto X = [&](std::size_t i) { return left + slot * (i + 0.5); };

  // Axes and ticks (integer ticks up to y_max).
  cairo_set_line_width(cr, 1.0);
  line(cr, left, Y(0), left, Y(f.y_max));
  line(cr, left, Y(0), left + pw, Y(0));
  const int ticks = static_cast<int>(std::floor(f.y_max + 1e-9));
  const int tick_step = ticks > 10 ? static_cast<int>(std::ceil(ticks / 10.0)) : 1;
  for (int t = 0; t <= ticks; t += tick_step) {
    line(cr, left - 4, Y(t), left, Y(t));
    text_at(cr, std::to_string(t), left - 7, Y(t), 10, 1.0, 0.5);
  }
  cairo_save(cr);
  cairo_translate(cr, 16, Y(f.y_max / 2));
  cairo_rotate(cr, -M_PI / 2);
  text_at(cr, f.y_label, 0, 0, 11, 0.5, 0.5);
  cairo_restore(cr);
  text_at(cr, f.x_label, left + pw / 2, H - 8, 11, 0.5, 1.0);

  // Bars: light grey with a black outline, so they print in black and white.
  const double bw = slot * 0.56;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& b = f.bars[i];
    cairo_rectangle(cr, X(i) - bw / 2, Y(b.mean), bw, Y(0) - Y(b.mean));
    cairo_set_source_rgb(cr, 0.82, 0.82, 0.82);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    if (!std::isnan(b.se) && b.se > 0) {
      const double cap = bw * 0.18;
      line(cr, X(i), Y(b.mean - b.se), X(i), Y(b.mean + b.se));
      line(cr, X(i) - cap, Y(b.mean + b.se), X(i) + cap, Y(b.mean + b.se));
      line(cr, X(i) - cap, Y(b.mean - b.se), X(i) + cap, Y(b.mean - b.se));
    }
    line(cr, X(i), Y(0), X(i), Y(0) + 4);
    text_at(cr, b.label, X(i), Y(0) + 8, 10.5, 0.5, 0.0);
  }

  // Brackets with their asterisks.
  cairo_set_line_width(cr, 0.9);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  for (std::size_t j = 0; j < br.size(); ++j) {
    const double x0 = X(std::min(br[j].a, br[j].b)) , x1 = X(std::max(br[j].a, br[j].b));
    const double y = Y(heights[j]), tick = ph * 0.025;
    cairo_move_to(cr, x0, y + tick);
    cairo_line_to(cr, x0, y);
    cairo_line_to(cr, x1, y);
    cairo_line_to(cr, x1, y + tick);
    cairo_stroke(cr);
    text_at(cr, br[j].stars, (x0 + x1) / 2, y - 1.5, 12, 0.5, 1.0, true);
  }
}

}  // namespace

FigureSpec figure_spec(const StudyResults& r) {
  FigureSpec f;
  double top = 1;
  for (const auto& d : r.descriptives) {
    f.bars.push_back({d.unit.level, d.unit.mean, d.unit.se});
    top = std::max({top, d.ratings.max, d.unit.mean + (std::isnan(d.unit.se) ? 0 : d.unit.se)});
  }
  f.y_max = std::ceil(top - 1e-9);
  for (const auto& p : r.tukey.pairs) {
    std::string s = stars(p.p_adj);
    if (!s.empty()) f.brackets.push_back({p.b, p.a, s});
  }
  std::string by = r.config.by;
  if (!by.empty()) by[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(by[0])));
  f.x_label = by;
  f.width_pt = std::max(240.0, 90.0 + 75.0 * f.bars.size());
  return f;
}

void write_figure_svg(const FigureSpec& f, const std::string& path) {
  Surface s(cairo_svg_surface_create(path.c_str(), f.width_pt, f.height_pt));
  {
    Context cr = make_context(s.get(), path);
    draw(cr.get(), f);
    check(cairo_status(cr.get()), "cannot draw figure '" + path + "'");
  }
  cairo_surface_finish(s.get());
  check(cairo_surface_status(s.get()), "cannot write figure '" + path + "'");
}

void write_figure_png(const FigureSpec& f, const std::string& path, double scale) {
  Surface s(cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(std::lround(f.width_pt * scale)),
                                       static_cast<int>(std::lround(f.height_pt * scale))));
  {
    Context cr = make_context(s.get(), path);
    cairo_scale(cr.get(), scale, scale);
    draw(cr.get(), f);
    check(cairo_status(cr.get()), "cannot draw figure '" + path + "'");
  }
  check(cairo_surface_write_to_png(s.get(), path.c_str()), "cannot write figure '" + path + "'");
}

}  // namespace natlab::analysis
