// natlab demo: the whole pipeline on the shipped data, one natlab command after another,
// each printed as you would type it: dataset → model → stimuli → videos → simulated study → report.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <vector>

#include "app/commands.hpp"
#include "core/error.hpp"
#include "core/paths.hpp"

extern char** environ;

namespace natlab::cli {
namespace {

std::string self_path() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the natlab executable: " + ec.message());
  return p.string();
}

// Runs `natlab ARGS...` as a child process and throws when it fails.
void step(const std::string& title, const std::vector<std::string>& args,
          bool allow_early_end = false) {
  std::cout << "\n== " << title << "\n$ natlab";
  for (const auto& a : args) std::cout << " " << a;
  std::cout << std::endl;
  std::string exe = self_path();
  std::vector<char*> argv{exe.data()};
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  if (posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw Error("cannot start " + exe);
  int status = 0;
  waitpid(pid, &status, 0);
  int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0 && !(allow_early_end && code == 3))
    throw Error("demo step failed (exit " + std::to_string(code) + "): " + title);
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto out = std::make_shared<std::string>("out/demo");
  auto participants = std::make_shared<int>(3);
  auto* demo = app.add_subcommand("demo",
                                  "Run the whole pipeline on the shipped data and model: build a "
                                  "dataset from the BVH fixtures, evaluate and "
                                  "sample the default model, build the thesis's stimulus set, "
                                  "render its videos, run simulated participants "
                                  "through the study app, and analyse their ratings into a report");
  demo->add_option("--out", *out, "folder for everything the demo makes");
  demo->add_option("--participants", *participants, "simulated participants")
      ->check(CLI::Range(1, 50));
  demo->callback([out, participants] {
    namespace fs = std::filesystem;
    const std::string o = *out, home = paths::home();
    std::error_code ec;
    if (fs::exists(o, ec) && !fs::is_directory(o, ec))
      throw Error("--out " + o + ": exists and is not a folder");
    fs::create_directories(o, ec);
    if (ec) throw Error("--out " + o + ": cannot create the folder: " + ec.message());
    // The study app needs a display; without one, SDL's offscreen driver runs it headless.
    if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY"))
      setenv("SDL_VIDEODRIVER", "offscreen", 0);

    step("1. a dataset from the BVH fixtures (import, retarget, 60 fps, windows, D = 66)",
         {"dataset", "build", home + "/tests/data/bvh/bandai-namco", "--out", o + "/fixtures.npz"});
    step("2. the model: the shipped default model on the default dataset's test split",
         {"evaluate"});
    // The demo's own folders: --force, so a second demo replaces what the first one made there
    // (and only that: the files their manifests name).
    step("3. three random motions from the model",
         {"sample", "--n", "3", "--seed", "1", "--out", o + "/samples", "--force"});
    step("4. the thesis's stimulus set: 15 Gen, 15 Orig, 15 Bln",
         {"stimuli", "build", home + "/protocols/naturalness.toml", "--out", o + "/stimuli",
          "--force"});
    step("5. stick-figure videos of every stimulus (H.264, 60 fps)", {"render", o + "/stimuli"});
    step("6. a paper figure of the first sample",
         {"figure", o + "/samples/sample-000.npy", "--style", "stroboscopic", "--out",
          o + "/sample-000-strobe.png"});
    fs::remove_all(o + "/study");
    for (int p = 1; p <= *participants; ++p) {
      char id[16];
      std::snprintf(id, sizeof id, "%02d", p);
      step(std::string("7. simulated participant ") + id +
               " runs the study (135 trials, every frame drawn)",
           {"run", home + "/protocols/naturalness.toml", "--stimuli", o + "/stimuli",
            "--participant", id, "--data", o + "/study", "--windowed", "--size", "320x180",
            "--simulate", std::to_string(p), "--fast"});
    }
    step("8. the analysis: ANOVA, Tukey's HSD, repeated measures, non-parametric checks",
         {"analyze", o + "/study", "--out", o + "/report", "--levels", "Orig", "Bln", "Gen"});
    std::cout << "\ndemo done: " << o << "/report/report.md (and .html, figure.svg, figure.png)\n";
  });
}

}  // namespace natlab::cli
