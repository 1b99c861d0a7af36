#include "analysis/figure.hpp"

#include <algorithm>
#include <cmath>

#include "analysis/figure_draw.hpp"
#include "analysis/format.hpp"
#include "core/error.hpp"

namespace natlab::analysis {
namespace {

using namespace plot;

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
  for (std::size_t i = 0; i < n; ++i)
    level[i] = f.bars[i].mean + (std::isnan(f.bars[i].se) ? 0 : f.bars[i].se);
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
    const double x0 = X(std::min(br[j].a, br[j].b)), x1 = X(std::max(br[j].a, br[j].b));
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

bool figure_fits(const StudyResults& r) { return r.levels.size() <= max_figure_levels; }

FigureSpec figure_spec(const StudyResults& r) {
  if (!figure_fits(r))
    throw Error("a figure shows at most " + std::to_string(max_figure_levels) + " levels, not " +
                std::to_string(r.levels.size()));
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
  if (f.brackets.size() > max_figure_brackets) {
    f.brackets_left_out = f.brackets.size();
    f.brackets.clear();
  }
  std::string by = r.config.by;
  if (!by.empty()) by[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(by[0])));
  f.x_label = by;
  f.width_pt = std::max(240.0, 90.0 + 75.0 * f.bars.size());
  return f;
}

namespace {

using namespace plot;

void draw_scatter(cairo_t* cr, const ScatterSpec& f) {
  const double legend_w = 70;
  const double left = 52, right = 12 + legend_w, top = f.title.empty() ? 10 : 26, bottom = 46;
  const double pw = f.width_pt - left - right, ph = f.height_pt - top - bottom;
  double xlo = 0, xhi = 1, ylo = 0, yhi = 1;
  if (!f.points.empty()) {
    xlo = xhi = f.points.front().x;
    ylo = yhi = f.points.front().y;
    for (const auto& p : f.points)
      xlo = std::min(xlo, p.x), xhi = std::max(xhi, p.x), ylo = std::min(ylo, p.y),
      yhi = std::max(yhi, p.y);
  }
  const auto xt = nice_ticks(xlo, xhi), yt = nice_ticks(ylo, yhi);
  const double x0 = xt.front(), x1 = xt.back(), y0 = yt.front(), y1 = yt.back();
  const double inset = 6;  // points on the lowest tick stay off the axis line
  auto X = [&](double v) { return left + inset + (pw - inset) * (v - x0) / (x1 - x0); };
  auto Y = [&](double v) { return top + (ph - inset) * (1.0 - (v - y0) / (y1 - y0)); };
  draw_frame(cr, f.height_pt, {left, top, pw, ph}, value_ticks(xt, X), value_ticks(yt, Y),
             f.x_label, f.y_label, f.title);

  // Least-squares line over the points' x range, dashed grey.
  if (f.points.size() >= 2) {
    double mx = 0, my = 0;
    for (const auto& p : f.points) mx += p.x, my += p.y;
    mx /= static_cast<double>(f.points.size()), my /= static_cast<double>(f.points.size());
    double sxy = 0, sxx = 0;
    for (const auto& p : f.points) sxy += (p.x - mx) * (p.y - my), sxx += (p.x - mx) * (p.x - mx);
    if (sxx > 0) {
      const double b = sxy / sxx;
      cairo_save(cr);
      cairo_rectangle(cr, left, top, pw, ph);
      cairo_clip(cr);
      const double dash[] = {4.0, 3.0};
      cairo_set_dash(cr, dash, 2, 0);
      cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
      cairo_set_line_width(cr, 1.0);
      line(cr, X(xlo), Y(my + b * (xlo - mx)), X(xhi), Y(my + b * (xhi - mx)));
      cairo_restore(cr);
    }
  }
  for (const auto& p : f.points) marker(cr, p.group, X(p.x), Y(p.y), 3.2);

  // Legend.
  const double lx = left + pw + 16;
  for (std::size_t g = 0; g < f.groups.size(); ++g) {
    const double ly = top + 8 + 16.0 * static_cast<double>(g);
    marker(cr, g, lx, ly, 3.2);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, f.groups[g], lx + 9, ly, 10, 0.0, 0.5);
  }
}

// The item figure: per level a column of its stimuli's means, sorted from lowest to highest left
// to right (so that equal means stay apart), markers as the cue figure's, and a black line at the
// mean of the column.
void draw_items(cairo_t* cr, const ItemFigureSpec& f) {
  const double left = 52, right = 12, top = f.title.empty() ? 10 : 26, bottom = 46;
  const double pw = f.width_pt - left - right, ph = f.height_pt - top - bottom;
  const auto yt = nice_ticks(f.y_min, f.y_max);
  const double y0 = yt.front(), y1 = yt.back();
  auto Y = [&](double v) { return top + ph * (1.0 - (v - y0) / (y1 - y0)); };
  const std::size_t n = f.levels.size();
  const double slot = pw / static_cast<double>(std::max<std::size_t>(n, 1));
  draw_frame(cr, f.height_pt, {left, top, pw, ph}, {}, value_ticks(yt, Y), f.x_label, f.y_label,
             f.title);
  for (std::size_t g = 0; g < n; ++g) {
    const double cx = left + slot * (static_cast<double>(g) + 0.5);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, f.levels[g], cx, top + ph + 7, 10, 0.5, 0.0);
    cairo_new_path(cr);  // show_text leaves a current point that an arc would join
    std::vector<double> m = f.means[g];
    std::sort(m.begin(), m.end());
    if (m.empty()) continue;
    const double spread = slot * 0.62;
    double sum = 0;
    for (double v : m) sum += v;
    for (std::size_t i = 0; i < m.size(); ++i) {
      const double t =
          m.size() > 1 ? static_cast<double>(i) / static_cast<double>(m.size() - 1) - 0.5 : 0.0;
      marker(cr, g, cx + t * spread, Y(m[i]), m.size() > 60 ? 2.2 : 3.0);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 2.0);
    const double mean = sum / static_cast<double>(m.size());
    line(cr, cx - spread / 2 - 6, Y(mean), cx + spread / 2 + 6, Y(mean));
    cairo_set_line_width(cr, 1.0);
  }
}

}  // namespace

