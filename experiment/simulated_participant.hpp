#pragma once
// The scripted participant of `natlab run --simulate SEED`: SDL events on a timetable.
#include <SDL.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "experiment/rating_scale.hpp"
#include "experiment/study_app.hpp"

namespace natlab::experiment {

// Answers like a participant would, through the same SDL event queue as a real one: number
// keys or clicks on the drawn scale, SPACE on text pages, the odd early key press. Ratings
// follow the thesis's pattern (Orig and Bln around 3.5, Gen lower) so demo reports show an
// effect; they are for exercising the software, not data.
class SimulatedParticipant {
 public:
  SimulatedParticipant(const SimulationOptions& o) : options_(o), rng_(o.seed) {}

  void on_text_page(double now) { schedule(now + delay(0.3, 0.8), key_event(SDLK_SPACE)); }
  void on_confirm_escape(double now) { schedule(now + delay(0.2, 0.5), key_event(SDLK_y)); }
  void on_stimulus(double now, double duration) {
    if (uniform() < 0.1)
      schedule(now + duration * uniform(), key_event(SDLK_3));  // too early: ignored
  }
  void on_scale(double now, const std::string& category, const ScaleLayout& layout, bool confirm) {
    double mean = category == "Gen"    ? 2.4
                  : category == "Bln"  ? 3.3
                  : category == "Orig" ? 3.7
                                       : 3.0;
    std::normal_distribution<double> noise(0.0, 0.9);
    int rating = std::clamp(static_cast<int>(std::lround(mean + noise(rng_))), 1, layout.points);
    double t = now + delay(0.4, 1.6);
    if (uniform() < 0.3) {
      SDL_Event e{};
      e.type = SDL_MOUSEBUTTONDOWN;
      e.button.button = SDL_BUTTON_LEFT;
      e.button.x = static_cast<int>(layout.box_x(rating) + layout.box / 2);
      e.button.y = static_cast<int>(layout.top + layout.box / 2);
      schedule(t, e);
    } else {
      schedule(t, key_event(uniform() < 0.5 ? static_cast<SDL_Keycode>(SDLK_0 + rating)
                                            : static_cast<SDL_Keycode>(SDLK_KP_1 + rating - 1)));
    }
    if (confirm) schedule(t + delay(0.2, 0.4), key_event(SDLK_RETURN));
  }
  // Pushes the events that are due.
  void pump(double now) {
    while (!queue_.empty() && queue_.begin()->first <= now) {
      SDL_Event e = queue_.begin()->second;
      queue_.erase(queue_.begin());
      SDL_PushEvent(&e);
    }
  }

 private:
  double uniform() { return std::uniform_real_distribution<double>(0, 1)(rng_); }
  double delay(double lo, double hi) {
    double d = lo + (hi - lo) * uniform();
    return options_.fast ? 0.02 : d;
  }
  static SDL_Event key_event(SDL_Keycode k) {
    SDL_Event e{};
    e.type = SDL_KEYDOWN;
    e.key.keysym.sym = k;
    e.key.repeat = 0;
    return e;
  }
  void schedule(double t, const SDL_Event& e) {
    queue_.emplace(t + 1e-9 * static_cast<double>(queue_.size()), e);
  }

  SimulationOptions options_;
  std::mt19937_64 rng_;
  std::multimap<double, SDL_Event> queue_;
};

}  // namespace natlab::experiment
