#include "motion/clip_codes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.hpp"

namespace natlab {
namespace {

constexpr int kMinStepLog2 = -40, kMaxStepLog2 = -5;

// int16 when every difference fits (joint positions do), else int32.
npy::Array narrowest(const std::vector<std::int32_t>& v, std::vector<std::int64_t> shape) {
  const bool fits16 = std::all_of(v.begin(), v.end(), [](std::int32_t x) {
    return x >= std::numeric_limits<std::int16_t>::min() &&
           x <= std::numeric_limits<std::int16_t>::max();
  });
  if (!fits16) return npy::make(npy::DType::i32, std::move(shape), v.data());
  std::vector<std::int16_t> narrow(v.begin(), v.end());
  return npy::make(npy::DType::i16, std::move(shape), narrow.data());
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// The step a version-2 file gives for a channel group: a power of two, so that code × step is
// exact, and at most 2^-5, so that every decoded value is within ±2^19 (finite, far below the
// ±1e6 that version 1's values are checked against).
void check_step(double step, const std::string& what, const char* key) {
  int e = 0;
  if (!(std::isfinite(step) && std::frexp(step, &e) == 0.5 && e - 1 >= kMinStepLog2 &&
        e - 1 <= kMaxStepLog2))
    throw Error(what + ": meta.json: clip_codes." + key + " must be a power of two from 2^" +
                std::to_string(kMinStepLog2) + " to 2^" + std::to_string(kMaxStepLog2) + ", got " +
                number(step));
}

// Integrates the second differences of channels [first, first + count) of every clip into
// out (N × window × dims).
template <class Code>
void integrate(const Code* z, int n, int window, int dims, int first, int count, double step,
               const char* member, const std::string& what, std::vector<float>& out) {
  const auto T = static_cast<std::size_t>(window), D = static_cast<std::size_t>(dims);
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
    for (std::size_t c = 0; c < static_cast<std::size_t>(count); ++c) {
      const Code* row = z + (i * static_cast<std::size_t>(count) + c) * T;
      float* o = out.data() + i * T * D + static_cast<std::size_t>(first) + c;
      // While every code is within ±2^24 the first differences are within ±2^25, so neither sum
      // can overflow before the check stops a corrupt row.
      std::int64_t slope = 0, code = 0;
      for (std::size_t t = 0; t < T; ++t) {
        slope += row[t];
        code += slope;
        if (code > kMaxClipCode || code < -kMaxClipCode)
          throw Error(what + ": member '" + member + "' (clip, channel, frame): decoded code " +
                      std::to_string(code) + " at [" + std::to_string(i) + ", " +
                      std::to_string(c) + ", " + std::to_string(t) + "] is beyond ±2^24");
        o[t * D] = static_cast<float>(static_cast<double>(code) * step);
      }
    }
}

void decode_group(const npy::Array& a, int n, int window, int dims, int first, int count,
                  double step, const char* member, const std::string& what,
                  std::vector<float>& out) {
  const auto expected = static_cast<std::int64_t>(n) * static_cast<std::int64_t>(count) * window;
  if (a.size() != expected)
    throw Error(what + ": member '" + member + "' holds " + std::to_string(a.size()) +
                " codes, expected " + std::to_string(expected));
  if (a.dtype == npy::DType::i16)
    integrate(a.as<std::int16_t>(), n, window, dims, first, count, step, member, what, out);
  else if (a.dtype == npy::DType::i32)
    integrate(a.as<std::int32_t>(), n, window, dims, first, count, step, member, what, out);
  else
    throw Error(what + ": member '" + member + "' must be an int16 or int32 array");
}

}  // namespace

double quantize_step(int channel) {
  return std::ldexp(1.0, channel < kFirstVelocityChannel ? kPositionStepLog2 : kVelocityStepLog2);
}

std::optional<ClipCodes> encode_clip_codes(const std::vector<float>& clips, int n, int window,
                                           int dims, std::string* off_grid) {
  const auto N = static_cast<std::size_t>(n), T = static_cast<std::size_t>(window),
             D = static_cast<std::size_t>(dims),
             P = static_cast<std::size_t>(kFirstVelocityChannel);
  if (dims <= kFirstVelocityChannel || clips.size() != N * T * D)
    throw Error("clip codes: " + std::to_string(clips.size()) + " values are not " +
                std::to_string(n) + " clips of " + std::to_string(window) + " × " +
                std::to_string(dims));
  std::vector<std::int32_t> positions(N * P * T), velocities(N * (D - P) * T);
  std::vector<std::int64_t> negative_zeros;
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t d = 0; d < D; ++d) {
      const double step = quantize_step(static_cast<int>(d));
      std::int32_t* z =
          d < P ? &positions[(i * P + d) * T] : &velocities[(i * (D - P) + d - P) * T];
      std::int64_t previous = 0, slope = 0;  // code and first difference at frame t − 1
      for (std::size_t t = 0; t < T; ++t) {
        const std::size_t flat = (i * T + t) * D + d;
        const float v = clips[flat];
        const double q = static_cast<double>(v) / step;  // exact: the step is a power of two
        if (!(std::fabs(q) <= static_cast<double>(kMaxClipCode)) || q != std::nearbyint(q)) {
          if (off_grid)
            *off_grid = "value " + number(v) + " at " +
                        npy::index_string({n, window, dims}, static_cast<std::int64_t>(flat));
          return std::nullopt;
        }
        const auto code = static_cast<std::int64_t>(q);
        if (code == 0 && std::signbit(v)) negative_zeros.push_back(static_cast<std::int64_t>(flat));
        // |code| ≤ 2^24, so the second difference is within ±2^26.
        z[t] = static_cast<std::int32_t>(code - previous - slope);
        slope = code - previous;
        previous = code;
      }
    }
  std::sort(negative_zeros.begin(), negative_zeros.end());
  ClipCodes out;
  out.positions = narrowest(positions, {n, kFirstVelocityChannel, window});
  out.velocities = narrowest(velocities, {n, dims - kFirstVelocityChannel, window});
  out.negative_zeros = npy::make(
      npy::DType::i64, {static_cast<std::int64_t>(negative_zeros.size())}, negative_zeros.data());
  out.position_step = quantize_step(0);
  out.velocity_step = quantize_step(kFirstVelocityChannel);
  return out;
}

std::vector<float> decode_clip_codes(const ClipCodes& codes, int n, int window, int dims,
                                     const std::string& what) {
  check_step(codes.position_step, what, "position_step");
  check_step(codes.velocity_step, what, "velocity_step");
  std::vector<float> out(static_cast<std::size_t>(n) * static_cast<std::size_t>(window) *
                         static_cast<std::size_t>(dims));
  decode_group(codes.positions, n, window, dims, 0, kFirstVelocityChannel, codes.position_step,
               kPositionCodesMember, what, out);
  decode_group(codes.velocities, n, window, dims, kFirstVelocityChannel,
               dims - kFirstVelocityChannel, codes.velocity_step, kVelocityCodesMember, what, out);
  const npy::Array& nz = codes.negative_zeros;
  const std::string member = what + ": member '" + kNegativeZerosMember + "'";
  if (nz.dtype != npy::DType::i64 || nz.shape.size() != 1)
    throw Error(member + " must be a one-dimensional int64 array");
  for (std::int64_t k = 0; k < nz.size(); ++k) {
    const std::int64_t flat = nz.as<std::int64_t>()[k];
    if (flat < 0 || flat >= static_cast<std::int64_t>(out.size()))
      throw Error(member + " holds " + std::to_string(flat) + " at [" + std::to_string(k) +
                  "], not an index of the " + std::to_string(out.size()) + " clip values");
    float& v = out[static_cast<std::size_t>(flat)];
    if (v != 0)
      throw Error(member + " marks " + npy::index_string({n, window, dims}, flat) +
                  " (clip, frame, channel), which holds " + number(v) + ", not 0");
    v = -0.0f;
  }
  return out;
}

}  // namespace natlab
