#pragma once
// Options that several commands share, parsed the same way everywhere.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

#include "core/error.hpp"

namespace natlab::cli {

// A seed is a whole number 0..2^64-1 in decimal digits, taken exactly: "-1", "2^64", "1e3"
// or "18446744073709551616" are errors, never a wrapped or clamped value.
inline CLI::Validator seed_validator() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::string range = "a seed is a whole number 0..2^64-1 (0..18446744073709551615)";
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
          return range + ", not '" + s + "'";
        errno = 0;
        char* end = nullptr;
        (void)std::strtoull(s.c_str(), &end, 10);
        if (errno == ERANGE || end != s.c_str() + s.size()) return range + "; " + s + " is larger";
        return {};
      },
      "", "seed");
}

// A number given as text ("2.5", "-1e3"; "inf" only where `allow_infinity`), taken whole: "2.5x",
// "" or "nan" are the error "WHAT: 'S' is not a number".
inline double parse_number(const std::string& s, const std::string& what,
                           bool allow_infinity = false) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size() || std::isnan(v) || (std::isinf(v) && !allow_infinity))
    throw natlab::Error(what + ": '" + s + "' is not a number");
  return v;
}

inline CLI::Option* add_seed_option(CLI::App* app, std::uint64_t& seed,
                                    const std::string& description) {
  return app->add_option("--seed", seed, description)->check(seed_validator());
}

}  // namespace natlab::cli
