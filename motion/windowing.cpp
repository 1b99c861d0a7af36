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
  // Forward, reversed, forward, … while a whole copy fits.
  std::vector<int> seq;
  for (int i = 0; i < frames; ++i) seq.push_back(i);
  bool forward = false;
  while (static_cast<int>(seq.size()) + frames <= spec.length) {
    for (int i = 0; i < frames; ++i) seq.push_back(forward ? i : frames - 1 - i);
    forward = !forward;
  }
  int missing = spec.length - static_cast<int>(seq.size());
  Window w{0, frames, true, {}};
  w.frame_indices.assign(static_cast<std::size_t>(missing / 2), seq.front());
  w.frame_indices.insert(w.frame_indices.end(), seq.begin(), seq.end());
  w.frame_indices.resize(static_cast<std::size_t>(spec.length), seq.back());
  out.push_back(std::move(w));
  return out;
}

Motion gather_frames(const Motion& motion, const std::vector<int>& idx) {
  Motion out(motion.fps, static_cast<int>(idx.size()), motion.joints);
  for (std::size_t f = 0; f < idx.size(); ++f)
    for (int j = 0; j < motion.joints; ++j) out.set(static_cast<int>(f), j, motion.position(idx[f], j));
  return out;
}

}  // namespace natlab
