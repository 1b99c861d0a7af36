// libFuzzer target for the BVH parser: any input must either parse into a consistent clip
// (which forward kinematics can then run on) or throw natlab::Error — never crash, hang,
// read out of bounds or throw anything else. Build and run: make fuzz (scripts/fuzz-bvh.sh).
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.hpp"
#include "motion/bvh.hpp"
#include "motion/kinematics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    natlab::BvhClip clip = natlab::parse_bvh(text, "fuzz.bvh");
    // Invariants of a successful parse.
    if (clip.values.size() !=
        static_cast<std::size_t>(clip.frames) * static_cast<std::size_t>(clip.channels_per_frame))
      std::abort();
    for (std::size_t j = 0; j < clip.joints.size(); ++j)
      if (clip.joints[j].parent >= static_cast<int>(j)) std::abort();
    if (clip.frames * clip.joints.size() < 200000) natlab::forward_kinematics(clip);
  } catch (const natlab::Error&) {}
  return 0;
}
