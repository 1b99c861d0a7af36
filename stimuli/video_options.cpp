#include "stimuli/video_options.hpp"

#include "core/error.hpp"
#include "core/field_check.hpp"

namespace natlab {

// The ranges of the protocol's [render] encoder keys (crf, preset), stated here once.
void VideoOptions::validate() const {
  require_in_range("fps", static_cast<long>(fps), 1, 1000);
  require_in_range("crf", static_cast<long>(crf), 0, 51);
  static const char* presets[] = {"ultrafast", "superfast", "veryfast", "faster",   "fast",
                                  "medium",    "slow",      "slower",   "veryslow", "placebo"};
  bool ok = false;
  for (const char* p : presets) ok = ok || preset == p;
  if (!ok)
    throw FieldError(
        "preset",
        "must be one of ultrafast, superfast, veryfast, faster, fast, medium, slow, slower, "
        "veryslow, placebo, not '" +
            preset + "'");
  if (threads < 0) throw FieldError("threads", "must be >= 0");
}

}  // namespace natlab
