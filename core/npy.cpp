#include "core/npy.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "core/error.hpp"
#include "core/output_file.hpp"

namespace natlab::npy {
namespace {

const char* descr(DType d) {
  switch (d) {
    case DType::f32: return "<f4";
    case DType::f64: return "<f8";
    case DType::i32: return "<i4";
    case DType::i64: return "<i8";
    case DType::u8: return "|u1";
    case DType::i16: return "<i2";
  }
  return "";
}

DType parse_descr(const std::string& s, const std::string& what) {
  if (s == "<f4") return DType::f32;
  if (s == "<f8") return DType::f64;
  if (s == "<i4") return DType::i32;
  if (s == "<i8") return DType::i64;
  if (s == "<i2") return DType::i16;
  if (s == "|u1" || s == "<u1" || s == "|b1") return DType::u8;
  throw Error(what + ": unsupported npy dtype '" + s + "'");
}

// Value of `key` in the header dict, e.g. 'descr': '<f4' -> "<f4".
std::string header_field(const std::string& header, const std::string& key,
                         const std::string& what) {
  auto pos = header.find("'" + key + "'");
  if (pos == std::string::npos) throw Error(what + ": npy header lacks '" + key + "'");
  pos = header.find(':', pos);
  if (pos == std::string::npos) throw Error(what + ": malformed npy header");
  ++pos;
  while (pos < header.size() && header[pos] == ' ') ++pos;
  if (pos >= header.size()) throw Error(what + ": malformed npy header");
  if (header[pos] == '\'') {
    auto end = header.find('\'', pos + 1);
    if (end == std::string::npos) throw Error(what + ": malformed npy header");
    return header.substr(pos + 1, end - pos - 1);
  }
  if (header[pos] == '(') {
    auto end = header.find(')', pos);
    if (end == std::string::npos) throw Error(what + ": malformed npy header");
    return header.substr(pos + 1, end - pos - 1);
  }
  auto end = header.find_first_of(",}", pos);
  return header.substr(pos, end - pos);
}

}  // namespace

std::size_t dtype_size(DType d) {
  switch (d) {
    case DType::f32:
    case DType::i32: return 4;
    case DType::f64:
    case DType::i64: return 8;
    case DType::u8: return 1;
    case DType::i16: return 2;
  }
  return 0;
}

std::int64_t Array::size() const {
  std::int64_t n = 1;
  for (auto s : shape) n *= s;
  return n;
}

Array make(DType dtype, std::vector<std::int64_t> shape, const void* values) {
  Array a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.data.resize(static_cast<std::size_t>(a.size()) * dtype_size(dtype));
  if (!a.data.empty()) std::memcpy(a.data.data(), values, a.data.size());
  return a;
}

std::vector<std::uint8_t> encode(const Array& a) {
  std::ostringstream dict;
  dict << "{'descr': '" << descr(a.dtype) << "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < a.shape.size(); ++i) {
    dict << a.shape[i];
    if (a.shape.size() == 1 || i + 1 < a.shape.size()) dict << ",";
    if (i + 1 < a.shape.size()) dict << " ";
  }
  dict << "), }";
  std::string header = dict.str();
  // Pad with spaces so magic + length + header + '\n' is a multiple of 64 bytes.
  std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');

  std::vector<std::uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.push_back(static_cast<std::uint8_t>(header.size() & 0xff));
  out.push_back(static_cast<std::uint8_t>(header.size() >> 8));
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), a.data.begin(), a.data.end());
  return out;
}

