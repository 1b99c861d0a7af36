// Timing of `natlab stimuli check` (stimuli/stimulus_check.hpp) on stimulus sets of 45 and 600
// stimuli written from real clips of the shipped dataset (a third Orig, a third Gen with bones
// that change length, a third Bln blends), end to end: reading the set, the features, the three
// pairs' tests and the control (the dataset read, 150 clips decoded per group at most).
// Goal: seconds for 45, under a minute for 600.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>

#include "bench_support.hpp"
#include "motion/dataset.hpp"
#include "motion/motion_io.hpp"
#include "motion/representation.hpp"
#include "motion/skeleton.hpp"
#include "stimuli/stimulus_check.hpp"

namespace {

using Clock = std::chrono::steady_clock;
const std::string kDataset = std::string(NATLAB_SOURCE_DIR) + "/data/bandai-namco.npz";

natlab::Motion blend(const natlab::Motion& a, const natlab::Motion& b) {
  natlab::Motion m = a;
  for (std::size_t i = 0; i < m.xyz.size(); ++i) m.xyz[i] = 0.5f * (a.xyz[i] + b.xyz[i]);
  return m;
}

natlab::Motion stretch_bones(const natlab::Motion& m, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0, 0.02);
  const auto& parents = natlab::standard_skeleton().parents;
  natlab::Motion out = m;
  for (int f = 0; f < m.frames; ++f)
    for (int j = 1; j < m.joints; ++j) {
      const int p = parents[static_cast<std::size_t>(j)];
      out.set(f, j, out.position(f, p) + (m.position(f, j) - m.position(f, p)) * (1 + z(rng)));
    }
  return out;
}

void write_set(const std::filesystem::path& dir, const std::vector<natlab::Motion>& clips,
               int per_category) {
  std::mt19937_64 rng(1);
  nlohmann::json list = nlohmann::json::array();
  auto add = [&](const std::string& id, const char* category, const natlab::Motion& m) {
    natlab::save_motion_npy((dir / (id + ".npy")).string(), m);
    list.push_back({{"id", id},
                    {"category", category},
                    {"file", id + ".npy"},
                    {"video", id + ".mp4"},
                    {"frames", m.frames}});
  };
  const std::size_t n = clips.size();
  for (int i = 0; i < per_category; ++i) {
    const auto k = static_cast<std::size_t>(i);
    add("o" + std::to_string(i), "Orig", clips[k % n]);
    add("g" + std::to_string(i), "Gen", stretch_bones(clips[(k + 7) % n], rng));
    add("b" + std::to_string(i), "Bln", blend(clips[k % n], clips[(k + 1) % n]));
  }
  const nlohmann::json m = {{"format", "natlab-stimulus-set"},
                            {"version", 1},
                            {"fps", 60},
                            {"dataset", kDataset},
                            {"stimuli", list}};
  std::ofstream(dir / "manifest.json") << m.dump(1);
}

}  // namespace

int main() {
  const natlab::Dataset ds = natlab::load_dataset(kDataset);
  std::vector<natlab::Motion> clips;
  for (int i : ds.indices(true))
    if (!ds.provenance[static_cast<std::size_t>(i)].padded)
      clips.push_back(natlab::decode_motion(ds.clip(i), ds.window, ds.fps, {}));
  for (int total : {45, 600}) {
    natlab::bench::ScratchDir dir("natlab-bench-stimulus-check");
    write_set(dir.path, clips, total / 3);
    for (bool control : {false, true}) {
      natlab::StimulusCheckOptions o;
      o.control = control;
      const auto t0 = Clock::now();
      const nlohmann::json check = natlab::check_stimulus_set(dir.path.string(), o);
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      std::printf("stimuli check, %3d stimuli (240 frames), %s: %6.2f s (Gen-Orig AUC %.2f)\n",
                  total, control ? "with the control" : "no control      ", s,
                  check.at("pairs")[0].at("auc").get<double>());
    }
  }
}
