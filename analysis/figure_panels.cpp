// The panel figure of figure.hpp: a grid of x–y plots sharing one legend.
#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/figure.hpp"
#include "analysis/figure_draw.hpp"

namespace natlab::analysis {
namespace {

using namespace plot;

constexpr double legend_row = 14, title_height = 22;

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  void add(double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// Tick values of a log₁₀ axis over [lo, hi] (both > 0): the powers of ten, with 2× and 5×
// between them when the data span less than two decades, every other power past eight.
std::vector<double> log_ticks(double lo, double hi) {
  const int d0 = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
  const int d1 = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
  std::vector<double> t;
  if (d1 - d0 < 2) {
    for (int d = d0; d <= std::max(d1, d0 + 1); ++d)
      for (double m : {1.0, 2.0, 5.0}) {
        const double v = m * std::pow(10.0, d);
        if (v >= lo / 5.0001 && v <= hi * 5.0001) t.push_back(v);
      }
    // Keep only the span around the data: the last tick below and the first above.
    while (t.size() > 2 && t[1] <= lo) t.erase(t.begin());
    while (t.size() > 2 && t[t.size() - 2] >= hi) t.pop_back();
  } else {
    const int step = d1 - d0 > 8 ? 2 : 1;
    for (int d = d0; d <= d1 + step - 1; d += step) t.push_back(std::pow(10.0, d));
  }
  return t;
}

// "0.01" … "1000" as numbers, beyond that "1e4", "2e5": short enough to sit beside the axis.
std::string log_tick_text(double v) {
  if (v >= 1e-3 && v < 1e4) return format_number(v, 4);
  const int e = static_cast<int>(std::floor(std::log10(v) + 1e-9));
  return format_number(v / std::pow(10.0, e), 2) + "e" + std::to_string(e);
}

bool usable(const Panel& p, double y) { return std::isfinite(y) && (!p.log_y || y > 0); }

// A stroke or the marker of one series at (x, y).
void series_marker(cairo_t* cr, const PanelSeries& s, double x, double y) {
  if (s.mark == PanelMark::filled) marker_shape(cr, s.colour, s.shape, x, y, s.marker_size);
  if (s.mark == PanelMark::cross) marker_cross(cr, s.colour, x, y, s.marker_size);
}

void stroke_style(cairo_t* cr, const PanelSeries& s) {
  const auto& c = palette[s.colour % std::size(palette)];
  cairo_set_source_rgb(cr, c[0], c[1], c[2]);
  cairo_set_line_width(cr, 1.3);
  const double dash[] = {4.0, 2.5};
  cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
}

void draw_series(cairo_t* cr, const Panel& p, const PanelSeries& s, auto&& X, auto&& Y) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  if (s.line) {
    stroke_style(cr, s);
    bool pen = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !usable(p, s.y[i])) {
        pen = false;
        continue;
      }
      if (pen)
        cairo_line_to(cr, X(s.x[i]), Y(s.y[i]));
      else
        cairo_move_to(cr, X(s.x[i]), Y(s.y[i]));
      pen = true;
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(s.x[i]) && usable(p, s.y[i])) series_marker(cr, s, X(s.x[i]), Y(s.y[i]));
}

void draw_panel(cairo_t* cr, const Panel& p, double width, double height) {
  const double left = 54, right = 10, top = p.title.empty() ? 10 : 24, bottom = 42, inset = 6;
  const PlotArea a{left, top, width - left - right, height - top - bottom};
  Range rx, ry;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (std::isfinite(s.x[i]) && usable(p, s.y[i])) rx.add(s.x[i]), ry.add(s.y[i]);
  if (p.guide_x) rx.add(*p.guide_x);
  if (rx.empty()) rx.lo = 0, rx.hi = 1;
  if (ry.empty()) ry.lo = p.log_y ? 1 : 0, ry.hi = p.log_y ? 10 : 1;
  const auto xt = nice_ticks(rx.lo, rx.hi);
  const auto yt = p.log_y ? log_ticks(ry.lo, ry.hi) : nice_ticks(ry.lo, ry.hi);
  const double x0 = xt.front(), x1 = xt.back();
  const double y0 = p.log_y ? std::log10(yt.front()) : yt.front();
  const double y1 = p.log_y ? std::log10(yt.back()) : yt.back();
  auto X = [&](double v) { return a.left + inset + (a.width - inset) * (v - x0) / (x1 - x0); };
  auto Y = [&](double v) {
    const double t = p.log_y ? std::log10(v) : v;
    return a.top + (a.height - inset) * (1.0 - (t - y0) / (y1 - y0));
  };
  std::vector<Tick> y_ticks;
  if (p.log_y)
    for (double v : yt) y_ticks.push_back({Y(v), log_tick_text(v)});
  else
    y_ticks = value_ticks(yt, Y);
  draw_frame(cr, height, a, value_ticks(xt, X), y_ticks, p.x_label, p.y_label, p.title);
  cairo_save(cr);
  cairo_rectangle(cr, a.left, a.top - 4, a.width + 4, a.height + 4);
  cairo_clip(cr);
  if (p.guide_x) {
    const double dash[] = {3.0, 3.0};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
    cairo_set_line_width(cr, 0.9);
    line(cr, X(*p.guide_x), a.top, X(*p.guide_x), a.top + a.height);
    cairo_set_dash(cr, nullptr, 0, 0);
    if (!p.guide_label.empty()) text_at(cr, p.guide_label, X(*p.guide_x) - 3, a.top + 2, 8.5, 1, 0);
  }
  std::vector<const PanelSeries*> order;
  for (const auto& s : p.series) order.push_back(&s);
  std::stable_sort(order.begin(), order.end(),
                   [](const PanelSeries* a, const PanelSeries* b) { return a->layer < b->layer; });
  for (const PanelSeries* s : order) draw_series(cr, p, *s, X, Y);
  cairo_restore(cr);
}

// The legend's entries: the first series of each label, in order of appearance.
std::vector<const PanelSeries*> legend_entries(const PanelFigureSpec& f) {
  std::vector<const PanelSeries*> out;
  for (const auto& p : f.panels)
    for (const auto& s : p.series)
      if (!s.label.empty() && std::none_of(out.begin(), out.end(), [&](const PanelSeries* e) {
            return e->label == s.label;
          }))
        out.push_back(&s);
  return out;
}

struct Layout {
  int columns = 1, rows = 1;
  double legend_width = 0, width = 0, height = 0, top = 0;
};

Layout layout(const PanelFigureSpec& f) {
  Layout l;
  const int n = std::max<int>(1, static_cast<int>(f.panels.size()));
  l.columns = std::clamp(f.columns, 1, n);
  l.rows = (n + l.columns - 1) / l.columns;
  const auto entries = legend_entries(f);
  for (const PanelSeries* e : entries)
    l.legend_width = std::max(l.legend_width, 34 + 5.8 * static_cast<double>(e->label.size()));
  l.top = f.title.empty() ? 0 : title_height;
  l.width = l.columns * f.panel_width_pt + l.legend_width + (entries.empty() ? 0 : 6);
  l.height = std::max(l.top + l.rows * f.panel_height_pt,
                      l.top + 16 + legend_row * static_cast<double>(entries.size()));
  return l;
}

void draw_legend(cairo_t* cr, const PanelFigureSpec& f, const Layout& l) {
  const double x = l.columns * f.panel_width_pt + 10;
  double y = l.top + 16;
  for (const PanelSeries* e : legend_entries(f)) {
    if (e->line) {
      stroke_style(cr, *e);
      line(cr, x, y, x + 20, y);
      cairo_set_dash(cr, nullptr, 0, 0);
    }
    series_marker(cr, *e, x + 10, y);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, e->label, x + 26, y, 9.5, 0.0, 0.5);
    cairo_new_path(cr);
    y += legend_row;
  }
}

