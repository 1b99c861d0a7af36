#pragma once
// How the stick figure looks (colours, sizes, picture size) and the ranges the renderer accepts.
// Plain C++, no GL: the protocol's [render] reader (stimuli/render_table.hpp) checks a style
// without loading the renderer (stimuli/render.hpp draws it).
#include <string>

namespace natlab {

struct Rgb {
  float r = 1, g = 1, b = 1;  // 0..1
  bool operator==(const Rgb&) const = default;
};
// "#rrggbb" → Rgb; throws natlab::Error otherwise.
Rgb parse_colour(const std::string& hex);
// Rgb → "#rrggbb" (lower case); parse_colour(colour_text(c)) == c for every parsed colour.
std::string colour_text(const Rgb& colour);

struct RenderStyle {
  int width = 1280, height = 720;  // pixels of the video / offscreen image
  int samples = 0;                 // MSAA samples of the offscreen framebuffer; 0: none, the shader
                                   // anti-aliases edges (llvmpipe: at most 4, and 4× costs ~6×)
  Rgb background{0, 0, 0};
  Rgb figure{1, 1, 1};
  double bone_width_px = 8;  // full width of every bone; joints are discs of this diameter
  bool head_marker = true;   // a disc on the Head joint
  double head_diameter_px = 28;
  bool floor_line = false;  // a line along the floor (y = 0) through the target
  Rgb floor_colour{0.5f, 0.5f, 0.5f};
  double floor_width_px = 2;
  bool shadow = false;  // the figure flattened onto the floor, drawn first
  Rgb shadow_colour{0.25f, 0.25f, 0.25f};

  void validate() const;  // throws natlab::FieldError naming the protocol key
};

}  // namespace natlab
