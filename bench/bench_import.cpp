// Throughput of the motion pipeline: BVH parse, forward kinematics, retarget + resample to
// 60 fps, and encoding to the D = 66 representation, in source frames per second, on one
// core; then the whole parallel `dataset build`. Uses ../shared/data when present, else the
// repository's fixtures.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "motion/dataset_builder.hpp"
#include "motion/bvh.hpp"
#include "motion/kinematics.hpp"
#include "motion/representation.hpp"
#include "motion/resample.hpp"

using namespace natlab;
using Clock = std::chrono::steady_clock;

int main() {
  std::string shared = std::string(NATLAB_SOURCE_DIR) + "/../shared/data/bandai-namco";
  std::string root = std::filesystem::is_directory(shared)
                         ? shared
                         : std::string(NATLAB_SOURCE_DIR) + "/tests/data/bvh/bandai-namco";
  std::vector<std::string> files = collect_bvh_files({root});
  std::vector<std::string> texts;
  std::size_t bytes = 0;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    texts.push_back(ss.str());
    bytes += texts.back().size();
  }
  std::printf("input: %zu takes, %.1f MB of BVH from %s\n", files.size(), bytes / 1e6,
              root.c_str());

  double t_parse = 0, t_fk = 0, t_retarget = 0, t_encode = 0;
  long source_frames = 0, frames60 = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    auto t0 = Clock::now();
    BvhClip clip = parse_bvh(texts[i], files[i]);
    auto t1 = Clock::now();
    Motion global = forward_kinematics(clip);
    auto t2 = Clock::now();
    Skeleton skel = clip.skeleton();
    Motion standard = resample(retarget(global, skel, *detect_joint_map(skel), files[i]), 60.0);
    auto t3 = Clock::now();
    EncodedMotion enc = encode_motion(standard);
    auto t4 = Clock::now();
    t_parse += std::chrono::duration<double>(t1 - t0).count();
    t_fk += std::chrono::duration<double>(t2 - t1).count();
    t_retarget += std::chrono::duration<double>(t3 - t2).count();
    t_encode += std::chrono::duration<double>(t4 - t3).count();
    source_frames += clip.frames;
    frames60 += enc.count();
  }
  double total = t_parse + t_fk + t_retarget + t_encode;
  std::printf("one core, %ld source frames (%ld at 60 fps):\n", source_frames, frames60);
  std::printf("  parse BVH            %8.3f s  %10.0f frames/s  %6.1f MB/s\n", t_parse,
              source_frames / t_parse, bytes / 1e6 / t_parse);
  std::printf("  forward kinematics   %8.3f s  %10.0f frames/s\n", t_fk, source_frames / t_fk);
  std::printf("  retarget + resample  %8.3f s  %10.0f frames/s\n", t_retarget,
              source_frames / t_retarget);
  std::printf("  encode (D = 66)      %8.3f s  %10.0f frames/s (60 fps frames)\n", t_encode,
              frames60 / t_encode);
  std::printf("  whole import path    %8.3f s  %10.0f source frames/s\n", total,
              source_frames / total);

  auto t0 = Clock::now();
  Dataset ds = build_dataset({root}, {});
  double t_build = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf(
      "dataset build (all cores, read + import + window + encode): %.2f s for %d clips, %.0f "
      "source frames/s\n",
      t_build, ds.size(), source_frames / t_build);
  return 0;
}
