#pragma once
// The one stick-figure renderer of natlab: bones as screen-space quads of constant
// pixel width with round caps and joints, an optional head marker, floor line and ground shadow.
//
// The renderer does not own a GL context. It draws into whatever OpenGL 3.3 core (or GLES 3.0)
// context is current on the calling thread, into the bound framebuffer and the given viewport, so
// the study app draws on screen exactly what `natlab render` writes to video (HeadlessGlContext,
// stimuli/gl_context.hpp). Edges are anti-aliased analytically in the fragment shader (coverage
// from the distance to the bone), so no multisampling is needed; MSAA can still be added.
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "motion/motion.hpp"
#include "motion/skeleton.hpp"
#include "motion/vec3.hpp"
#include "stimuli/camera.hpp"
#include "stimuli/render_style.hpp"

namespace natlab {

// Resolves a GL entry point by name (eglGetProcAddress, SDL_GL_GetProcAddress, …).
using GlProcLoader = void* (*)(const char* name);

class StickFigureRenderer {
 public:
  // Needs a current GL context; compiles its shaders there. Throws natlab::Error.
  explicit StickFigureRenderer(GlProcLoader loader, const Skeleton& skeleton = standard_skeleton());
  ~StickFigureRenderer();
  StickFigureRenderer(StickFigureRenderer&&) noexcept;
  StickFigureRenderer& operator=(StickFigureRenderer&&) noexcept;
  StickFigureRenderer(const StickFigureRenderer&) = delete;
  StickFigureRenderer& operator=(const StickFigureRenderer&) = delete;

  // Clears the viewport to the background and draws frame `frame` of `motion` into the bound
  // framebuffer. The viewport is (0, 0, viewport_width, viewport_height); the style's
  // width/height are not used here, so a window of any size can show the figure.
  void draw(const Motion& motion, int frame, const CameraOptions& camera, const RenderStyle& style,
            int viewport_width, int viewport_height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace natlab
