#pragma once
// Cutting takes into fixed-length training windows (SPEC §1): T = 240 frames, hop 120.
// A take shorter than T is padded by appending its time-reversed copy, then a forward copy,
// and so on, the last copy cut at T (the thesis's rule without its final repeated frames, so
// no window holds frozen frames).
#include <vector>

#include "motion/motion.hpp"

namespace natlab {

struct WindowSpec {
  int length = 240;
  int hop = 120;
};

struct Window {
  int start = 0, end = 0;          // frame range of the take it covers, [start, end)
  bool padded = false;             // true when the take was shorter than the window
  std::vector<int> frame_indices;  // take frame shown at each of the `length` window frames
};

// Windows at start 0, hop, 2·hop, … while start + length ≤ frames (the tail past the last
// whole window is dropped); one padded window when frames < length.
std::vector<Window> make_windows(int frames, const WindowSpec& spec = {});
int window_count(int frames, const WindowSpec& spec = {});

Motion gather_frames(const Motion& motion, const std::vector<int>& frame_indices);

}  // namespace natlab
