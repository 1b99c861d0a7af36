#pragma once
// Motion → stick-figure MP4: the offscreen renderer and the H.264 writer, pipelined (one thread
// renders frames into a small queue while the calling thread encodes them).
#include <functional>
#include <string>

#include "motion/motion.hpp"
#include "stimuli/render.hpp"
#include "stimuli/video.hpp"

namespace natlab {

struct RenderJobTimes {
  double render_seconds = 0;  // rendering + read-back, on the render thread
  double encode_seconds = 0;  // colour conversion + x264 + muxing, on the calling thread
  double wall_seconds = 0;
};

// Writes one video frame per motion frame. `on_frame(done, total)` reports encoded frames.
// The motion's fps must equal the video's. Throws natlab::Error; a failed file is removed.
RenderJobTimes render_motion_video(const Motion& motion, const std::string& path,
                                   const CameraOptions& camera, const RenderStyle& style,
                                   const VideoOptions& video,
                                   const std::function<void(int, int)>& on_frame = {});

}  // namespace natlab
