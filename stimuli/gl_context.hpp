#pragma once
// A headless OpenGL 3.3 core context (EGL on Mesa's surfaceless platform: no X server, no GPU
// needed) with a framebuffer (multisampled when asked for; the renderer anti-aliases itself) that is read back as RGBA8 images.
// This is what `natlab render` and the tests use; the study app has its own on-screen context and
// uses the same StickFigureRenderer.
//
// A context is current on the thread that created it; create one per rendering thread.
#include <cstdint>
#include <memory>
#include <vector>

#include "stimuli/render.hpp"

namespace natlab {

// An 8-bit RGBA image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width × height × 4
  const std::uint8_t* pixel(int x, int y) const {
    return &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
  }
};

class HeadlessGlContext {
 public:
  // Throws natlab::Error when EGL, the context or the framebuffer cannot be created.
  HeadlessGlContext(int width, int height, int samples);
  ~HeadlessGlContext();
  HeadlessGlContext(const HeadlessGlContext&) = delete;
  HeadlessGlContext& operator=(const HeadlessGlContext&) = delete;

  int width() const;
  int height() const;
  int samples() const;           // what the driver gave (0: no MSAA)
  static GlProcLoader loader();  // eglGetProcAddress
  void bind();                   // makes the context current and binds the drawing framebuffer
  // Resolves the framebuffer (if multisampled) and reads it back into `out` (resized as needed).
  void read(Image& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Renders one frame of a motion offscreen: a convenience for tests, figures and `--format png`.
Image render_frame(const Motion& motion, int frame, const CameraOptions& camera,
                   const RenderStyle& style);

// PNG files of Image (through cairo).
void write_png(const std::string& path, const Image& image);
Image read_png(const std::string& path);

}  // namespace natlab
