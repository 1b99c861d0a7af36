#include "experiment/study_app.hpp"

#include <SDL.h>
#include <GL/glcorearb.h>
#include <fcntl.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <thread>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "experiment/overlay.hpp"
#include "experiment/rating_scale.hpp"
#include "experiment/sdl_window.hpp"
#include "experiment/session_guards.hpp"
#include "experiment/simulated_participant.hpp"
#include "experiment/stimulus_list.hpp"
#include "stimuli/gl_context.hpp"
#include "stimuli/video.hpp"

namespace natlab::experiment {
namespace {

using Clock = std::chrono::steady_clock;

std::string wall_time_now() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  std::size_t k = static_cast<std::size_t>(std::clamp(p * static_cast<double>(v.size() - 1) + 0.5,
                                                      0.0, static_cast<double>(v.size() - 1)));
  return v[k];
}

// ---- input ------------------------------------------------------------------------------

struct Input {
  enum Kind { none, key, click, quit } kind = none;
  SDL_Keycode keycode = 0;
  std::string name;
  int x = 0, y = 0;
  int digit = -1;  // 0–9 for number keys (top row or keypad)
};

int digit_of(SDL_Keycode k) {
  if (k >= SDLK_0 && k <= SDLK_9) return static_cast<int>(k - SDLK_0);
  if (k >= SDLK_KP_1 && k <= SDLK_KP_9) return static_cast<int>(k - SDLK_KP_1) + 1;
  if (k == SDLK_KP_0) return 0;
  return -1;
}

std::string key_name(SDL_Keycode k) {
  if (k >= SDLK_KP_1 && k <= SDLK_KP_9) return "KP_" + std::to_string(k - SDLK_KP_1 + 1);
  if (k == SDLK_KP_0) return "KP_0";
  std::string n = SDL_GetKeyName(k);
  return n.empty() ? "key" + std::to_string(k) : n;
}

// ---- the session ------------------------------------------------------------------------

struct SessionEnded {
  std::string status;
};

class Session {
 public:
  explicit Session(const StudySetup& s) : setup_(s) {}

  StudyResult run();

 private:
  // Presentation: draw → swap → time stamp. Returns the session-clock time of the new frame.
  double flip(const char* screen, int trial);
  double now() const;
  Input poll();
  void handle_quit_request(int trial);
  void screenshot(const std::string& kind);

  void text_page(const std::string& text, const char* screen, int trial);
  // Where a page of text goes on a width × height screen: its size and top, wrapped to the width.
  struct PageLayout {
    int px = 0;
    float top = 0, width = 0;
    bool fits = false;
  };
  PageLayout layout_page(const std::string& text, int width, int height, float top_fraction,
                         int divisor) const;
  void draw_page(const std::string& text, float top_fraction, int divisor);
  bool ask(const std::string& question);  // on screen, before a session is chosen: Y or N
  void restart_clock();
  void blank(double seconds, bool fixation, int trial);
  struct Playback {
    double onset = 0;
    int frames_shown = 0, dropped = 0, early_keys = 0;
    double max_interval_ms = 0;
  };
  // `video`: the stimulus's decoded MP4 when the protocol presents videos, else null (live).
  Playback play(const StudyStimulus& stimulus, int trial, const DecodedVideo* video);
  std::optional<DecodedVideo> load_video(const StudyStimulus& stimulus, int trial);
  // Starts decoding the stimulus's video on a second thread (present = "video"), so it is in
  // memory by its trial without a wait between trials; load_video takes it (joins).
  void prefetch_video(const StudyStimulus* stimulus);
  struct Response {
    int rating = 0;
    std::string device, key;
    double scale_onset = 0, time = 0;
  };
  Response rate(const StudyStimulus& stimulus, int trial);
  void draw_scale(const std::optional<int>& selected, bool confirm);
  void show_error(const std::string& message);

  // The steps of run(), in order.
  struct Choice {  // whether this run resumes, decided once: by the flags, else on screen
    enum Kind { fresh, resume, ask_resume, ask_another } kind = fresh;
    std::string situation;  // what the question on screen says about the participant
    std::optional<UnfinishedSession> unfinished;
  };
  void write_sidecar(const ParticipantPaths& paths) const;
  Choice decide_session(const ParticipantPaths& paths, const RatingsFile& ratings) const;
  void open_window();
  // The plan of the session to run; nullopt when the participant declined on screen.
  std::optional<SessionPlan> plan_session(Choice choice, const ParticipantPaths& paths,
                                          const RatingsFile& ratings, std::string& answer);
  nlohmann::json start_record(const ParticipantPaths& paths, const SessionPlan& plan,
                              const RatingsFile& ratings, const std::string& answer);
  void run_practice(const SessionPlan& plan);
  // One trial: fixation, stimulus, rating, the row on disk. False when the row could not be saved.
  bool run_trial(const PlannedTrial& pt, const SessionPlan& plan, RatingsFile& ratings,
                 StudyResult& result);
  void mark_complete(nlohmann::json& record, const ParticipantPaths& paths, const SessionPlan& plan,
                     const StudyResult& result);
  void finish_record(nlohmann::json& record, const ParticipantPaths& paths, const SessionPlan& plan,
                     const RatingsFile& ratings, DiskReserve& reserve, StudyResult& result);
  // The stimuli in the order they will be shown; each one's video is decoded while the one
  // before is rated (the first during the instructions).
  void prefetch_in_order(const SessionPlan& plan);
  void prefetch_next();

