#pragma once
// The protocol's [render] table (and [render.camera]): what the stimuli look like and how their
// videos are encoded. Read with core's TomlSection, so a wrong key or value is "FILE:LINE: KEY:
// what"; the ranges are the style's, camera's and encoder's own validate(). No GL, no FFmpeg:
// commands that only check a protocol (natlab power) read it without the renderer.
#include "core/toml_section.hpp"
#include "stimuli/camera.hpp"
#include "stimuli/render_style.hpp"
#include "stimuli/video_options.hpp"

namespace natlab {

struct RenderProtocol {
  RenderStyle style;
  CameraOptions camera;
  VideoOptions video;  // its fps is the protocol's [stimuli] fps
};

// Reads the [render] table of `top` (the protocol's root) into `render`; absent keys keep their
// values. Throws natlab::Error "FILE:LINE: render.KEY: what".
void read_render_table(TomlSection& top, RenderProtocol& render);

}  // namespace natlab
