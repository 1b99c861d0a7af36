#pragma once
// How a stimulus video is encoded (stimuli/video.hpp writes it) and the ranges the encoder
// accepts. Plain C++, no FFmpeg: the protocol's [render] reader checks them without loading it.
#include <string>

namespace natlab {

struct VideoOptions {
  int fps = 60;
  int crf = 18;                   // x264 constant rate factor, 0 (lossless) .. 51
  std::string preset = "medium";  // x264 preset: ultrafast … veryslow
  int threads = 0;                // encoder threads; 0: FFmpeg chooses
  void validate() const;          // throws natlab::FieldError naming the protocol key
};

}  // namespace natlab
