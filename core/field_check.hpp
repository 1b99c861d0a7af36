#pragma once
// Range checks for the validate() of options structs: each throws FieldError naming the field
// as the protocol file does, so a reader can add the file and line (core/toml_section.hpp).
#include <string>

#include "core/error.hpp"

namespace natlab {

// "must be LO..HI, not V"
void require_in_range(const std::string& field, long value, long lo, long hi);
// "must be in [LO, HI], not V" ("(LO" with open_lo); NaN and infinities fail.
void require_in_range(const std::string& field, double value, double lo, double hi,
                      bool open_lo = false);

}  // namespace natlab
