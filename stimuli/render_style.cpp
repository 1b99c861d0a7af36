#include "stimuli/render_style.hpp"

#include <cmath>
#include <cstddef>
#include <cstdio>

#include "core/error.hpp"
#include "core/field_check.hpp"

namespace natlab {

Rgb parse_colour(const std::string& hex) {
  auto bad = [&] { return Error("colour '" + hex + "' is not of the form #rrggbb"); };
  if (hex.size() != 7 || hex[0] != '#') throw bad();
  int v[3];
  for (int i = 0; i < 3; ++i) {
    int x = 0;
    for (int k = 0; k < 2; ++k) {
      char c = hex[static_cast<std::size_t>(1 + 2 * i + k)];
      int d = (c >= '0' && c <= '9')   ? c - '0'
              : (c >= 'a' && c <= 'f') ? c - 'a' + 10
              : (c >= 'A' && c <= 'F') ? c - 'A' + 10
                                       : -1;
      if (d < 0) throw bad();
      x = x * 16 + d;
    }
    v[i] = x;
  }
  return {v[0] / 255.0f, v[1] / 255.0f, v[2] / 255.0f};
}

std::string colour_text(const Rgb& colour) {
  auto byte = [](float v) { return static_cast<int>(std::lround(v * 255.0f)); };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(colour.r), byte(colour.g), byte(colour.b));
  return buf;
}

// The ranges of the protocol's [render] keys, stated here once (the protocol reader calls this).
void RenderStyle::validate() const {
  require_in_range("width", static_cast<long>(width), 16, 8192);
  require_in_range("height", static_cast<long>(height), 16, 8192);
  if (width % 2)
    throw FieldError("width", "must be even (yuv420p video), not " + std::to_string(width));
  if (height % 2)
    throw FieldError("height", "must be even (yuv420p video), not " + std::to_string(height));
  require_in_range("samples", static_cast<long>(samples), 0, 16);
  require_in_range("bone_width", bone_width_px, 0.0, 200.0, true);
  require_in_range("head_diameter", head_diameter_px, 0.0, 400.0);
  require_in_range("floor_width", floor_width_px, 0.0, 200.0, true);
}

}  // namespace natlab