Array decode(const std::vector<std::uint8_t>& bytes, const std::string& what) {
  if (bytes.size() < 10 || bytes[0] != 0x93 || std::memcmp(&bytes[1], "NUMPY", 5) != 0)
    throw Error(what + ": not a .npy array");
  int major = bytes[6];
  std::size_t header_len, offset;
  if (major == 1) {
    header_len = bytes[8] | (bytes[9] << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw Error(what + ": truncated .npy header");
    header_len = bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) |
                 (static_cast<std::size_t>(bytes[11]) << 24);
    offset = 12;
  } else {
    throw Error(what + ": unsupported .npy version " + std::to_string(major));
  }
  if (offset + header_len > bytes.size()) throw Error(what + ": truncated .npy header");
  std::string header(bytes.begin() + static_cast<long>(offset),
                     bytes.begin() + static_cast<long>(offset + header_len));

  Array a;
  a.dtype = parse_descr(header_field(header, "descr", what), what);
  if (header_field(header, "fortran_order", what).find("False") == std::string::npos)
    throw Error(what + ": Fortran-order arrays are not supported");
  std::string shape = header_field(header, "shape", what);
  std::stringstream ss(shape);
  std::string item;
  const std::size_t start = offset + header_len;
  // The element count may be no more than the file holds, so no product can overflow.
  const std::size_t max_elements = (bytes.size() - start) / dtype_size(a.dtype);
  std::size_t elements = 1;
  bool zero = false, too_many = false;
  while (std::getline(ss, item, ',')) {
    auto first = item.find_first_not_of(' ');
    if (first == std::string::npos) continue;
    auto last = item.find_last_not_of(' ');
    std::string digits = item.substr(first, last - first + 1);
    std::int64_t dim = 0;
    auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), dim);
    if (ec != std::errc() || ptr != digits.data() + digits.size() || dim < 0)
      throw Error(what + ": malformed npy shape (" + shape.substr(0, 80) + ")");
    if (a.shape.size() >= 32) throw Error(what + ": npy array has more than 32 dimensions");
    a.shape.push_back(dim);
    if (dim == 0)
      zero = true;
    else if (elements > max_elements / static_cast<std::size_t>(dim))
      too_many = true;
    else
      elements *= static_cast<std::size_t>(dim);
  }
  if (!zero && too_many)
    throw Error(what + ": .npy shape (" + shape.substr(0, 80) +
                ") needs more data than the file holds (truncated?)");
  std::size_t nbytes = static_cast<std::size_t>(a.size()) * dtype_size(a.dtype);
  if (bytes.size() - start != nbytes)
    throw Error(what + ": .npy data holds " + std::to_string(bytes.size() - start) +
                " bytes, shape needs " + std::to_string(nbytes));
  a.data.assign(bytes.begin() + static_cast<long>(start), bytes.end());
  return a;
}

void save(const std::string& path, const Array& array) {
  auto bytes = encode(array);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error("cannot write " + path);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw Error("cannot write " + path + " (disk full?)");
}

std::vector<std::uint8_t> read_file(const std::string& path) {
  output::check_input_file(path, path, "a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + path + ": " + std::strerror(errno));
  try {
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
  } catch (const std::ios_base::failure& e) {
    throw Error("cannot read " + path + ": " + e.code().message());
  } catch (const std::bad_alloc&) {
    std::error_code ec;
    throw Error("cannot read " + path + ": not enough memory for a file of " +
                std::to_string(std::filesystem::file_size(path, ec)) + " bytes");
  }
}

Array load(const std::string& path) { return decode(read_file(path), path); }

std::string index_string(const std::vector<std::int64_t>& shape, std::int64_t flat) {
  std::vector<std::int64_t> index(shape.size());
  for (std::size_t k = shape.size(); k-- > 0;) {
    const std::int64_t extent = shape[k] > 0 ? shape[k] : 1;
    index[k] = flat % extent;
    flat /= extent;
  }
  std::string out = "[";
  for (std::size_t k = 0; k < index.size(); ++k) out += (k ? ", " : "") + std::to_string(index[k]);
  return out + "]";
}

void check_finite(const std::vector<float>& values, const std::vector<std::int64_t>& shape,
                  const std::string& what, double max_magnitude) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const float v = values[i];
    if (std::isfinite(v) && std::fabs(v) <= max_magnitude) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", static_cast<double>(v));
    const std::string where = index_string(shape, static_cast<std::int64_t>(i));
    if (!std::isfinite(v)) throw Error(what + ": non-finite value " + buf + " at " + where);
    std::snprintf(buf + 32, 32, "%g", max_magnitude);
    throw Error(what + ": value " + std::string(buf) + " at " + where +
                " is out of range (|value| > " + (buf + 32) + ")");
  }
}

std::vector<float> to_f32(const Array& a, const std::string& what) {
  if (a.dtype == DType::f32) return {a.as<float>(), a.as<float>() + a.size()};
  if (a.dtype == DType::f64) {
    std::vector<float> v(static_cast<std::size_t>(a.size()));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(a.as<double>()[i]);
    return v;
  }
  throw Error(what + ": expected a float array");
}

std::vector<std::int32_t> to_i32(const Array& a, const std::string& what) {
  if (a.dtype == DType::i32) return {a.as<std::int32_t>(), a.as<std::int32_t>() + a.size()};
  if (a.dtype == DType::i64) {
    std::vector<std::int32_t> v(static_cast<std::size_t>(a.size()));
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::int64_t x = a.as<std::int64_t>()[i];
      if (x < INT32_MIN || x > INT32_MAX)
        throw Error(what + ": value " + std::to_string(x) + " at " +
                    index_string(a.shape, static_cast<std::int64_t>(i)) +
                    " does not fit a 32-bit integer");
      v[i] = static_cast<std::int32_t>(x);
    }
    return v;
  }
  if (a.dtype == DType::u8) return {a.as<std::uint8_t>(), a.as<std::uint8_t>() + a.size()};
  throw Error(what + ": expected an integer array");
}

}  // namespace natlab::npy