void write_figure_svg(const FigureSpec& f, const std::string& path) {
  write_svg(path, f.width_pt, f.height_pt, [&](cairo_t* cr) { draw(cr, f); });
}

void write_figure_png(const FigureSpec& f, const std::string& path, double scale) {
  write_png(path, f.width_pt, f.height_pt, scale, [&](cairo_t* cr) { draw(cr, f); });
}

std::optional<ScatterSpec> cue_figure_spec(const StudyResults& r) {
  if (!r.cues || !r.cues->strongest) return std::nullopt;
  const CueAnalysis& a = *r.cues;
  const CueRelation& c = a.cues[*a.strongest];
  ScatterSpec f;
  f.groups = a.categories;
  f.x_label = c.label;
  f.y_label = "Mean rating per stimulus";
  for (const auto& s : a.stimuli) {
    auto it = s.cues.find(c.name);
    if (it == s.cues.end() || !std::isfinite(it->second)) continue;
    const auto g = std::find(f.groups.begin(), f.groups.end(), s.category);
    f.points.push_back({it->second, s.mean_rating, static_cast<std::size_t>(g - f.groups.begin())});
  }
  f.title = "r = " + format_fixed(c.pearson.r, 2) + ", \u03C1 = " + format_fixed(c.spearman.r, 2) +
            ", n = " + std::to_string(c.pearson.n);
  return f;
}

void write_scatter_svg(const ScatterSpec& f, const std::string& path) {
  write_svg(path, f.width_pt, f.height_pt, [&](cairo_t* cr) { draw_scatter(cr, f); });
}

void write_scatter_png(const ScatterSpec& f, const std::string& path, double scale) {
  write_png(path, f.width_pt, f.height_pt, scale, [&](cairo_t* cr) { draw_scatter(cr, f); });
}

