#pragma once
// H.264 MP4 video through FFmpeg's libavcodec/libavformat/libswscale (not the ffmpeg program):
// yuv420p, constant frame rate, exactly one video frame per frame written, +faststart so players
// can start before the whole file has arrived.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "stimuli/video_options.hpp"

namespace natlab {

class VideoWriter {
 public:
  // Opens `path` and the libx264 encoder. Width and height must be even. Throws natlab::Error.
  VideoWriter(const std::string& path, int width, int height, const VideoOptions& options = {});
  ~VideoWriter();  // without finish(), the file is incomplete and removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // One frame of RGBA8 pixels, rows top to bottom, `stride` bytes apart (0: width × 4).
  void write_rgba(const std::uint8_t* rgba, int stride = 0);
  // Flushes the encoder and writes the trailer (the moov atom moves to the front).
  void finish();
  long frames_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What a video file holds, read back with libavformat (frames counted packet by packet).
struct VideoInfo {
  std::string codec;         // e.g. "h264"
  std::string pixel_format;  // e.g. "yuv420p"
  std::string container;     // e.g. "mov,mp4,m4a,3gp,3g2,mj2"
  int width = 0, height = 0;
  double fps = 0;       // the stream's average frame rate
  long frames = 0;      // video packets
  double duration = 0;  // seconds
};
VideoInfo probe_video(const std::string& path);

// Every frame of a video decoded into memory, for players that must not decode while a stimulus
// plays (the study app's video mode). Frames stay in the video's own compact form, 8-bit
// Y'CbCr 4:2:0 at the video's size (1.5 bytes a pixel; a 1080p frame is 3 MB, not the 8 MB of
// RGBA), and a frame whose chroma is neutral everywhere (a grey picture, as stick figures
// usually are) keeps its luma alone (1 byte a pixel). Players convert to RGB on the GPU.
struct DecodedVideo {
  struct Frame {
    std::vector<std::uint8_t> y;     // width × height
    std::vector<std::uint8_t> u, v;  // chroma_width × chroma_height each; both empty: neutral (128)
  };
  int width = 0, height = 0;
  int chroma_width = 0, chroma_height = 0;  // (width + 1) / 2, (height + 1) / 2
  double fps = 0;
  bool full_range = false;  // Y' 0..255 (JPEG range) instead of 16..235
  bool bt709 = false;       // BT.709 matrix instead of BT.601 (FFmpeg's default for unspecified)
  std::vector<Frame> frames;
  std::size_t bytes() const;  // the pixel memory held
  // One frame as RGBA8 (rows top to bottom), converted on the CPU as the player's shader does.
  std::vector<std::uint8_t> rgba(std::size_t frame) const;
};
// Decodes the first `max_frames` frames (all when negative). Throws natlab::Error naming the file.
// `reuse`: a decoded video no longer needed whose frame memory is filled again instead of new
// memory (a player decoding one stimulus after another touches no fresh pages).
DecodedVideo decode_video(const std::string& path, long max_frames = -1, DecodedVideo reuse = {});

}  // namespace natlab