  const StudySetup& setup_;
  std::unique_ptr<Window> window_;
  void (*finish_)() = nullptr;  // glFinish
  std::unique_ptr<StickFigureRenderer> renderer_;
  std::unique_ptr<Overlay> overlay_;
  std::unique_ptr<EventLog> events_;
  std::unique_ptr<SimulatedParticipant> participant_;
  RenderStyle style_;
  Rgba text_colour_;
  Clock::time_point start_;
  double period_ = 1.0 / 60;
  long flips_ = 0;
  double last_flip_ = 0;
  double next_deadline_ = 0;
  Clock::time_point frame_start_;
  std::vector<double> render_ms_;
  TimingSummary timing_;
  std::set<std::string> screenshots_taken_;
  bool in_stimulus_ = false;
  Playback* playback_ = nullptr;
  int current_trial_ = 0;  // for the event log
  int early_keys_ = 0;     // number keys since the trial started, before its scale appeared
  std::string page_key_;   // the page page_ was laid out for
  PageLayout page_;
  std::string prefetch_id_;  // whose video prefetch_ decodes
  std::future<DecodedVideo> prefetch_;
  DecodedVideo spare_;  // the last video shown, its memory reused by the next decode
  std::map<std::string, const StudyStimulus*> by_id_;
  std::vector<StimulusEntry> entries_;
  std::vector<const StudyStimulus*> order_;  // what prefetch_next decodes, in turn
  std::size_t shown_ = 0;
};

double Session::now() const {
  if (setup_.simulate.fast) return static_cast<double>(flips_) * period_;
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

double Session::flip(const char* screen, int trial) {
  if (screenshots_taken_.insert(screen).second && !setup_.screenshots_dir.empty())
    screenshot(screen);
  SDL_GL_SwapWindow(window_->window);
  // Wait for the swap to complete, so the time stamp is when the frame is on screen
  // (and render times include the GPU's work), as Psychtoolbox does.
  finish_();
  // Draw + swap + finish, before any pacing sleep.
  double render = std::chrono::duration<double, std::milli>(Clock::now() - frame_start_).count();
  double t;
  if (setup_.simulate.fast) {
    ++flips_;
    t = now();
  } else {
    if (!timing_.vsync) {
      // No vsync: hold each frame until its refresh time on a high-resolution clock.
      next_deadline_ = std::max(next_deadline_ + period_, now());
      double wait = next_deadline_ - now();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    }
    ++flips_;
    t = now();
  }
  double interval_ms = (t - last_flip_) * 1000.0;
  if (in_stimulus_ && playback_) {
    render_ms_.push_back(render);
    if (playback_->frames_shown > 0) {
      playback_->max_interval_ms = std::max(playback_->max_interval_ms, interval_ms);
      if (interval_ms > 1.5 * period_ * 1000.0) ++playback_->dropped;
    }
  }
  char detail[96];
  std::snprintf(detail, sizeof detail, "screen=%s interval_ms=%.3f render_ms=%.3f", screen,
                interval_ms, render);
  if (events_) events_->write(t, "flip", trial, detail);
  last_flip_ = t;
  frame_start_ = Clock::now();
  return t;
}

void Session::screenshot(const std::string& kind) {
  std::error_code ec;
  std::filesystem::create_directories(setup_.screenshots_dir, ec);
  if (ec)
    throw Error("--screenshots " + setup_.screenshots_dir +
                ": cannot create the folder: " + ec.message());
  write_png(setup_.screenshots_dir + "/" + kind + ".png",
            overlay_->read_screen(window_->width, window_->height));
}

Input Session::poll() {
  if (stop_signal) {
    if (events_) events_->write(now(), "signal", current_trial_, signal_name(stop_signal));
    throw SessionEnded{"aborted"};
  }
  if (participant_) participant_->pump(now());
  SDL_Event e;
  while (SDL_PollEvent(&e)) {
    Input in;
    if (e.type == SDL_QUIT) {
      in.kind = Input::quit;
    } else if (e.type == SDL_KEYDOWN && !e.key.repeat) {
      in.kind = Input::key;
      in.keycode = e.key.keysym.sym;
      in.name = key_name(in.keycode);
      in.digit = digit_of(in.keycode);
      if (in.keycode == SDLK_ESCAPE) in.kind = Input::quit;
    } else if (e.type == SDL_MOUSEBUTTONDOWN && e.button.button == SDL_BUTTON_LEFT) {
      in.kind = Input::click;
      // Window coordinates → drawable pixels (they differ on high-DPI screens).
      int ww = 1, wh = 1;
      SDL_GetWindowSize(window_->window, &ww, &wh);
      in.x = e.button.x * window_->width / std::max(1, ww);
      in.y = e.button.y * window_->height / std::max(1, wh);
      in.name = "click";
    } else {
      continue;
    }
    if (events_)
      events_->write(
          now(),
          in.kind == Input::click  ? "mouse"
          : in.kind == Input::quit ? "quit"
                                   : "key",
          current_trial_,
          in.kind == Input::click ? std::to_string(in.x) + "," + std::to_string(in.y) : in.name);
    return in;
  }
  return {};
}

// Escape or closing the window: ask, and end the session if the answer is yes.
void Session::handle_quit_request(int trial) {
  events_->write(now(), "screen", trial, "confirm-quit");
  if (participant_) participant_->on_confirm_escape(now());
  bool was_stimulus = in_stimulus_;
  in_stimulus_ = false;
  while (true) {
    overlay_->begin(window_->width, window_->height);
    overlay_->clear(style_.background);
    draw_page(
        "End the session now?\nEvery rating so far is saved.\n\nY = end the session        N = "
        "continue",
        0.35f, 26);
    flip("confirm-quit", trial);
    Input in = poll();
    if (in.kind == Input::key && in.keycode == SDLK_y) throw SessionEnded{"aborted"};
    if (in.kind == Input::key && (in.keycode == SDLK_n || in.keycode == SDLK_SPACE)) break;
  }
  in_stimulus_ = was_stimulus;
}

// A page's text is wrapped to the screen's width less its margins. It starts at `top_fraction`
// of the height at 1/`divisor` of the height if it fits below; else it is centred between the top
// and bottom margins, at a smaller size where needed (down to half, not below 12 px). `fits`
// false: not even then (instruction pages are checked before the window opens).
Session::PageLayout Session::layout_page(const std::string& text, int width, int height,
                                         float top_fraction, int divisor) const {
  const float h = static_cast<float>(height);
  PageLayout l;
  l.width = static_cast<float>(width) - 2 * text_margin(width);
  const float margin = std::max(2.0f, std::ceil(0.05f * h));
  const int preferred = std::max(1, height / divisor);
  const int smallest = std::min(preferred, std::max(12, preferred / 2));
  auto fit = [&](int from, int to, float room) {
    return overlay_ ? overlay_->fit(text, from, to, l.width, room)
                    : fit_text(default_font_path(), text, from, to, l.width, room);
  };
  if (fit(preferred, preferred, h * (1 - top_fraction) - margin).fits) {
    l.px = preferred;
    l.top = std::floor(h * top_fraction);
    l.fits = true;
    return l;
  }
  Overlay::Fit f = fit(preferred, smallest, h - 2 * margin);
  l.px = f.pixel_size;
  l.fits = f.fits;
  l.top = f.fits ? std::max(margin, std::floor((h - f.height) / 2)) : margin;
  return l;
}

void Session::draw_page(const std::string& text, float top_fraction, int divisor) {
  // Laid out once per page, not per frame.
  std::string key = std::to_string(window_->width) + "x" + std::to_string(window_->height) + "/" +
                    std::to_string(top_fraction) + "/" + std::to_string(divisor) + "/" + text;
  if (key != page_key_) {
    page_ = layout_page(text, window_->width, window_->height, top_fraction, divisor);
    page_key_ = std::move(key);
  }
  overlay_->text(text, static_cast<float>(window_->width) / 2, page_.top, page_.px, text_colour_,
                 page_.width);
}

void Session::text_page(const std::string& text, const char* screen, int trial) {
  events_->write(now(), "screen", trial, screen);
  if (participant_) participant_->on_text_page(now());
  while (true) {
    overlay_->begin(window_->width, window_->height);
    overlay_->clear(style_.background);
    draw_page(text, 0.25f, 28);
    flip(screen, trial);
    Input in = poll();
    if (in.kind == Input::quit) handle_quit_request(trial);
    if (in.kind == Input::key &&
        (in.keycode == SDLK_SPACE || in.keycode == SDLK_RETURN || in.keycode == SDLK_KP_ENTER))
      return;
  }
}

bool Session::ask(const std::string& question) {
  while (true) {
    overlay_->begin(window_->width, window_->height);
    overlay_->clear(style_.background);
    draw_page(question + "\n\nY = yes        N = no", 0.3f, 28);
    flip("question", 0);
    Input in = poll();
    if (in.kind == Input::quit || (in.kind == Input::key && in.keycode == SDLK_n)) return false;
    if (in.kind == Input::key && in.keycode == SDLK_y) return true;
  }
}

void Session::restart_clock() {
  start_ = Clock::now();
  frame_start_ = start_;
  flips_ = 0;
  last_flip_ = 0;
  next_deadline_ = 0;
}

void Session::blank(double seconds, bool fixation, int trial) {
  if (seconds <= 0) return;
  double end = now() + seconds;
  const char* screen = fixation ? "fixation" : "blank";
  while (now() < end) {
    overlay_->begin(window_->width, window_->height);
    overlay_->clear(style_.background);
    if (fixation) {
      float s = static_cast<float>(window_->height) / 24, t = std::max(2.0f, s / 8);
      float cx = static_cast<float>(window_->width) / 2,
            cy = static_cast<float>(window_->height) / 2;
      overlay_->rect(cx - s / 2, cy - t / 2, s, t, text_colour_);
      overlay_->rect(cx - t / 2, cy - s / 2, t, s, text_colour_);
    }
    flip(screen, trial);
    Input in = poll();
    if (in.kind == Input::quit) handle_quit_request(trial);
    if (in.kind == Input::key && in.digit >= 0)
      ++early_keys_;  // before the scale: ignored, counted
  }
}

void Session::prefetch_video(const StudyStimulus* stimulus) {
  if (!stimulus || setup_.protocol.present != "video") return;
  if (prefetch_.valid() && prefetch_id_ == stimulus->id) return;
  if (prefetch_.valid()) prefetch_.wait();  // another one: let it finish, then drop it
  prefetch_id_ = stimulus->id;
  // Into the memory of the video shown last (spare_), so no fresh pages are touched.
  prefetch_ =
      std::async(std::launch::async, [path = stimulus->video, reuse = std::move(spare_)]() mutable {
        return decode_video(path, -1, std::move(reuse));
      });
  spare_ = {};
}

std::optional<DecodedVideo> Session::load_video(const StudyStimulus& stimulus, int trial) {
  if (setup_.protocol.present != "video") return std::nullopt;
  prefetch_video(&stimulus);  // started during the previous rating, unless something came between
  // Not decoded yet: the blank (or fixation) screen stays up, and input is read, until it is.
  const double since = now();
  bool waited = false;
  while (prefetch_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
    blank(period_, setup_.protocol.fixation_ms > 0, trial);
    waited = true;
  }
  if (waited)
    events_->write(
        now(), "video", trial,
        "waited " + std::to_string(std::lround((now() - since) * 1000)) + " ms for " + stimulus.id);
  prefetch_id_.clear();
  DecodedVideo v = prefetch_.get();  // all of it, before the stimulus starts
  if (v.fps <= 0) v.fps = stimulus.motion.fps;
  return v;
}

Session::Playback Session::play(const StudyStimulus& stimulus, int trial,
                                const DecodedVideo* video) {
  Playback p;
  playback_ = &p;
  in_stimulus_ = true;
  const Motion& m = stimulus.motion;
  const int frames = video ? static_cast<int>(video->frames.size()) : m.frames;
  const double fps = video ? video->fps : m.fps;
  double duration = frames / fps;
  events_->write(now(), "screen", trial, "stimulus " + stimulus.id);
  for (int play = 0; play < setup_.protocol.plays_per_trial; ++play) {
    double onset = -1;
    if (participant_) participant_->on_stimulus(now(), duration);
    int frame = 0;
    while (true) {
      if (video) {
        // Letterboxed to the window, as a video player would.
        float sx = static_cast<float>(window_->width) / static_cast<float>(video->width);
        float sy = static_cast<float>(window_->height) / static_cast<float>(video->height);
        float s = std::min(sx, sy), w = video->width * s, h = video->height * s;
        overlay_->begin(window_->width, window_->height);
        overlay_->clear(style_.background);
        overlay_->video_frame(*video, static_cast<std::size_t>(frame),
                              (static_cast<float>(window_->width) - w) / 2,
                              (static_cast<float>(window_->height) - h) / 2, w, h);
      } else {
        renderer_->draw(m, frame, setup_.camera, style_, window_->width, window_->height);
      }
      double t = flip("stimulus", trial);
      ++p.frames_shown;
      if (onset < 0) {
        onset = t;  // this frame's swap is the stimulus onset of this play
        if (play == 0) p.onset = t;
      }
      Input in = poll();
      if (in.kind == Input::quit) handle_quit_request(trial);
      if (in.kind == Input::key && in.digit >= 0) ++early_keys_;
      // Which motion frame the next refresh shows: the one nearest its presentation time.
      // (60 Hz shows each frame once, 120 Hz twice, other rates the nearest frame.)
      frame = static_cast<int>(std::lround((t + period_ - onset) * fps));
      if (frame >= frames) break;
    }
  }
  in_stimulus_ = false;
  playback_ = nullptr;
  p.early_keys = early_keys_;
  return p;
}

void Session::draw_scale(const std::optional<int>& selected, bool confirm) {
  const RatingScale& sc = setup_.protocol.scale;
  float w = static_cast<float>(window_->width), h = static_cast<float>(window_->height);
  ScaleLayout l = scale_layout(window_->width, window_->height, sc.points);
  overlay_->begin(window_->width, window_->height);
  overlay_->clear(style_.background);
  overlay_->text(sc.question, w / 2, h * 0.22f, static_cast<int>(h / 24), text_colour_);
  float line = std::max(2.0f, l.box / 24);
  Rgb bg = style_.background;
  for (int k = 1; k <= sc.points; ++k) {
    float x = l.box_x(k);
    bool on = selected && *selected == k;
    if (on)
      overlay_->rect(x, l.top, l.box, l.box, text_colour_);
    else
      overlay_->outline(x, l.top, l.box, l.box, line, text_colour_);
    overlay_->text(std::to_string(k), x + l.box / 2, l.top + l.box * 0.2f,
                   static_cast<int>(l.box * 0.5f), on ? Rgba{bg.r, bg.g, bg.b, 1} : text_colour_);
  }
  int label_px = static_cast<int>(h / 36);
  overlay_->text(sc.low_label, l.box_x(1) + l.box / 2, l.top + l.box * 1.25f, label_px,
                 text_colour_);
  overlay_->text(sc.high_label, l.box_x(sc.points) + l.box / 2, l.top + l.box * 1.25f, label_px,
                 text_colour_);
  Rgba dim{text_colour_.r, text_colour_.g, text_colour_.b, 0.6f};
  std::string hint = confirm && selected ? "Press Enter to confirm, or choose again"
                                         : "Press a number key (1–" + std::to_string(sc.points) +
                                               ") or click a box";
  overlay_->text(hint, w / 2, h * 0.78f, static_cast<int>(h / 40), dim);
}

Session::Response Session::rate(const StudyStimulus& stimulus, int trial) {
  const RatingScale& sc = setup_.protocol.scale;
  ScaleLayout layout = scale_layout(window_->width, window_->height, sc.points);
  bool confirm = setup_.protocol.confirm_response;
  std::optional<int> selected;
  Response r;
  events_->write(now(), "screen", trial, "rating");
  draw_scale(selected, confirm);
  r.scale_onset = flip("rating", trial);
  if (participant_) participant_->on_scale(r.scale_onset, stimulus.category, layout, confirm);
  while (true) {
    Input in = poll();
    if (in.kind == Input::quit) handle_quit_request(trial);
    int choice = 0;
    if (in.kind == Input::key && in.digit >= 1 && in.digit <= sc.points) choice = in.digit;
    if (in.kind == Input::click) choice = layout.hit(in.x, in.y);
    if (choice > 0) {
      r.rating = choice;
      r.device = in.kind == Input::click ? "mouse" : "key";
      r.key = in.name;
      r.time = now();
      if (!confirm) return r;
      if (selected && *selected == choice && in.kind == Input::click)
        return r;  // second click confirms
      selected = choice;
    }
    if (confirm && selected && in.kind == Input::key &&
        (in.keycode == SDLK_RETURN || in.keycode == SDLK_KP_ENTER)) {
      r.time = now();
      return r;
    }
    draw_scale(selected, confirm);
    flip("rating", trial);
  }
}

void Session::show_error(const std::string& message) {
  if (participant_) participant_->on_text_page(now());
  text_page("The session has stopped: natlab could not save the data.\n\n" + message +
                "\n\nEvery rating before this trial is saved.\nPlease call the experimenter. "
                "(SPACE closes this window.)",
            "error", 0);
}

void Session::write_sidecar(const ParticipantPaths& paths) const {
  if (std::filesystem::exists(paths.sidecar)) return;
  nlohmann::json sidecar;
  for (const auto& [name, desc] : rating_columns()) sidecar[name] = {{"Description", desc}};
  sidecar["rating"]["Levels"] = nlohmann::json::object();
  const RatingScale& scale = setup_.protocol.scale;
  for (int k = 1; k <= scale.points; ++k)
    sidecar["rating"]["Levels"][std::to_string(k)] = k == 1              ? scale.low_label
                                                     : k == scale.points ? scale.high_label
                                                                         : std::to_string(k);
  sidecar["response_time_ms"]["Units"] = "ms";
  write_json_atomically(paths.sidecar, sidecar);
}

Session::Choice Session::decide_session(const ParticipantPaths& paths,
                                        const RatingsFile& ratings) const {
  Choice c;
  c.unfinished = find_unfinished_session(paths, ratings);
  const std::vector<int> completed = completed_sessions(paths, ratings);
  const bool interactive =
      !setup_.simulate.enabled;  // a simulated run cannot answer: refused instead
  const std::string who = "participant " + setup_.participant;
  if (setup_.resume) {
    if (!c.unfinished) throw Error(who + " has no unfinished session to resume");
    c.kind = Choice::resume;
  } else if (c.unfinished && !setup_.new_session) {
    c.situation = who + " has an unfinished session " + std::to_string(c.unfinished->session) +
                  " (" + std::to_string(c.unfinished->rated) + " of " +
                  std::to_string(c.unfinished->total) + " trials rated)";
    if (!interactive)
      throw Error(c.situation +
                  ": run again with --resume to continue it, or --new-session to start another");
    c.kind = Choice::ask_resume;
  } else if (!c.unfinished && !completed.empty() && !setup_.new_session) {
    c.situation = who + " has already completed session " + std::to_string(completed.back());
    if (!interactive)
      throw Error(c.situation + ": run with --new-session to start session " +
                  std::to_string(next_session_number(paths, ratings)) +
                  ", or use another participant label");
    c.kind = Choice::ask_another;
  }
  if (c.kind == Choice::resume || c.kind == Choice::ask_resume) {
    // A resumed session runs as it started: with another protocol it would change mid-session
    // while its JSON kept the old text.
    const std::string file = paths.session_json(c.unfinished->session);
    const nlohmann::json old = read_json(file);
    const std::string stored =
        old.is_object() && old.contains("protocol") && old["protocol"].is_string()
            ? old["protocol"].get<std::string>()
            : "";
    const std::string diff = protocol_difference(stored, setup_.protocol_text);
    if (!diff.empty())
      throw Error("cannot resume session " + std::to_string(c.unfinished->session) + " of " + who +
                  ": " + setup_.protocol_path + " differs from the protocol it started with:" +
                  diff + "\nresume with the protocol it started with (its text is in " + file +
                  "), or start another session with --new-session");
  }
  return c;
}

void Session::open_window() {
  // A driver that shows no window (SDL's offscreen or dummy driver): nobody could see the
  // session or answer it, and it would wait for keys forever.
  const char* driver = SDL_GetCurrentVideoDriver();
  if (!setup_.simulate.enabled && driver &&
      (std::strcmp(driver, "offscreen") == 0 || std::strcmp(driver, "dummy") == 0))
    throw Error(std::string("the SDL video driver '") + driver +
                "' shows no window: no participant could see the session or answer it; run natlab "
                "run on a display "
                "(without SDL_VIDEODRIVER=" +
                driver + "), or use --simulate SEED for an unattended session");
  // Every instruction page fits the screen it will be shown on (wrapped, smaller if need be).
  auto check_pages = [&](int width, int height) {
    for (std::size_t i = 0; i < setup_.protocol.instructions.size(); ++i) {
      const std::string& page = setup_.protocol.instructions[i];
      PageLayout l = layout_page(page, width, height, 0.25f, 28);
      if (!l.fits)
        throw Error(setup_.protocol_path + ": instruction page " + std::to_string(i + 1) + " (" +
                    std::to_string(page.size()) + " characters) does not fit on a " +
                    std::to_string(width) + "x" + std::to_string(height) + " screen even at " +
                    std::to_string(l.px) +
                    " px: shorten it or split it into more pages ([session] instructions)");
    }
  };
  {
    int width = setup_.display.width, height = setup_.display.height;
    SDL_DisplayMode desktop;
    int displays = SDL_GetNumVideoDisplays();
    if (!setup_.display.windowed &&
        SDL_GetDesktopDisplayMode(std::clamp(setup_.display.display, 0, std::max(0, displays - 1)),
                                  &desktop) == 0) {
      width = desktop.w;
      height = desktop.h;
    }
    check_pages(width, height);
  }
  window_ = std::make_unique<Window>(setup_.display, setup_.style.samples);
  finish_ = reinterpret_cast<void (*)()>(gl_loader("glFinish"));
  if (!finish_) throw Error("OpenGL entry point glFinish is missing");
  renderer_ = std::make_unique<StickFigureRenderer>(gl_loader);
  overlay_ = std::make_unique<Overlay>(gl_loader, default_font_path());
  check_pages(window_->width,
              window_->height);  // the screen it got (full screen: the desktop's, as a rule)
  // On screen the figure is the video's image scaled to the window's height.
  style_ = setup_.style;
  double scale = static_cast<double>(window_->height) / setup_.style.height;
  style_.bone_width_px *= scale;
  style_.head_diameter_px *= scale;
  style_.floor_width_px *= scale;
  text_colour_ = {style_.figure.r, style_.figure.g, style_.figure.b, 1};
  timing_.vsync = window_->vsync && !setup_.simulate.fast;
  timing_.refresh_hz = window_->refresh_hz;
  period_ = timing_.vsync ? 1.0 / window_->refresh_hz : 1.0 / 60.0;
  timing_.frame_period_ms = period_ * 1000;
  if (setup_.simulate.enabled)
    participant_ = std::make_unique<SimulatedParticipant>(setup_.simulate);
}

std::optional<SessionPlan> Session::plan_session(Choice choice, const ParticipantPaths& paths,
                                                 const RatingsFile& ratings, std::string& answer) {
  try {
    restart_clock();
    if (choice.kind == Choice::ask_resume) {
      const bool resume =
          ask(choice.situation +
              ".\n\nResume it?\n(N starts a new session; the unfinished one stays as it is.)");
      choice.kind = resume ? Choice::resume : Choice::fresh;
      answer = resume ? "resume" : "new session";
    } else if (choice.kind == Choice::ask_another) {
      if (!ask(choice.situation + ".\n\nStart session " +
               std::to_string(next_session_number(paths, ratings)) + "?"))
        return std::nullopt;
      answer = "another session";
    }
  } catch (const SessionEnded&) {
    return std::nullopt;
  }
  if (choice.kind == Choice::resume)
    return plan_resumed_session(paths, ratings, choice.unfinished->session, entries_);
  return plan_new_session(setup_.protocol, entries_, setup_.participant,
                          next_session_number(paths, ratings));
}

nlohmann::json Session::start_record(const ParticipantPaths& paths, const SessionPlan& plan,
                                     const RatingsFile& ratings, const std::string& answer) {
  events_ = std::make_unique<EventLog>(paths.events(plan.session));
  nlohmann::json record = {
      {"format", "natlab-session"},
      {"version", 1},
      {"participant", setup_.participant},
      {"session", plan.session},
      {"status", "running"},
      {"natlab_version", build_info::version},
      {"started", wall_time_now()},
      {"protocol_path", setup_.protocol_path},
      {"protocol", setup_.protocol_text},
      {"stimuli_dir", setup_.stimuli_dir},
      {"stimuli", nlohmann::json::array()},
      {"schedule", schedule_json(plan)},
      {"display",
       {{"width", window_->width},
        {"height", window_->height},
        {"refresh_hz", window_->refresh_hz},
        {"vsync", timing_.vsync},
        {"paced_by", timing_.vsync          ? "vsync"
                     : setup_.simulate.fast ? "none (--fast)"
                                            : "clock"},
        {"video_driver", SDL_GetCurrentVideoDriver() ? SDL_GetCurrentVideoDriver() : ""}}},
      {"simulated", setup_.simulate.enabled},
      {"resumes", nlohmann::json::array()}};
  for (const auto& s : setup_.stimuli)
    record["stimuli"].push_back({{"id", s.id}, {"category", s.category}});
  if (plan.resumed) {
    nlohmann::json old = read_json(paths.session_json(plan.session));
    record["started"] = old.value("started", "");
    record["resumes"] = old.value("resumes", nlohmann::json::array());
    record["resumes"].push_back({{"at", wall_time_now()}, {"completed", plan.completed}});
    record["protocol"] = old.value("protocol", setup_.protocol_text);
  }
  write_json_atomically(paths.session_json(plan.session), record);
  events_->write(0, "session", 0,
                 plan.resumed ? "resumed with " + std::to_string(plan.completed) + " trials rated"
                              : "started");
  if (!answer.empty()) events_->write(0, "question", 0, "answered: " + answer);
  if (ratings.repaired_torn_line())
    events_->write(0, "repair", 0, "cut an unfinished last row off the ratings table");
  if (events_->repaired_torn_line())
    events_->write(0, "repair", 0, "cut an unfinished last line off this event log");
  for (const auto& bad : ratings.bad_rows()) events_->write(0, "repair", 0, bad);
  return record;
}

void Session::prefetch_in_order(const SessionPlan& plan) {
  if (!plan.resumed)
    for (const auto& p : plan.practice) order_.push_back(by_id_.at(p.stimulus_id));
  for (const PlannedTrial& pt : plan.trials)
    if (!plan.rated.count(pt.trial.number)) order_.push_back(by_id_.at(pt.stimulus_id));
  shown_ = 0;
  if (!order_.empty()) prefetch_video(order_.front());
}

void Session::prefetch_next() {
  ++shown_;
  prefetch_video(shown_ < order_.size() ? order_[shown_] : nullptr);
}

void Session::run_practice(const SessionPlan& plan) {
  for (const auto& page : setup_.protocol.instructions) text_page(page, "instructions", 0);
  for (const auto& p : plan.practice) {
    current_trial_ = 0;
    early_keys_ = 0;
    blank(setup_.protocol.inter_trial_interval_ms / 1000.0, false, 0);
    blank(setup_.protocol.fixation_ms / 1000.0, true, 0);
    const StudyStimulus& s = *by_id_.at(p.stimulus_id);
    auto video = load_video(s, 0);
    play(s, 0, video ? &*video : nullptr);
    if (video) spare_ = std::move(*video);
    video.reset();
    prefetch_next();  // during the rating
    Response r = rate(s, 0);
    events_->write(now(), "practice-rating", 0, s.id + " " + std::to_string(r.rating));
  }
  if (!plan.practice.empty())
    text_page("The practice is over; the study begins now.\n\nPress SPACE to start.",
              "instructions", 0);
  events_->flush();
}

bool Session::run_trial(const PlannedTrial& pt, const SessionPlan& plan, RatingsFile& ratings,
                        StudyResult& result) {
  const int number = pt.trial.number;
  const StudyStimulus& s = *by_id_.at(pt.stimulus_id);
  current_trial_ = number;
  early_keys_ = 0;
  blank(setup_.protocol.inter_trial_interval_ms / 1000.0, false, number);
  blank(setup_.protocol.fixation_ms / 1000.0, true, number);
  auto video = load_video(s, number);  // decoded during the last rating: no wait
  Playback pb = play(s, number, video ? &*video : nullptr);
  if (video) spare_ = std::move(*video);
  video.reset();
  prefetch_next();  // the next trial's video, during this rating
  Response r = rate(s, number);
  RatingRow row;
  row.participant = setup_.participant;
  row.session = plan.session;
  row.trial = number;
  row.block = pt.trial.block;
  row.stimulus = s.id;
  row.category = s.category;
  row.repetition = pt.trial.repetition;
  row.rating = r.rating;
  row.response_time_ms = (r.time - r.scale_onset) * 1000.0;
  row.response_device = r.device;
  row.response_key = r.key;
  row.early_keys = pb.early_keys;
  row.stimulus_onset_s = pb.onset;
  row.scale_onset_s = r.scale_onset;
  row.response_s = r.time;
  row.wall_time = wall_time_now();
  row.frames_shown = pb.frames_shown;
  row.frames_dropped = pb.dropped;
  row.max_frame_interval_ms = pb.max_interval_ms;
  row.vsync = timing_.vsync;
  try {
    ratings.append(row);  // on disk (fsync) before the next trial starts
    ++result.rated_now;
    events_->write(now(), "rating", number, s.id + " " + std::to_string(r.rating));
    events_->flush();
  } catch (const Error& e) {
    result.status = "write-error";
    result.message = e.what();
    show_error(e.what());
    return false;
  }
  timing_.dropped += pb.dropped;
  timing_.max_interval_ms = std::max(timing_.max_interval_ms, pb.max_interval_ms);
  return true;
}

// Every trial is rated: the session is complete now, whatever happens on the end screen.
void Session::mark_complete(nlohmann::json& record, const ParticipantPaths& paths,
                            const SessionPlan& plan, const StudyResult& result) {
  record["status"] = "complete";
  record["rated"] = plan.completed + result.rated_now;
  record["ended"] = wall_time_now();
  try {
    write_json_atomically(paths.session_json(plan.session), record);
  } catch (const Error&) {
    // The ratings table says the same: a session with every trial rated counts as complete.
  }
}

void Session::finish_record(nlohmann::json& record, const ParticipantPaths& paths,
                            const SessionPlan& plan, const RatingsFile& ratings,
                            DiskReserve& reserve, StudyResult& result) {
  timing_.stimulus_flips = static_cast<long>(render_ms_.size());
  timing_.median_render_ms = percentile(render_ms_, 0.5);
  timing_.p99_render_ms = percentile(render_ms_, 0.99);
  result.timing = timing_;
  result.rated_total = ratings.rows_for_session(plan.session);
  if (result.rated_total >= result.trials)
    result.status = "complete";  // every trial rated, whatever came after
  else if (result.status == "complete")
    result.status = "aborted";

  record["status"] = result.status;
  record["ended"] = wall_time_now();
  record["timing"] = {{"vsync", timing_.vsync},
                      {"frame_period_ms", timing_.frame_period_ms},
                      {"stimulus_flips", timing_.stimulus_flips},
                      {"dropped", timing_.dropped},
                      {"max_interval_ms", timing_.max_interval_ms},
                      {"median_render_ms", timing_.median_render_ms},
                      {"p99_render_ms", timing_.p99_render_ms}};
  record["rated"] = result.rated_total;
  // The event log first: if it cannot be written the JSON, written last, says so.
  try {
    events_->write(now(), "session", 0, result.status);
    events_->flush();
  } catch (const Error& e) {
    if (result.status != "write-error" && result.status != "complete") {
      result.status = "write-error";
      result.message = e.what();
    }
  }
  record["status"] = result.status;
  if (!result.message.empty()) record["message"] = result.message;
  if (result.status == "write-error") reserve.release();  // room for the JSON that says so
  try {
    write_json_atomically(paths.session_json(plan.session), record);
  } catch (const Error& e) {
    if (result.status != "write-error") {
      result.status = "write-error";
      result.message = e.what();
    }
  }
}

// The session, as PsychoPy's ExperimentHandler runs its TrialHandler: check and decide, open
// the window, plan, then instructions and practice, the trials (each row on disk before the
// next trial), and the record of how it ended.
StudyResult Session::run() {
  StudyResult result;
  const ParticipantPaths paths = participant_paths(setup_.datadir, setup_.participant);
  result.ratings_path = paths.ratings;
  RatingsFile ratings(paths.ratings);  // opened once; a study that cannot save must not start
  write_sidecar(paths);
  for (const auto& s : setup_.stimuli) {
    entries_.push_back({s.id, s.category});
    by_id_[s.id] = &s;
  }
  result.warnings = ratings.bad_rows();
  const Choice choice = decide_session(paths, ratings);
  // A resume the flags asked for is planned now, so a table it cannot continue stops it before
  // the window opens.
  std::optional<SessionPlan> planned;
  if (choice.kind == Choice::resume)
    planned = plan_resumed_session(paths, ratings, choice.unfinished->session, entries_);
  // Every video opens, has its motion's frames and rate, and decodes (a corrupt file is found
  // now, not when its trial comes).
  if (setup_.protocol.present == "video") check_stimulus_videos(setup_.stimuli);

  DiskReserve reserve(paths.dir);
  StopSignals signals;
  SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
  SdlVideo video;
  open_window();
  std::string answer;
  if (!planned) planned = plan_session(choice, paths, ratings, answer);
  if (!planned) {
    result.status = "not-started";
    return result;
  }
  const SessionPlan& plan = *planned;
  result.session = plan.session;
  result.resumed = plan.resumed;
  result.trials = static_cast<int>(plan.trials.size());
  nlohmann::json record = start_record(paths, plan, ratings, answer);
  prefetch_in_order(plan);

  restart_clock();
  result.status = "complete";
  try {
    if (plan.resumed)
      text_page("Welcome back.\n\nThe session continues where it stopped (" +
                    std::to_string(plan.completed) + " of " + std::to_string(plan.trials.size()) +
                    " done).\n\nPress SPACE to continue.",
                "instructions", 0);
    else
      run_practice(plan);
    const int total = static_cast<int>(plan.trials.size());
    for (const PlannedTrial& pt : plan.trials) {
      const int number = pt.trial.number;
      if (plan.rated.count(number)) continue;  // on disk already (a resumed session)
      if (!run_trial(pt, plan, ratings, result)) break;
      if (plan.completed + result.rated_now == total) mark_complete(record, paths, plan, result);
      if (setup_.simulate.stop_after >= 0 && result.rated_now >= setup_.simulate.stop_after)
        throw SessionEnded{"aborted"};
      if (break_after(number, total, plan.break_every))
        text_page("Time for a short break.\n\n" + std::to_string(number) + " of " +
                      std::to_string(total) + " done.\n\nPress SPACE when you are ready to go on.",
                  "break", number);
    }
    if (result.status == "complete")
      text_page("Thank you!\n\nThe session is complete.\n\nPress SPACE to close.", "end", 0);
  } catch (const SessionEnded& e) {
    result.status = e.status;
    if (stop_signal) result.message = std::string("ended by ") + signal_name(stop_signal);
  }
  finish_record(record, paths, plan, ratings, reserve, result);
  return result;
}

}  // namespace

StudyResult run_study(const StudySetup& setup) {
  if (setup.stimuli.empty()) throw Error("the study has no stimuli");
  Session session(setup);
  return session.run();
}

}  // namespace natlab::experiment
