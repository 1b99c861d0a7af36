#pragma once
// Everything on the study screens that is not the stick figure: text (SDL2_ttf, DejaVu Sans),
// filled and outlined rectangles, and reading the screen back for screenshots. Draws into the
// current GL 3.3 context with its own small shader; the stick figure comes from the shared
// StickFigureRenderer, so stimuli look exactly like the videos.
#include <memory>
#include <string>

#include "stimuli/gl_context.hpp"
#include "stimuli/render.hpp"

namespace natlab::experiment {

struct Rgba {
  float r = 1, g = 1, b = 1, a = 1;
};

class Overlay {
 public:
  // Needs a current GL context. `font_path` is a TrueType font (default: DejaVu Sans).
  Overlay(GlProcLoader loader, const std::string& font_path);
  ~Overlay();
  Overlay(const Overlay&) = delete;
  Overlay& operator=(const Overlay&) = delete;

  void begin(int width, int height);  // viewport and pixel coordinates (origin top-left)
  void clear(const Rgb& colour);
  void rect(float x, float y, float w, float h, const Rgba& colour);
  void outline(float x, float y, float w, float h, float thickness, const Rgba& colour);
  // Draws text (lines split at '\n'), each line centred on x, with the first line's top at y;
  // returns the height used.
  float text(const std::string& utf8, float x, float y, int pixel_size, const Rgba& colour);
  // Draws an RGBA8 image (rows top to bottom) into the rectangle, uploading it to a texture.
  void image(const std::uint8_t* rgba, int width, int height, float x, float y, float w, float h);
  Image read_screen(int width, int height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string default_font_path();

}  // namespace natlab::experiment
