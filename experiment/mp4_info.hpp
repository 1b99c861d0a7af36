#pragma once
// What an MP4 file says about its video track, read from its boxes (ISO/IEC 14496-12) without
// FFmpeg: enough for `natlab export web` to check a stimulus set's rendered videos (frames,
// frame rate, size) and to name their codec to the browser (canPlayType), while the natlab
// executable stays free of FFmpeg.
#include <string>

namespace natlab::experiment {

struct Mp4Info {
  int width = 0, height = 0;  // the video track's display size (tkhd)
  long frames = 0;            // samples of the video track (stsz)
  double fps = 0;             // frames / (media duration / timescale)
  std::string codec;          // RFC 6381 codec string, e.g. "avc1.64001f"; "" for no avcC
};

// Throws natlab::Error "FILE: ..." when the file is not an MP4 with a video track.
Mp4Info probe_mp4(const std::string& path);

}  // namespace natlab::experiment
