#pragma once
// splitmix64: a small, fully specified random generator, so that a seed means the same stimulus
// set and the same model samples on every platform (the standard library's distributions are not
// specified bit for bit).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

namespace natlab {

struct SplitMix64 {
  std::uint64_t state;
  explicit SplitMix64(std::uint64_t seed) : state(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {                                                           // Box–Muller
    const double u1 = 1.0 - uniform();                                        // (0, 1]
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * uniform());
  }
};

}  // namespace natlab
