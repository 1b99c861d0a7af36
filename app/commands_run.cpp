// natlab run: the study app.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "app/commands.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "experiment/stimulus_list.hpp"
#include "experiment/study_app.hpp"
#include "generator/protocol.hpp"

namespace natlab::cli {
namespace {

struct RunArgs {
  std::string protocol, stimuli, participant, data = "data-study", size = "1280x720", screenshots;
  bool windowed = false, resume = false, new_session = false, fast = false;
  int display = 0, stop_after = -1;
  std::int64_t simulate = -1;
};

void parse_size(const std::string& s, int& w, int& h) {
  if (std::sscanf(s.c_str(), "%dx%d", &w, &h) != 2 || w < 64 || h < 64 || w > 16384 || h > 16384)
    throw Error("--size must be WIDTHxHEIGHT, each 64 to 16384 (e.g. 1920x1080), not '" + s + "'");
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  auto* run = app.add_subcommand("run",
                                 "Run a naturalness study session: a full-screen window shows "
                                 "instructions, practice, the trials "
                                 "(each stimulus drawn live, played, then rated 1–5 with number "
                                 "keys or the mouse), breaks and an end screen. "
                                 "Every rating is on disk before the next trial starts; an "
                                 "interrupted session resumes where it stopped.");
  run->add_option("protocol", a->protocol,
                  "study protocol (.toml), e.g. protocols/naturalness.toml")
      ->required()
      ->check(CLI::ExistingFile);
  run->add_option("--stimuli", a->stimuli, "stimulus set folder made by `natlab stimuli build`")
      ->required();
  run->add_option("--participant", a->participant,
                  "participant label (letters and digits), e.g. 01")
      ->required();
  run->add_option("--data", a->data, "data folder (BIDS-style: DATA/sub-ID/beh/...)");
  run->add_flag("--windowed", a->windowed, "a window instead of full screen");
  run->add_option("--size", a->size, "window size with --windowed, WIDTHxHEIGHT");
  run->add_option("--display", a->display, "monitor to use (0 = primary)");
  run->add_flag("--resume", a->resume,
                "continue the participant's unfinished session without asking");
  run->add_flag("--new-session", a->new_session,
                "start a new session even if one is unfinished (nothing is overwritten)");
  run->add_option("--simulate", a->simulate,
                  "replace the participant by a scripted responder seeded with SEED");
  run->add_flag("--fast", a->fast,
                "with --simulate: no waiting, every frame drawn once as fast as possible");
  run->add_option("--stop-after", a->stop_after,
                  "with --simulate: end the session after N ratings (to try resuming)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--screenshots", a->screenshots,
                  "save the first frame of every kind of screen as PNG into this folder");
  run->callback([a] {
    if (a->fast && a->simulate < 0) throw Error("--fast needs --simulate SEED");
    if (a->resume && a->new_session) throw Error("--resume and --new-session exclude each other");
    // One run per participant at a time, taken before anything of theirs is read.
    experiment::SessionLock lock(experiment::participant_paths(a->data, a->participant));
    experiment::StudySetup setup;
    // One read and one parse of the file: the session part is the study app's, the rest the
    // stimulus set's and the renderer's.
    setup.protocol_text = output::read_text_file(a->protocol, "protocol " + a->protocol);
    const TomlFile protocol_file(setup.protocol_text, a->protocol);
    setup.protocol = experiment::parse_session_protocol(protocol_file);
    Protocol stimulus_protocol = parse_protocol(protocol_file);
    setup.protocol_path = a->protocol;
    setup.camera = stimulus_protocol.render.camera;
    setup.style = stimulus_protocol.render.style;
    setup.stimuli_dir = a->stimuli;
    // The set must be the one the protocol describes: its version, frame rate, per-category
    // counts and stimulus length are checked before anything opens.
    SetExpectations expect;
    expect.protocol_path = a->protocol;
    expect.frames = stimulus_protocol.stimuli.frames;
    expect.fps = stimulus_protocol.stimuli.fps;
    expect.counts = {{"Gen", stimulus_protocol.stimuli.gen},
                     {"Orig", stimulus_protocol.stimuli.orig},
                     {"Bln", stimulus_protocol.stimuli.bln}};
    setup.stimuli = experiment::load_stimulus_set(a->stimuli, expect);
    setup.datadir = a->data;
    setup.participant = a->participant;
    setup.display.windowed = a->windowed;
    setup.display.display = a->display;
    parse_size(a->size, setup.display.width, setup.display.height);
    setup.simulate.enabled = a->simulate >= 0;
    setup.simulate.seed = static_cast<std::uint64_t>(std::max<std::int64_t>(0, a->simulate));
    setup.simulate.fast = a->fast;
    setup.simulate.stop_after = a->stop_after;
    setup.screenshots_dir = a->screenshots;
    if (!a->screenshots.empty() && std::filesystem::exists(a->screenshots) &&
        !std::filesystem::is_directory(a->screenshots))
      throw Error("--screenshots " + a->screenshots + ": exists and is not a folder");

    // An unfinished or completed session is resumed or followed by a new one as the flags say,
    // or as answered on screen (run_study decides, once).
    setup.resume = a->resume;
    setup.new_session = a->new_session;

    // A file-size limit (ulimit -f) must surface as a write error, not kill the session.
    std::signal(SIGXFSZ, SIG_IGN);
    experiment::StudyResult r = experiment::run_study(setup);
    for (const auto& w : r.warnings) std::cerr << "natlab: warning: " << w << "\n";
    if (r.status == "not-started") {
      std::cout << "participant " << a->participant
                << ": no session started (answered N on screen)\n";
      throw CLI::RuntimeError(3);
    }
    const auto& t = r.timing;
    std::cout << "session " << r.session << " of participant " << a->participant
              << (r.resumed ? " (resumed)" : "") << ": " << r.status << ", " << r.rated_total
              << " of " << r.trials << " trials rated (" << r.rated_now << " now)\n"
              << "data: " << r.ratings_path << "\n";
    std::printf(
        "timing: %s, frame period %.2f ms, %ld stimulus frames, %ld dropped, longest interval %.1f "
        "ms, "
        "render median %.2f ms, 99th percentile %.2f ms\n",
        t.vsync ? "vsync" : "not vsync-locked (paced by the clock)", t.frame_period_ms,
        t.stimulus_flips, t.dropped, t.max_interval_ms, t.median_render_ms, t.p99_render_ms);
    if (r.status == "write-error")
      throw Error("the session stopped because data could not be written: " + r.message);
    if (!r.message.empty() && r.status != "write-error") std::cout << "note: " << r.message << "\n";
    if (r.status == "aborted") throw CLI::RuntimeError(3);
  });
}

}  // namespace natlab::cli
