#pragma once
// Real motions for the check's tests: clean test-split clips (not padded, no frozen frames) of the
// shipped dataset, decoded from the origin as a stimulus set's Orig are, and no two overlapping
// (a dataset's windows overlap by half, and two halves of one take would be near-duplicates).
// Loaded once per test executable.
#include <string>
#include <vector>

#include "motion/dataset.hpp"
#include "motion/motion.hpp"
#include "motion/naturalness_cues.hpp"
#include "motion/representation.hpp"
#include "test_support.hpp"

namespace natlab::test {

inline std::string shipped_dataset() {
  return std::string(NATLAB_TEST_DATA) + "/../../data/bandai-namco.npz";
}

struct RealClips {
  std::vector<Motion> motions;
  std::vector<int> takes;  // the source take of each
};

inline const RealClips& real_clip_set() {
  static const RealClips clips = [] {
    const Dataset ds = load_dataset(shipped_dataset());
    RealClips out;
    std::vector<ClipProvenance> taken;
    for (int i : ds.indices(true)) {
      const ClipProvenance& p = ds.provenance[static_cast<std::size_t>(i)];
      bool overlaps = false;
      for (const auto& t : taken)
        overlaps |= t.source == p.source && t.start < p.end && p.start < t.end;
      if (p.padded || overlaps) continue;
      Motion m = decode_motion(ds.clip(i), ds.window, ds.fps, RootState{});
      if (count_frozen_frames(m) != 0) continue;
      out.motions.push_back(std::move(m));
      out.takes.push_back(p.source);
      taken.push_back(p);
    }
    return out;
  }();
  return clips;
}

inline const std::vector<Motion>& real_clips() { return real_clip_set().motions; }

}  // namespace natlab::test
