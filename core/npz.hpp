#pragma once
// NumPy .npz archives (a zip of .npy members), written and read with libzip.
// Non-array members (e.g. "meta.json") are allowed: numpy returns them as bytes, so
// json.loads(np.load(path)["meta.json"]) reads the metadata in Python.
#include <map>
#include <string>
#include <vector>

#include "core/npy.hpp"

namespace natlab::npz {

struct Archive {
  std::map<std::string, npy::Array> arrays;         // member "name.npy" -> array "name"
  std::map<std::string, std::string> text_members;  // e.g. "meta.json" -> contents
};

// compress: deflate members (smaller files, slower to write); numpy reads both.
void save(const std::string& path, const Archive& archive, bool compress);
Archive load(const std::string& path);

}  // namespace natlab::npz
