#pragma once
// NumPy .npy arrays (format 1.0, little-endian, C order), so every array natlab writes
// opens with numpy.load() and nothing else.
#include <cstdint>
#include <string>
#include <vector>

namespace natlab::npy {

enum class DType { f32, f64, i32, i64, u8 };

struct Array {
  DType dtype = DType::f32;
  std::vector<std::int64_t> shape;
  std::vector<std::uint8_t> data;  // raw little-endian bytes, C order

  std::int64_t size() const;  // number of elements
  template <typename T> const T* as() const { return reinterpret_cast<const T*>(data.data()); }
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
Array load(const std::string& path);

// Checked accessors: throw when dtype or rank differ from what the caller needs.
std::vector<float> to_f32(const Array& array, const std::string& what);
std::vector<std::int32_t> to_i32(const Array& array, const std::string& what);

}  // namespace natlab::npy
