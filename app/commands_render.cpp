// natlab render: videos and stills of motions, and `figure` (commands_figure.cpp). They run in
// natlab-study (OpenGL, FFmpeg, cairo), not in natlab-model: no model, so no libtorch.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "generator/protocol.hpp"
#include "motion/motion_io.hpp"
#include "stimuli/gl_context.hpp"
#include "stimuli/render_video.hpp"

namespace natlab::cli {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> motion_files(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error("not a folder: " + dir);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".npy") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error("no motion .npy files in " + dir);
  return files;
}

}  // namespace

void add_render_commands(CLI::App& app) {
  struct RenderArgs {
    std::string dir, format = "mp4", protocol, preset;
    int crf = -1, frame = -1;
    unsigned jobs = 0;
  };
  auto r = std::make_shared<RenderArgs>();
  auto* render = app.add_subcommand(
      "render",
      "Render every motion .npy in a folder as a stick-figure H.264 MP4 (yuv420p, 60 fps, one "
      "video frame per motion "
      "frame) beside it with the same name, or as a PNG still with --format png. Rendering options "
      "come from "
      "--protocol, else DIR/protocol.toml (written by `stimuli build`), else the defaults.");
  render->add_option("dir", r->dir, "folder of motion .npy files")->required();
  render->add_option("--format", r->format, "mp4 (video) or png (one still per motion)")
      ->check(CLI::IsMember({"mp4", "png"}));
  render->add_option("--protocol", r->protocol, "protocol file whose [render] table to use");
  render->add_option("--crf", r->crf, "override the protocol's x264 CRF (0..51)")
      ->check(CLI::Range(0, 51));
  render->add_option("--preset", r->preset, "override the protocol's x264 preset");
  render
      ->add_option("--frame", r->frame,
                   "with --format png: the frame to draw (default: the middle one)")
      ->check(CLI::NonNegativeNumber);
  render->add_option("--jobs,-j", r->jobs,
                     "stimuli rendered at once (default: cores / 2; each job renders and encodes "
                     "on two threads)");
  render->callback([r] {
    auto files = motion_files(r->dir);
    std::string protocol_path = r->protocol;
    if (protocol_path.empty() && fs::exists(fs::path(r->dir) / "protocol.toml"))
      protocol_path = (fs::path(r->dir) / "protocol.toml").string();
    Protocol protocol = protocol_path.empty() ? Protocol{} : load_protocol(protocol_path);
    RenderProtocol rp = protocol.render;
    if (r->crf >= 0) rp.video.crf = r->crf;
    if (!r->preset.empty()) rp.video.preset = r->preset;
    rp.video.validate();
    rp.style.validate();
    // Each video or still beside its motion: no device, fifo or folder, never the motion itself;
    // written under a temporary name and renamed, so a failed render leaves no half file.
    std::vector<fs::path> outs;
    for (const auto& file : files) {
      fs::path out = file;
      out.replace_extension(r->format == "mp4" ? ".mp4" : ".png");
      output::check_output_file(out.string(), {{"motion", file.string()}},
                                r->format == "mp4" ? "the video" : "the still");
      outs.push_back(out);
    }
    unsigned jobs = r->jobs ? r->jobs : std::max(1u, std::thread::hardware_concurrency() / 2);
    jobs = std::min<unsigned>(jobs, static_cast<unsigned>(files.size()));
    if (jobs > 1) rp.video.threads = std::max(1u, std::thread::hardware_concurrency() / jobs);
    ProgressBar bar("rendering " + r->format, static_cast<long>(files.size()));
    std::atomic<std::size_t> next{0};
    std::atomic<long> done{0};
    std::mutex m;
    std::string first_error;
    auto work = [&] {
      for (;;) {
        std::size_t i = next++;
        if (i >= files.size()) return;
        {
          std::lock_guard lock(m);
          if (!first_error.empty()) return;
        }
        try {
          Motion motion = load_motion_npy(files[i].string(), protocol.stimuli.fps);
          const fs::path& out = outs[i];
          if (r->format == "mp4") {
            output::write_atomically(out.string(), [&](const std::string& tmp) {
              render_motion_video(motion, tmp, rp.camera, rp.style, rp.video);
            });
          } else {
            int f = r->frame >= 0 ? r->frame : motion.frames / 2;
            if (f >= motion.frames)
              throw Error("--frame " + std::to_string(f) + ": the motion has " +
                          std::to_string(motion.frames) + " frames");
            output::write_atomically(out.string(), [&](const std::string& tmp) {
              write_png(tmp, render_frame(motion, f, rp.camera, rp.style));
            });
          }
          std::lock_guard lock(m);
          bar.update(++done, files[i].filename().string());
        } catch (const std::exception& e) {
          std::lock_guard lock(m);
          if (first_error.empty())  // the motion reader's errors already name the file
            first_error = std::string(e.what()).starts_with(files[i].string())
                              ? e.what()
                              : files[i].string() + ": " + e.what();
        }
      }
    };
    std::vector<std::thread> threads;
    for (unsigned k = 1; k < jobs; ++k) threads.emplace_back(work);
    work();
    for (auto& t : threads) t.join();
    if (!first_error.empty()) throw Error(first_error);
    bar.finish();
    std::cout << "wrote " << files.size() << " " << r->format << " file"
              << (files.size() == 1 ? "" : "s") << " beside the motions in " << r->dir << " ("
              << rp.style.width << "x" << rp.style.height << ")\n";
  });

  add_figure_commands(app);
}

}  // namespace natlab::cli
