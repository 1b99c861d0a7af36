#include "motion/windowing.hpp"

#include "core/error.hpp"

namespace natlab {

int window_count(int frames, const WindowSpec& spec) {
  if (frames <= 0) return 0;
  if (frames < spec.length) return 1;
  return 1 + (frames - spec.length) / spec.hop;
}

std::vector<Window> make_windows(int frames, const WindowSpec& spec) {
  if (spec.length < 1 || spec.hop < 1) throw Error("window length and hop must be positive");
  std::vector<Window> out;
  if (frames <= 0) return out;
  if (frames >= spec.length) {
    for (int start = 0; start + spec.length <= frames; start += spec.hop) {
      Window w{start, start + spec.length, false, {}};
      for (int i = 0; i < spec.length; ++i) w.frame_indices.push_back(start + i);
      out.push_back(std::move(w));
    }
    return out;
  }
  // Forward, reversed, forward, … cut at the window length: a padded clip turns back at each
  // end of the take instead of standing still there. A one-frame take has nothing else to show.
  Window w{0, frames, true, {}};
  bool forward = true;
  int t = 0;
  while (static_cast<int>(w.frame_indices.size()) < spec.length) {
    w.frame_indices.push_back(t);
    if (frames == 1) continue;
    if (forward && t == frames - 1)
      forward = false;
    else if (!forward && t == 0)
      forward = true;
    t += forward ? 1 : -1;
  }
  out.push_back(std::move(w));
  return out;
}

Motion gather_frames(const Motion& motion, const std::vector<int>& idx) {
  Motion out(motion.fps, static_cast<int>(idx.size()), motion.joints);
  for (std::size_t f = 0; f < idx.size(); ++f)
    for (int j = 0; j < motion.joints; ++j)
      out.set(static_cast<int>(f), j, motion.position(idx[f], j));
  return out;
}

}  // namespace natlab
