#include "stimuli/render_video.hpp"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "core/error.hpp"
#include "stimuli/gl_context.hpp"

namespace natlab {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// A bounded queue of rendered frames; the free list recycles their buffers.
struct FrameQueue {
  std::mutex m;
  std::condition_variable cv;
  std::deque<Image> ready, free;
  bool done = false, cancelled = false;
  std::exception_ptr error;
};

}  // namespace

RenderJobTimes render_motion_video(const Motion& motion, const std::string& path,
                                   const CameraOptions& camera, const RenderStyle& style,
                                   const VideoOptions& video,
                                   const std::function<void(int, int)>& on_frame) {
  style.validate();
  camera.validate();
  video.validate();
  if (motion.frames <= 0) throw Error("motion for " + path + " has no frames");
  if (std::abs(motion.fps - video.fps) > 1e-6)
    throw Error("motion is at " + std::to_string(motion.fps) + " fps but the video at " +
                std::to_string(video.fps) + " fps; resample it first");
  auto start = std::chrono::steady_clock::now();
  RenderJobTimes times;
  VideoWriter writer(path, style.width, style.height, video);
  FrameQueue q;
  for (int i = 0; i < 4; ++i) q.free.emplace_back();

  std::thread renderer([&] {
    try {
      HeadlessGlContext ctx(style.width, style.height, style.samples);
      StickFigureRenderer r(HeadlessGlContext::loader());
      for (int f = 0; f < motion.frames; ++f) {
        Image img;
        {
          std::unique_lock lock(q.m);
          q.cv.wait(lock, [&] { return !q.free.empty() || q.cancelled; });
          if (q.cancelled) return;
          img = std::move(q.free.front());
          q.free.pop_front();
        }
        auto t = std::chrono::steady_clock::now();
        ctx.bind();
        r.draw(motion, f, camera, style, style.width, style.height);
        ctx.read(img);
        times.render_seconds += seconds_since(t);
        {
          std::lock_guard lock(q.m);
          q.ready.push_back(std::move(img));
        }
        q.cv.notify_all();
      }
    } catch (...) {
      std::lock_guard lock(q.m);
      q.error = std::current_exception();
    }
    {
      std::lock_guard lock(q.m);
      q.done = true;
    }
    q.cv.notify_all();
  });

  auto cancel = [&] {
    {
      std::lock_guard lock(q.m);
      q.cancelled = true;
    }
    q.cv.notify_all();
    renderer.join();
  };

  try {
    for (int f = 0; f < motion.frames; ++f) {
      Image img;
      {
        std::unique_lock lock(q.m);
        q.cv.wait(lock, [&] { return !q.ready.empty() || q.done; });
        if (q.ready.empty()) break;  // the renderer stopped early: its error is rethrown below
        img = std::move(q.ready.front());
        q.ready.pop_front();
      }
      auto t = std::chrono::steady_clock::now();
      writer.write_rgba(img.rgba.data());
      times.encode_seconds += seconds_since(t);
      {
        std::lock_guard lock(q.m);
        q.free.push_back(std::move(img));
      }
      q.cv.notify_all();
      if (on_frame) on_frame(f + 1, motion.frames);
    }
  } catch (...) {
    cancel();
    throw;
  }
  renderer.join();
  if (q.error) std::rethrow_exception(q.error);
  auto t = std::chrono::steady_clock::now();
  writer.finish();
  times.encode_seconds += seconds_since(t);
  times.wall_seconds = seconds_since(start);
  return times;
}

}  // namespace natlab
