#include "core/npz.hpp"

#include <zip.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/error.hpp"
#include "core/output_file.hpp"

namespace natlab::npz {
namespace {

struct ZipCloser {
  void operator()(zip_t* z) const noexcept { zip_discard(z); }
};
using ZipPtr = std::unique_ptr<zip_t, ZipCloser>;

std::string zip_message(zip_t* z) { return zip_strerror(z); }

void add_member(zip_t* z, const std::string& path, const std::string& name,
                std::vector<std::uint8_t> bytes, bool compress,
                std::vector<std::vector<std::uint8_t>>& keep_alive) {
  keep_alive.push_back(std::move(bytes));
  auto& data = keep_alive.back();
  zip_source_t* src = zip_source_buffer(z, data.data(), data.size(), 0);
  if (!src) throw Error(path + ": cannot add " + name + ": " + zip_message(z));
  zip_int64_t index = zip_file_add(z, name.c_str(), src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
  if (index < 0) {
    zip_source_free(src);
    throw Error(path + ": cannot add " + name + ": " + zip_message(z));
  }
  zip_set_file_compression(z, static_cast<zip_uint64_t>(index),
                           compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, compress ? 9 : 0);
}

}  // namespace

void save(const std::string& path, const Archive& archive, bool compress) {
  // Write to a temporary file and rename, so a failed write never leaves half an archive.
  std::string tmp = path + ".partial";
  std::remove(tmp.c_str());
  int err = 0;
  ZipPtr z(zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err));
  if (!z) throw Error("cannot create " + path);
  std::vector<std::vector<std::uint8_t>> keep_alive;
  keep_alive.reserve(archive.arrays.size() + archive.text_members.size());
  for (const auto& [name, array] : archive.arrays)
    add_member(z.get(), path, name + ".npy", npy::encode(array), compress, keep_alive);
  for (const auto& [name, text] : archive.text_members)
    add_member(z.get(), path, name, std::vector<std::uint8_t>(text.begin(), text.end()), compress,
               keep_alive);
  zip_t* raw = z.release();
  if (zip_close(raw) != 0) {
    std::string msg = zip_message(raw);
    zip_discard(raw);
    std::remove(tmp.c_str());
    throw Error("cannot write " + path + ": " + msg);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error("cannot write " + path + ": " + ec.message());
}

Archive load(const std::string& path) {
  namespace fs = std::filesystem;
  output::check_input_file(path, path, "an .npz archive");  // a fifo would block zip_open
  std::error_code ec;
  const std::uintmax_t file_size = fs::file_size(path, ec);
  int err = 0;
  ZipPtr z(zip_open(path.c_str(), ZIP_RDONLY, &err));
  if (!z) throw Error("cannot open " + path + ": not an .npz archive");
  Archive archive;
  zip_int64_t n = zip_get_num_entries(z.get(), 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(z.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0)
      throw Error(path + ": corrupt archive");
    std::string name = st.name;
    // Deflate shrinks at most ~1032:1; a member claiming more is corrupt (or a zip bomb).
    if (ec || st.size / 1100 > file_size)
      throw Error(path + ": corrupt archive (member " + name + " claims " +
                  std::to_string(st.size) + " bytes)");
    std::vector<std::uint8_t> bytes;
    try {
      bytes.resize(st.size);
    } catch (const std::bad_alloc&) {
      throw Error(path + ": member " + name + " (" + std::to_string(st.size) +
                  " bytes) does not fit in memory");
    }
    zip_file_t* f = zip_fopen_index(z.get(), static_cast<zip_uint64_t>(i), 0);
    if (!f) throw Error(path + ": cannot read member " + name);
    zip_int64_t got = zip_fread(f, bytes.data(), bytes.size());
    zip_fclose(f);
    if (got < 0 || static_cast<zip_uint64_t>(got) != st.size)
      throw Error(path + ": truncated member " + name);
    if (name.size() > 4 && name.ends_with(".npy")) {
      archive.arrays[name.substr(0, name.size() - 4)] = npy::decode(bytes, path + "/" + name);
    } else {
      archive.text_members[name] = std::string(bytes.begin(), bytes.end());
    }
  }
  return archive;
}

}  // namespace natlab::npz
