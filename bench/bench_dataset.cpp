// Size and load time of the default dataset (data/bandai-namco.npz) in format version 2 (integer
// codes) and version 1 (float32 clips, written here to a temporary file from the same data):
// tests, train, evaluate and stimuli build load it, so its load time is paid many times.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <vector>

#include "motion/dataset.hpp"

using namespace natlab;
using Clock = std::chrono::steady_clock;

namespace {

struct Timing {
  double wall = 0, cpu = 0;  // seconds, medians
};

template <class F>
Timing median_of(int runs, F&& f) {
  std::vector<double> wall, cpu;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    f();
    cpu.push_back(static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  std::sort(wall.begin(), wall.end());
  std::sort(cpu.begin(), cpu.end());
  return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

}  // namespace

int main() {
  namespace fs = std::filesystem;
  const std::string path = std::string(NATLAB_SOURCE_DIR) + "/data/bandai-namco.npz";
  const Dataset ds = load_dataset(path);
  std::printf("%s: %d clips, format version %d, fingerprint %s\n", path.c_str(), ds.size(),
              ds.file_version, ds.fingerprint().c_str());
  const fs::path tmp = fs::temp_directory_path() / ("bench-dataset-" + std::to_string(getpid()));
  fs::create_directories(tmp);
  std::printf("%-10s %9s %22s %22s\n", "format", "size", "load (median of 5)", "save (deflate 9)");
  for (int version : {2, 1}) {
    const std::string file = (tmp / ("v" + std::to_string(version) + ".npz")).string();
    const Timing save = median_of(1, [&] { save_dataset(file, ds, true, version); });
    Dataset back;
    const Timing load = median_of(5, [&] { back = load_dataset(file); });
    if (back.fingerprint() != ds.fingerprint()) {
      std::fprintf(stderr, "%s does not read back as %s\n", file.c_str(), path.c_str());
      return 1;
    }
    std::printf("version %d %7.1f MB   %6.2f s (%5.2f s CPU)   %6.2f s (%5.2f s CPU)\n", version,
                static_cast<double>(fs::file_size(file)) / 1e6, load.wall, load.cpu, save.wall,
                save.cpu);
  }
  fs::remove_all(tmp);
}
