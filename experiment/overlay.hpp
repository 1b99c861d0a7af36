#pragma once
// Everything on the study screens that is not the stick figure: text (SDL2_ttf, DejaVu Sans),
// filled and outlined rectangles, and reading the screen back for screenshots. Draws into the
// current GL 3.3 context with its own small shader; the stick figure comes from the shared
// StickFigureRenderer, so stimuli look exactly like the videos.
#include <memory>
#include <string>

#include "stimuli/gl_context.hpp"
#include "stimuli/render.hpp"
#include "stimuli/video.hpp"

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
  // Draws text, each line centred on x, with the first line's top at y; returns the height used.
  // Lines are split at '\n' and wrapped at spaces (a word wider than a line is broken between
  // characters) to `max_width` pixels; 0: as wide as centring on x allows inside the screen less a
  // margin, so no text ever runs off the left or right edge.
  float text(const std::string& utf8, float x, float y, int pixel_size, const Rgba& colour,
             float max_width = 0);
  // The largest size from `preferred_px` down to `min_px` at which the text, wrapped to
  // `max_width`, is at most `max_height` tall (see fit_text).
  struct Fit {
    int pixel_size = 0;
    float height = 0;   // at pixel_size
    bool fits = false;  // false: not even at min_px (pixel_size is min_px)
  };
  Fit fit(const std::string& utf8, int preferred_px, int min_px, float max_width, float max_height);
  // Draws an RGBA8 image (rows top to bottom) into the rectangle, uploading it to a texture.
  void image(const std::uint8_t* rgba, int width, int height, float x, float y, float w, float h);
  // Draws one frame of a decoded video into the rectangle: its Y'CbCr planes are uploaded as
  // they are (1.5 or 1 bytes a pixel) and converted to RGB by the shader.
  void video_frame(const DecodedVideo& video, std::size_t frame, float x, float y, float w,
                   float h);
  Image read_screen(int width, int height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string default_font_path();

// Overlay::fit without a window (SDL_ttf only): lets a session check its text pages fit the
// screen before the window opens.
Overlay::Fit fit_text(const std::string& font_path, const std::string& utf8, int preferred_px,
                      int min_px, float max_width, float max_height);
// The margin kept free at the left and right edges of a screen `width` pixels wide.
float text_margin(int width);

}  // namespace natlab::experiment