namespace {

using namespace plot;

void draw_lines(cairo_t* cr, const LinePlotSpec& f) {
  double legend_w = 0;
  for (const auto& s : f.series)
    legend_w = std::max(legend_w, 22 + 5.6 * static_cast<double>(s.label.size()));
  const double left = 52, right = 12 + legend_w, top = f.title.empty() ? 10 : 26, bottom = 46;
  const double pw = f.width_pt - left - right, ph = f.height_pt - top - bottom;
  std::vector<double> xs;
  for (const auto& s : f.series)
    for (double x : s.x)
      if (x > 0 && std::find(xs.begin(), xs.end(), x) == xs.end()) xs.push_back(x);
  std::sort(xs.begin(), xs.end());
  const double lx0 = xs.empty() ? 0 : std::log(xs.front()),
               lx1 = xs.empty() ? 1 : std::log(xs.back());
  const double span = lx1 > lx0 ? lx1 - lx0 : 1, inset = 12;
  auto X = [&](double v) {
    return left + inset + (pw - 2 * inset) * (xs.size() > 1 ? (std::log(v) - lx0) / span : 0.5);
  };
  auto Y = [&](double v) { return top + ph * (1.0 - (v - f.y_min) / (f.y_max - f.y_min)); };
  std::vector<Tick> x_ticks;  // one at every x of the data
  for (double v : xs) x_ticks.push_back({X(v), format_number(v, 6)});
  draw_frame(cr, f.height_pt, {left, top, pw, ph}, x_ticks,
             value_ticks(nice_ticks(f.y_min, f.y_max), Y, f.y_min, f.y_max), f.x_label, f.y_label,
             f.title);
  if (f.reference_y) {
    cairo_save(cr);
    const double dash[] = {4.0, 3.0};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
    line(cr, left, Y(*f.reference_y), left + pw, Y(*f.reference_y));
    cairo_restore(cr);
  }
  for (std::size_t g = 0; g < f.series.size(); ++g) {
    const auto& s = f.series[g];
    const auto& c = palette[g % std::size(palette)];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 1.4);
    bool pen = false;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i]) || !(s.x[i] > 0)) {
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
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.y[i]) && s.x[i] > 0) marker(cr, g, X(s.x[i]), Y(s.y[i]), 3.0);
    const double ly = top + 8 + 16.0 * static_cast<double>(g), lxx = left + pw + 16;
    marker(cr, g, lxx, ly, 3.0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text_at(cr, s.label, lxx + 9, ly, 10, 0.0, 0.5);
  }
}

}  // namespace

void write_line_plot_svg(const LinePlotSpec& f, const std::string& path) {
  write_svg(path, f.width_pt, f.height_pt, [&](cairo_t* cr) { draw_lines(cr, f); });
}

void write_line_plot_png(const LinePlotSpec& f, const std::string& path, double scale) {
  write_png(path, f.width_pt, f.height_pt, scale, [&](cairo_t* cr) { draw_lines(cr, f); });
}

std::optional<ItemFigureSpec> item_figure_spec(const StudyResults& r) {
  if (r.stimulus_means.empty() || r.levels.size() > max_figure_levels) return std::nullopt;
  ItemFigureSpec f;
  f.levels = r.levels;
  f.means.resize(r.levels.size());
  for (const auto& s : r.stimulus_means) f.means[s.level].push_back(s.mean);
  f.x_label = r.config.by == "category" ? "Category" : r.config.by;
  f.y_min = r.config.scale_min;
  f.y_max = r.config.scale_max;
  for (const auto& s : r.stimulus_means)
    f.y_min = std::min(f.y_min, s.mean), f.y_max = std::max(f.y_max, s.mean);
  f.title = std::to_string(r.stimulus_means.size()) + " stimuli; line: mean of the stimulus means";
  f.width_pt = std::max(300.0, 90.0 * static_cast<double>(r.levels.size()) + 70);
  return f;
}
void write_item_figure_svg(const ItemFigureSpec& f, const std::string& path) {
  write_svg(path, f.width_pt, f.height_pt, [&](cairo_t* cr) { draw_items(cr, f); });
}
void write_item_figure_png(const ItemFigureSpec& f, const std::string& path, double scale) {
  write_png(path, f.width_pt, f.height_pt, scale, [&](cairo_t* cr) { draw_items(cr, f); });
}

}  // namespace natlab::analysis