void draw_panels(cairo_t* cr, const PanelFigureSpec& f, const Layout& l) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  if (!f.title.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, f.title, l.columns * f.panel_width_pt / 2, 7, 11, 0.5, 0.0, true);
  }
  for (std::size_t i = 0; i < f.panels.size(); ++i) {
    const int row = static_cast<int>(i) / l.columns, col = static_cast<int>(i) % l.columns;
    cairo_save(cr);
    cairo_translate(cr, col * f.panel_width_pt, l.top + row * f.panel_height_pt);
    cairo_rectangle(cr, 0, 0, f.panel_width_pt, f.panel_height_pt);
    cairo_clip(cr);  // each panel's frame paints its own white page only
    draw_panel(cr, f.panels[i], f.panel_width_pt, f.panel_height_pt);
    cairo_restore(cr);
  }
  draw_legend(cr, f, l);
}

}  // namespace

void write_panels_svg(const PanelFigureSpec& f, const std::string& path) {
  const Layout l = layout(f);
  write_svg(path, l.width, l.height, [&](cairo_t* cr) { draw_panels(cr, f, l); });
}

void write_panels_png(const PanelFigureSpec& f, const std::string& path, double scale) {
  const Layout l = layout(f);
  write_png(path, l.width, l.height, scale, [&](cairo_t* cr) { draw_panels(cr, f, l); });
}

void write_panels(const PanelFigureSpec& f, const std::string& path, double png_scale) {
  if (path.ends_with(".svg"))
    write_panels_svg(f, path);
  else
    write_panels_png(f, path, png_scale);
}

}  // namespace natlab::analysis
