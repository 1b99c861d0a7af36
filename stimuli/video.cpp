#include "stimuli/video.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include "core/error.hpp"

namespace natlab {

namespace {

std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// Move-only owners of the FFmpeg handles; each deleter is noexcept and null-safe.
struct FormatOutputDeleter {
  void operator()(AVFormatContext* f) const noexcept {
    if (!f) return;
    if (f->pb && !(f->oformat->flags & AVFMT_NOFILE)) avio_closep(&f->pb);
    avformat_free_context(f);
  }
};
struct FormatInputDeleter {
  void operator()(AVFormatContext* f) const noexcept { avformat_close_input(&f); }
};
struct CodecDeleter {
  void operator()(AVCodecContext* c) const noexcept { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const noexcept { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const noexcept { av_packet_free(&p); }
};
struct SwsDeleter {
  void operator()(SwsContext* s) const noexcept { sws_freeContext(s); }
};
struct DictOwner {
  AVDictionary* d = nullptr;
  ~DictOwner() { av_dict_free(&d); }
};

using OutputFormat = std::unique_ptr<AVFormatContext, FormatOutputDeleter>;
using InputFormat = std::unique_ptr<AVFormatContext, FormatInputDeleter>;
using Codec = std::unique_ptr<AVCodecContext, CodecDeleter>;
using Frame = std::unique_ptr<AVFrame, FrameDeleter>;
using Packet = std::unique_ptr<AVPacket, PacketDeleter>;
using Sws = std::unique_ptr<SwsContext, SwsDeleter>;

// Libraries never print: FFmpeg's and x264's log lines are silenced; failures come back as
// return codes and become natlab::Error.
void quiet_ffmpeg() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_level(AV_LOG_QUIET); });
}

}  // namespace

struct VideoWriter::Impl {
  std::string path;
  int width, height;
  OutputFormat format;
  Codec codec;
  AVStream* stream = nullptr;
  Frame frame;
  Packet packet;
  Sws sws;
  long frames = 0;
  bool finished = false;

  Impl(const std::string& p, int w, int h, const VideoOptions& o) : path(p), width(w), height(h) {
    o.validate();
    quiet_ffmpeg();
    if (w <= 0 || h <= 0 || w % 2 || h % 2)
      throw Error("video size must be even and positive, not " + std::to_string(w) + "x" +
                  std::to_string(h));
    AVFormatContext* f = nullptr;
    int rc = avformat_alloc_output_context2(&f, nullptr, "mp4", path.c_str());
    if (rc < 0 || !f) throw Error("cannot create " + path + ": " + av_error(rc));
    format.reset(f);
    const AVCodec* enc = avcodec_find_encoder_by_name("libx264");
    if (!enc) throw Error("cannot find the encoder 'libx264' (FFmpeg built without x264)");
    codec.reset(avcodec_alloc_context3(enc));
    if (!codec) throw Error("cannot allocate the encoder");
    codec->width = w;
    codec->height = h;
    codec->pix_fmt = AV_PIX_FMT_YUV420P;
    codec->time_base = AVRational{1, o.fps};
    codec->framerate = AVRational{o.fps, 1};
    codec->gop_size = o.fps * 2;
    codec->thread_count = o.threads;
    codec->color_range = AVCOL_RANGE_MPEG;
    codec->colorspace = AVCOL_SPC_BT709;
    codec->color_primaries = AVCOL_PRI_BT709;
    codec->color_trc = AVCOL_TRC_BT709;
    if (format->oformat->flags & AVFMT_GLOBALHEADER) codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    DictOwner opts;
    av_dict_set(&opts.d, "preset", o.preset.c_str(), 0);
    av_dict_set(&opts.d, "crf", std::to_string(o.crf).c_str(), 0);
    rc = avcodec_open2(codec.get(), enc, &opts.d);
    if (rc < 0) throw Error("cannot open encoder 'libx264': " + av_error(rc));
    stream = avformat_new_stream(format.get(), nullptr);
    if (!stream) throw Error("cannot add a video stream to " + path);
    stream->time_base = codec->time_base;
    stream->avg_frame_rate = codec->framerate;
    stream->r_frame_rate = codec->framerate;
    rc = avcodec_parameters_from_context(stream->codecpar, codec.get());
    if (rc < 0) throw Error("cannot set the stream parameters: " + av_error(rc));
    rc = avio_open(&format->pb, path.c_str(), AVIO_FLAG_WRITE);
    if (rc < 0) throw Error("cannot open " + path + " for writing: " + av_error(rc));
    DictOwner mux;
    av_dict_set(&mux.d, "movflags", "+faststart", 0);
    rc = avformat_write_header(format.get(), &mux.d);
    if (rc < 0) throw Error("cannot write the header of " + path + ": " + av_error(rc));
    frame.reset(av_frame_alloc());
    packet.reset(av_packet_alloc());
    if (!frame || !packet) throw Error("out of memory for video frames");
    frame->format = AV_PIX_FMT_YUV420P;
    frame->width = w;
    frame->height = h;
    rc = av_frame_get_buffer(frame.get(), 0);
    if (rc < 0) throw Error("cannot allocate a video frame: " + av_error(rc));
    sws.reset(sws_getContext(w, h, AV_PIX_FMT_RGBA, w, h, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr,
                             nullptr, nullptr));
    if (!sws) throw Error("cannot create the RGBA to yuv420p converter");
    // RGB full range in, BT.709 limited range out.
    sws_setColorspaceDetails(sws.get(), sws_getCoefficients(SWS_CS_DEFAULT), 1,
                             sws_getCoefficients(SWS_CS_ITU709), 0, 0, 1 << 16, 1 << 16);
  }

