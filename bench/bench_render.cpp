// Usage: bench_render [x264 preset] [MSAA samples]   (samples default: RenderStyle's, 0)
// Stick-figure rendering and H.264 encoding speed: the same 240-frame motion (test clip 0 of the
// default dataset) at 1280x720 and 1920x1080, frames per second for rendering only (draw +
// MSAA resolve if samples > 0 + read-back), x264 encoding only (colour conversion + x264 + muxing, the floor
// of the cost) and both as `natlab render` does them (pipelined on two threads).
// Compare with scripts/bench_render_matplotlib.py, the field's usual matplotlib + ffmpeg way.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/paths.hpp"
#include "motion/dataset.hpp"
#include "stimuli/gl_context.hpp"
#include "motion/motion_io.hpp"
#include "stimuli/render_video.hpp"
#include "stimuli/video.hpp"

using namespace natlab;

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int main(int argc, char** argv) {
  std::string preset = argc > 1 ? argv[1] : "medium";
  int samples = argc > 2 ? std::atoi(argv[2]) : RenderStyle{}.samples;
  Dataset ds = load_dataset(paths::default_dataset());
  int clip = ds.indices(true).front();
  Motion motion = decode_motion(ds.clip(clip), ds.window, ds.fps, RootState{});
  std::string dir = std::filesystem::temp_directory_path().string();
  std::string npy = dir + "/natlab-bench-motion.npy";
  save_motion_npy(npy, motion);
  std::printf("motion: test clip %d of %s, %d frames; written to %s for the matplotlib script\n",
              clip, paths::default_dataset().c_str(), motion.frames, npy.c_str());
  std::printf(
      "x264 preset %s, crf 18; %dx MSAA%s; Mesa llvmpipe through EGL surfaceless\n\n",
      preset.c_str(), samples,
      samples > 0 ? " on top of the shader's anti-aliasing" : " (anti-aliased in the shader)");
  std::printf("%-10s %14s %14s %14s %16s\n", "size", "render fps", "encode fps", "both fps",
              "render/encode");
  for (auto [w, h] : {std::pair{1280, 720}, std::pair{1920, 1080}}) {
    RenderStyle style;
    style.width = w, style.height = h;
    style.samples = samples;
    CameraOptions camera;
    VideoOptions video;
    video.preset = preset;
    // Render only.
    std::vector<Image> frames(static_cast<std::size_t>(motion.frames));
    double t0 = now();
    {
      HeadlessGlContext ctx(w, h, style.samples);
      StickFigureRenderer renderer(HeadlessGlContext::loader());
      for (int f = 0; f < motion.frames; ++f) {
        ctx.bind();
        renderer.draw(motion, f, camera, style, w, h);
        ctx.read(frames[static_cast<std::size_t>(f)]);
      }
    }
    double render_s = now() - t0;
    // Encode only, from the frames rendered above.
    std::string out = dir + "/natlab-bench.mp4";
    t0 = now();
    {
      VideoWriter writer(out, w, h, video);
      for (const auto& img : frames) writer.write_rgba(img.rgba.data());
      writer.finish();
    }
    double encode_s = now() - t0;
    // Both, pipelined.
    t0 = now();
    render_motion_video(motion, out, camera, style, video);
    double both_s = now() - t0;
    double n = motion.frames;
    std::printf("%4dx%-5d %14.1f %14.1f %14.1f %15.2fx\n", w, h, n / render_s, n / encode_s,
                n / both_s, encode_s / render_s);
    std::filesystem::remove(out);
  }
  return 0;
}
