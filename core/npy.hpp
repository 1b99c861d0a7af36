#pragma once
// NumPy .npy arrays (format 1.0, little-endian, C order), so every array natlab writes
// opens with numpy.load() and nothing else.
#include <cstdint>
#include <string>
#include <vector>

namespace natlab::npy {

enum class DType { f32, f64, i32, i64, u8, i16 };

struct Array {
  DType dtype = DType::f32;
  std::vector<std::int64_t> shape;
  std::vector<std::uint8_t> data;  // raw little-endian bytes, C order

  std::int64_t size() const;  // number of elements
  template <typename T>
  const T* as() const {
    return reinterpret_cast<const T*>(data.data());
  }
};

std::size_t dtype_size(DType dtype);

Array make(DType dtype, std::vector<std::int64_t> shape, const void* values);
inline Array make_f32(std::vector<std::int64_t> shape, const std::vector<float>& v) {
  return make(DType::f32, std::move(shape), v.data());
}
inline Array make_i32(std::vector<std::int64_t> shape, const std::vector<std::int32_t>& v) {
  return make(DType::i32, std::move(shape), v.data());
}

// Serialise to / parse from the bytes of a .npy file. `what` names the source in errors.
std::vector<std::uint8_t> encode(const Array& array);
Array decode(const std::vector<std::uint8_t>& bytes, const std::string& what);

void save(const std::string& path, const Array& array);
// Throws natlab::Error (never another exception) for a missing file, a folder, a fifo or device,
// a read error, and every malformed or truncated array.
Array load(const std::string& path);
// The bytes of a regular file, with the same errors as load().
std::vector<std::uint8_t> read_file(const std::string& path);

// "[3, 17, 5]": the C-order index of element `flat` of an array of `shape`.
std::string index_string(const std::vector<std::int64_t>& shape, std::int64_t flat);
// Throws "WHAT: non-finite value nan at [3, 17, 5]" or "WHAT: value 1e+30 at [..] is out of
// range (|value| > MAX)" for the first value that is not finite or exceeds max_magnitude.
void check_finite(const std::vector<float>& values, const std::vector<std::int64_t>& shape,
                  const std::string& what, double max_magnitude = 1e30);

// Checked accessors: throw when dtype or rank differ from what the caller needs.
std::vector<float> to_f32(const Array& array, const std::string& what);
std::vector<std::int32_t> to_i32(const Array& array, const std::string& what);

}  // namespace natlab::npy
