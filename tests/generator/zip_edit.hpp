#pragma once
// Test helper: rewrites the members of a (stored, uncompressed) zip file such as a libtorch
// model, to make the corrupt files a hostile or unlucky user would hand natlab.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace natlab::test {

struct ZipMember {
  std::string name;
  std::string
      data;  // the contents of a stored member; the raw deflated bytes otherwise (kept as is)
  std::uint32_t method = 0, crc = 0, size = 0;  // crc and size of a deflated member's contents
};

inline std::uint32_t crc32(const std::string& s) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char c : s) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

inline std::vector<ZipMember> read_zip(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string z((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto u16 = [&](std::size_t p) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(z[p]) |
                                      static_cast<unsigned char>(z[p + 1]) << 8);
  };
  auto u32 = [&](std::size_t p) { return u16(p) | u16(p + 2) << 16; };
  std::size_t eocd = z.rfind(std::string("PK\x05\x06", 4));
  if (eocd == std::string::npos) throw std::runtime_error(path + ": no zip end record");
  const std::uint32_t count = u16(eocd + 10);
  std::size_t p = u32(eocd + 16);
  std::vector<ZipMember> members;
  for (std::uint32_t i = 0; i < count; ++i) {
    if (u32(p) != 0x02014b50u) throw std::runtime_error(path + ": bad central directory");
    const std::uint32_t method = u16(p + 10), crc = u32(p + 16), size = u32(p + 24);
    const std::uint32_t comp_size = u32(p + 20), name_len = u16(p + 28), extra_len = u16(p + 30),
                        comment_len = u16(p + 32);
    const std::uint32_t local = u32(p + 42);
    std::string name = z.substr(p + 46, name_len);
    const std::size_t data = local + 30 + u16(local + 26) + u16(local + 28);
    members.push_back({name, z.substr(data, comp_size), method, crc, size});
    p += 46 + name_len + extra_len + comment_len;
  }
  return members;
}

inline void write_zip(const std::string& path, const std::vector<ZipMember>& members) {
  std::string out, central;
  auto put16 = [](std::string& s, std::uint32_t v) {
    s.push_back(static_cast<char>(v & 0xff)), s.push_back(static_cast<char>(v >> 8 & 0xff));
  };
  auto put32 = [&](std::string& s, std::uint32_t v) { put16(s, v & 0xffff), put16(s, v >> 16); };
  for (const auto& m : members) {
    const auto offset = static_cast<std::uint32_t>(out.size());
    const bool stored = m.method == 0;
    const std::uint32_t crc = stored ? crc32(m.data) : m.crc,
                        comp = static_cast<std::uint32_t>(m.data.size());
    const std::uint32_t size = stored ? comp : m.size;
    const auto name_len = static_cast<std::uint32_t>(m.name.size());
    put32(out, 0x04034b50u), put16(out, 20), put16(out, 0), put16(out, m.method), put16(out, 0),
        put16(out, 0);
    put32(out, crc), put32(out, comp), put32(out, size), put16(out, name_len), put16(out, 0);
    out += m.name + m.data;
    put32(central, 0x02014b50u), put16(central, 20), put16(central, 20), put16(central, 0),
        put16(central, m.method);
    put16(central, 0), put16(central, 0), put32(central, crc), put32(central, comp),
        put32(central, size);
    put16(central, name_len), put16(central, 0), put16(central, 0), put16(central, 0),
        put16(central, 0);
    put32(central, 0), put32(central, offset);
    central += m.name;
  }
  const auto cd_offset = static_cast<std::uint32_t>(out.size());
  out += central;
  put32(out, 0x06054b50u), put16(out, 0), put16(out, 0);
  put16(out, static_cast<std::uint32_t>(members.size())),
      put16(out, static_cast<std::uint32_t>(members.size()));
  put32(out, static_cast<std::uint32_t>(central.size())), put32(out, cd_offset), put16(out, 0);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << out;
}

// The member whose name ends with `suffix` and holds the most bytes among those under "/data/".
inline ZipMember& largest_data_member(std::vector<ZipMember>& members) {
  ZipMember* best = nullptr;
  for (auto& m : members)
    if (m.name.find("/data/") != std::string::npos && (!best || m.data.size() > best->data.size()))
      best = &m;
  if (!best) throw std::runtime_error("no data member");
  return *best;
}

// The JSON text of a natlab model's meta, pickled as a BINUNICODE string in data.pkl: its
// position (after the 'X' opcode and 4-byte length) and length.
inline std::pair<std::size_t, std::size_t> find_pickled_json(const std::string& pickle,
                                                             const std::string& starts_with) {
  const std::size_t at = pickle.find(starts_with);
  if (at == std::string::npos || at < 5 || pickle[at - 5] != 'X')
    throw std::runtime_error("meta string not found");
  std::uint32_t len = 0;
  for (int k = 0; k < 4; ++k)
    len |= static_cast<std::uint32_t>(
               static_cast<unsigned char>(pickle[at - 4 + static_cast<std::size_t>(k)]))
           << (8 * k);
  return {at, len};
}

inline void replace_pickled_json(std::string& pickle, std::size_t at, std::size_t len,
                                 const std::string& text) {
  std::string header = "X";
  for (int k = 0; k < 4; ++k) header.push_back(static_cast<char>(text.size() >> (8 * k) & 0xff));
  pickle.replace(at - 5, len + 5, header + text);
}

}  // namespace natlab::test
