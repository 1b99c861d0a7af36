#include "stimuli/figure.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.hpp"
#include "motion/representation.hpp"

namespace natlab {

void FigureOptions::validate() const {
  if (poses < 1 || poses > 200) throw Error("poses must be 1..200");
  if (stride < 1) throw Error("stride must be at least 1");
  if (!(pixels_per_metre > 1 && pixels_per_metre < 5000))
    throw Error("pixels per metre must be in (1, 5000)");
  if (!(line_width_px > 0)) throw Error("line width must be positive");
  if (!(lightest >= 0 && lightest <= 1 && darkest >= 0 && darkest <= 1))
    throw Error("grey levels must be 0..1");
  if (min_spacing < 0) throw Error("min spacing must be >= 0");
}

namespace {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const noexcept { cairo_surface_destroy(s); }
};
struct CairoDeleter {
  void operator()(cairo_t* c) const noexcept { cairo_destroy(c); }
};

struct Pose {
  int frame;
  double shift;  // metres added along the horizontal axis
  double grey;
};

}  // namespace

void write_figure(const Motion& m, const std::string& path, const FigureOptions& o,
                  const Skeleton& skeleton) {
  o.validate();
  if (m.frames < 1) throw Error("motion has no frames");
  if (m.joints != skeleton.size())
    throw Error("motion has " + std::to_string(m.joints) + " joints, the skeleton " +
                std::to_string(skeleton.size()));
  bool svg = path.size() > 4 && path.substr(path.size() - 4) == ".svg";
  bool png = path.size() > 4 && path.substr(path.size() - 4) == ".png";
  if (!svg && !png) throw Error("figure file must end in .png or .svg: " + path);

  // The horizontal axis: the mean facing direction (side view), from the standard skeleton's
  // hips and shoulders; other skeletons are seen along +X.
  double heading = 0;
  if (m.joints == joint::count) {
    auto h = facing_angles(m, 10.0);
    double s = 0, c = 0;
    for (double a : h) s += std::sin(a), c += std::cos(a);
    heading = std::atan2(s, c);
  }
  double fx = std::sin(heading), fz = std::cos(heading);
  auto horiz = [&](int f, int j) {
    const float* p = m.at(f, j);
    return p[0] * fx + p[2] * fz;
  };

  std::vector<Pose> poses;
  if (o.style == FigureStyle::stroboscopic) {
    std::vector<int> frames;
    if (!o.times.empty()) {
      for (double t : o.times) {
        const double at = t * m.fps;
        const int f =
            std::isfinite(at) && at > -1 && at < m.frames ? static_cast<int>(std::lround(at)) : -1;
        if (f < 0 || f >= m.frames)
          throw Error("time " + std::to_string(t) + " s is outside the clip (0.." +
                      std::to_string(m.duration()) + " s)");
        frames.push_back(f);
      }
    } else {
      int n = std::min(o.poses, m.frames);
      for (int i = 0; i < n; ++i)
        frames.push_back(n == 1 ? 0
                                : static_cast<int>(std::lround(i * (m.frames - 1.0) / (n - 1))));
    }
    double shift = 0, prev = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      double x = horiz(frames[i], 0);
      if (i > 0 && x + shift < prev + o.min_spacing) shift = prev + o.min_spacing - x;
      prev = x + shift;
      double u = frames.size() == 1 ? 1.0 : static_cast<double>(i) / (frames.size() - 1);
      poses.push_back({frames[i], shift, o.lightest + (o.darkest - o.lightest) * u});
    }
  } else {
    for (int f = 0; f < m.frames; f += o.stride) {
      double u = m.frames == 1 ? 1.0 : static_cast<double>(f) / (m.frames - 1);
      poses.push_back({f, 0.0, o.lightest + (o.darkest - o.lightest) * u});
    }
  }

  // Bounds in metres.
  double x0 = 1e30, x1 = -1e30, y0 = 0, y1 = -1e30;
  for (const auto& p : poses)
    for (int j = 0; j < m.joints; ++j) {
      double x = horiz(p.frame, j) + p.shift, y = m.at(p.frame, j)[1];
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  double margin = 0.15, ppm = o.pixels_per_metre;
  int width = static_cast<int>(std::ceil((x1 - x0 + 2 * margin) * ppm));
  int height = static_cast<int>(std::ceil((y1 - y0 + 2 * margin) * ppm));
  if (width > 20000 || height > 20000)
    throw Error("figure would be " + std::to_string(width) + "x" + std::to_string(height) +
                " pixels; lower pixels per metre");
  auto to_px = [&](double x, double y) {
    return std::pair{(x - x0 + margin) * ppm, (y1 + margin - y) * ppm};
  };

  std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface(
      svg ? cairo_svg_surface_create(path.c_str(), width, height)
          : cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    throw Error("cannot create " + path + ": " +
                cairo_status_to_string(cairo_surface_status(surface.get())));
  std::unique_ptr<cairo_t, CairoDeleter> cr(cairo_create(surface.get()));
  cairo_t* c = cr.get();
  cairo_set_source_rgb(c, 1, 1, 1);
  cairo_paint(c);
  if (o.floor) {
    auto [ax, ay] = to_px(x0 - margin, 0.0);
    auto [bx, by] = to_px(x1 + margin, 0.0);
    cairo_set_source_rgb(c, 0.6, 0.6, 0.6);
    cairo_set_line_width(c, 1.0);
    cairo_move_to(c, ax, ay);
    cairo_line_to(c, bx, by);
    cairo_stroke(c);
  }
  cairo_set_line_cap(c, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(c, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_width(c, o.line_width_px);
  auto bones = skeleton.bones();
  int head = skeleton.index_of("Head");
  for (const auto& p : poses) {
    cairo_set_source_rgb(c, p.grey, p.grey, p.grey);
    for (auto [child, parent] : bones) {
      auto [ax, ay] = to_px(horiz(p.frame, parent) + p.shift, m.at(p.frame, parent)[1]);
      auto [bx, by] = to_px(horiz(p.frame, child) + p.shift, m.at(p.frame, child)[1]);
      cairo_move_to(c, ax, ay);
      cairo_line_to(c, bx, by);
    }
    cairo_stroke(c);
    if (head >= 0) {
      auto [hx, hy] = to_px(horiz(p.frame, head) + p.shift, m.at(p.frame, head)[1]);
      cairo_arc(c, hx, hy, o.line_width_px * 2.2, 0, 2 * M_PI);
      cairo_fill(c);
    }
  }
  cairo_surface_flush(surface.get());
  if (png) {
    cairo_status_t st = cairo_surface_write_to_png(surface.get(), path.c_str());
    if (st != CAIRO_STATUS_SUCCESS)
      throw Error("cannot write " + path + ": " + cairo_status_to_string(st));
  } else {
    cairo_surface_finish(surface.get());
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
      throw Error("cannot write " + path + ": " +
                  cairo_status_to_string(cairo_surface_status(surface.get())));
  }
}

}  // namespace natlab
