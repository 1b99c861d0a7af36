#include "core/paths.hpp"

#include <cstdlib>
#include <filesystem>

#include "core/build_info.hpp"

namespace natlab::paths {

std::string home() {
  if (const char* env = std::getenv("NATLAB_HOME"); env && *env) return env;
  return build_info::source_dir;
}

std::string default_dataset() { return home() + "/data/bandai-namco.npz"; }
std::string default_model() { return home() + "/models/default.pt"; }

std::string shared_data() {
  if (const char* env = std::getenv("NATLAB_SHARED_DATA"); env && *env) return env;
  auto p = std::filesystem::path(home()).parent_path() / "shared" / "data";
  return std::filesystem::is_directory(p) ? p.string() : std::string();
}

}  // namespace natlab::paths