  ~Impl() {
    if (!finished) {
      format.reset();
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  }

  void drain(AVFrame* f) {
    int rc = avcodec_send_frame(codec.get(), f);
    if (rc < 0) throw Error("cannot encode a frame of " + path + ": " + av_error(rc));
    for (;;) {
      rc = avcodec_receive_packet(codec.get(), packet.get());
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      if (rc < 0) throw Error("cannot encode " + path + ": " + av_error(rc));
      av_packet_rescale_ts(packet.get(), codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      rc = av_interleaved_write_frame(format.get(), packet.get());
      if (rc < 0) throw Error("cannot write " + path + ": " + av_error(rc));
    }
  }

  void write(const std::uint8_t* rgba, int stride) {
    if (finished) throw Error("video " + path + " is already finished");
    int rc = av_frame_make_writable(frame.get());
    if (rc < 0) throw Error("video frame not writable: " + av_error(rc));
    const std::uint8_t* src[1] = {rgba};
    int strides[1] = {stride ? stride : width * 4};
    sws_scale(sws.get(), src, strides, 0, height, frame->data, frame->linesize);
    frame->pts = frames++;
    drain(frame.get());
  }

  void finish() {
    if (finished) return;
    drain(nullptr);
    int rc = av_write_trailer(format.get());
    if (rc < 0) throw Error("cannot finish " + path + ": " + av_error(rc));
    finished = true;
    format.reset();
  }
};

VideoWriter::VideoWriter(const std::string& path, int width, int height,
                         const VideoOptions& options)
    : impl_(std::make_unique<Impl>(path, width, height, options)) {}
VideoWriter::~VideoWriter() = default;
void VideoWriter::write_rgba(const std::uint8_t* rgba, int stride) { impl_->write(rgba, stride); }
void VideoWriter::finish() { impl_->finish(); }
long VideoWriter::frames_written() const { return impl_->frames; }

namespace {

// An opened video file and the index of its best video stream.
struct VideoInput {
  InputFormat format;
  int stream = -1;
};

VideoInput open_video(const std::string& path) {
  quiet_ffmpeg();
  AVFormatContext* raw = nullptr;
  int rc = avformat_open_input(&raw, path.c_str(), nullptr, nullptr);
  if (rc < 0) throw Error("cannot open video " + path + ": " + av_error(rc));
  VideoInput v{InputFormat(raw), -1};
  rc = avformat_find_stream_info(v.format.get(), nullptr);
  if (rc < 0) throw Error("cannot read the streams of " + path + ": " + av_error(rc));
  v.stream = av_find_best_stream(v.format.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (v.stream < 0) throw Error(path + " has no video stream");
  return v;
}

}  // namespace

VideoInfo probe_video(const std::string& path) {
  VideoInput input = open_video(path);
  auto& in = input.format;
  const int vs = input.stream;
  AVStream* s = in->streams[vs];
  VideoInfo info;
  info.container = in->iformat->name;
  info.codec = avcodec_get_name(s->codecpar->codec_id);
  const char* pf = av_get_pix_fmt_name(static_cast<AVPixelFormat>(s->codecpar->format));
  info.pixel_format = pf ? pf : "";
  info.width = s->codecpar->width;
  info.height = s->codecpar->height;
  info.fps = s->avg_frame_rate.den ? av_q2d(s->avg_frame_rate) : 0;
  if (in->duration > 0) info.duration = static_cast<double>(in->duration) / AV_TIME_BASE;
  Packet pkt(av_packet_alloc());
  while (av_read_frame(in.get(), pkt.get()) >= 0) {
    if (pkt->stream_index == vs) ++info.frames;
    av_packet_unref(pkt.get());
  }
  return info;
}

std::size_t DecodedVideo::bytes() const {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.y.size() + f.u.size() + f.v.size();
  return n;
}

std::vector<std::uint8_t> DecodedVideo::rgba(std::size_t index) const {
  const Frame& f = frames.at(index);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(width) * height * 4);
  // The player's shader, on the CPU: range expansion, then the BT.601 or BT.709 matrix.
  const double kr = bt709 ? 0.2126 : 0.299, kb = bt709 ? 0.0722 : 0.114, kg = 1 - kr - kb;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double luma = f.y[static_cast<std::size_t>(y) * width + x] / 255.0, cb = 0, cr = 0;
      if (!f.u.empty()) {
        std::size_t c = static_cast<std::size_t>(y / 2) * chroma_width + x / 2;
        cb = (f.u[c] - 128) / 255.0;
        cr = (f.v[c] - 128) / 255.0;
      }
      if (!full_range) {
        luma = (luma - 16.0 / 255) * 255.0 / 219;
        cb *= 255.0 / 224;
        cr *= 255.0 / 224;
      }
      double r = luma + 2 * (1 - kr) * cr, b = luma + 2 * (1 - kb) * cb;
      double g = (luma - kr * r - kb * b) / kg;
      std::uint8_t* px = &out[(static_cast<std::size_t>(y) * width + x) * 4];
      for (int k = 0; k < 3; ++k)
        px[k] = static_cast<std::uint8_t>(std::lround(std::clamp((k == 0   ? r
                                                                  : k == 1 ? g
                                                                           : b) *
                                                                     255,
                                                                 0.0, 255.0)));
      px[3] = 255;
    }
  return out;
}

DecodedVideo decode_video(const std::string& path, long max_frames, DecodedVideo reuse) {
  VideoInput input = open_video(path);
  auto& in = input.format;
  const int vs = input.stream;
  int rc = 0;
  AVStream* stream = in->streams[vs];
  const AVCodec* decoder = avcodec_find_decoder(stream->codecpar->codec_id);
  if (!decoder)
    throw Error(path + ": no decoder for " + avcodec_get_name(stream->codecpar->codec_id));
  Codec codec(avcodec_alloc_context3(decoder));
  if (!codec || avcodec_parameters_to_context(codec.get(), stream->codecpar) < 0)
    throw Error(path + ": cannot set up the decoder");
  // All cores but one: a player decodes the next stimulus while it draws the current screen.
  codec->thread_count =
      static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 2u, 9u)) - 1;
  rc = avcodec_open2(codec.get(), decoder, nullptr);
  if (rc < 0) throw Error(path + ": cannot open the decoder: " + av_error(rc));

  DecodedVideo out;
  out.width = codec->width;
  out.height = codec->height;
  if (out.width <= 0 || out.height <= 0) throw Error(path + ": the video has no picture size");
  out.chroma_width = (out.width + 1) / 2;
  out.chroma_height = (out.height + 1) / 2;
  out.fps = stream->avg_frame_rate.den ? av_q2d(stream->avg_frame_rate) : 0;
  Sws sws;  // only for videos that are not already 8-bit 4:2:0
  Frame frame(av_frame_alloc());
  Frame converted(av_frame_alloc());
  Packet pkt(av_packet_alloc());
  std::vector<DecodedVideo::Frame> pool = std::move(reuse.frames);
  out.frames.reserve(pool.size());
  auto copy_plane = [](const std::uint8_t* src, int stride, int w, int h,
                       std::vector<std::uint8_t>& dst) {
    dst.resize(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      std::memcpy(&dst[static_cast<std::size_t>(y) * w],
                  src + static_cast<std::ptrdiff_t>(y) * stride, static_cast<std::size_t>(w));
  };
  auto neutral = [](const std::uint8_t* src, int stride, int w, int h) {
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* row = src + static_cast<std::ptrdiff_t>(y) * stride;
      if (!std::all_of(row, row + w, [](std::uint8_t c) { return c == 128; })) return false;
    }
    return true;
  };
  auto done = [&] { return max_frames >= 0 && static_cast<long>(out.frames.size()) >= max_frames; };
  auto drain = [&] {
    while (!done() && (rc = avcodec_receive_frame(codec.get(), frame.get())) == 0) {
      if (frame->width != out.width || frame->height != out.height)
        throw Error(path + ": the picture size changes within the video");
      const AVFrame* src = frame.get();
      const auto format = static_cast<AVPixelFormat>(frame->format);
      if (out.frames.empty()) {
        out.full_range = format == AV_PIX_FMT_YUVJ420P || frame->color_range == AVCOL_RANGE_JPEG;
        out.bt709 = frame->colorspace == AVCOL_SPC_BT709;
      }
      if (format != AV_PIX_FMT_YUV420P && format != AV_PIX_FMT_YUVJ420P) {
        if (!sws) {
          sws.reset(sws_getContext(out.width, out.height, format, out.width, out.height,
                                   AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr));
          if (!sws) throw Error(path + ": cannot convert its pixel format to yuv420p");
          out.full_range = false;
          out.bt709 = false;
        }
        av_frame_unref(converted.get());
        converted->format = AV_PIX_FMT_YUV420P;
        converted->width = out.width;
        converted->height = out.height;
        if (av_frame_get_buffer(converted.get(), 0) < 0)
          throw Error(path + ": out of memory converting a frame");
        sws_scale(sws.get(), frame->data, frame->linesize, 0, frame->height, converted->data,
                  converted->linesize);
        src = converted.get();
      }
      DecodedVideo::Frame f;
      if (out.frames.size() < pool.size()) f = std::move(pool[out.frames.size()]);
      copy_plane(src->data[0], src->linesize[0], out.width, out.height, f.y);
      if (neutral(src->data[1], src->linesize[1], out.chroma_width, out.chroma_height) &&
          neutral(src->data[2], src->linesize[2], out.chroma_width, out.chroma_height)) {
        f.u.clear();  // grey: luma alone
        f.v.clear();
      } else {
        copy_plane(src->data[1], src->linesize[1], out.chroma_width, out.chroma_height, f.u);
        copy_plane(src->data[2], src->linesize[2], out.chroma_width, out.chroma_height, f.v);
      }
      out.frames.push_back(std::move(f));
      av_frame_unref(frame.get());
    }
    if (!done() && rc != AVERROR(EAGAIN) && rc != AVERROR_EOF)
      throw Error(path + ": cannot decode: " + av_error(rc));
  };
  while (!done() && av_read_frame(in.get(), pkt.get()) >= 0) {
    if (pkt->stream_index == vs) {
      rc = avcodec_send_packet(codec.get(), pkt.get());
      av_packet_unref(pkt.get());
      if (rc < 0) throw Error(path + ": corrupt video data: " + av_error(rc));
      drain();
    } else {
      av_packet_unref(pkt.get());
    }
  }
  if (!done()) {
    avcodec_send_packet(codec.get(), nullptr);
    drain();
  }
  if (out.frames.empty()) throw Error(path + ": the video has no frames");
  return out;
}

}  // namespace natlab
