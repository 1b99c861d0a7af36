// Resampling to 60 fps, measured on the motion the pipeline makes (retargeted joint positions):
//  1. a 60 fps take (the CMU fixture) cut to every other frame (30 fps) and brought back to
//     60 fps by each interpolant: the odd/even-frame acceleration ratio of the result against
//     that of the real 60 fps take, and for linear and cubic, which keep the source frames, the
//     error against the frames that were left out (Lanczos's frames lie half a frame later,
//     between the real ones, so it has no such pairs);
//  2. the Bandai takes (30 fps): the odd/even ratio at 60 fps and the joint-velocity power per
//     band, at 60 fps against the same takes at their native 30 fps (up to 15 Hz, as shares of
//     the native total; the 15–30 Hz row is what the interpolant adds above the source's Nyquist).
// Uses ../shared/data when present, else the repository's fixtures.
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "motion/bvh.hpp"
#include "motion/dataset_builder.hpp"
#include "motion/kinematics.hpp"
#include "motion/resample.hpp"
#include "motion/retarget.hpp"

using namespace natlab;

namespace {

constexpr Interpolation kMethods[] = {Interpolation::linear, Interpolation::cubic,
                                      Interpolation::lanczos};

Motion standard_motion(const std::string& path, const JointMap* map = nullptr) {
  BvhClip clip = load_bvh(path);
  Skeleton skel = clip.skeleton();
  return retarget(forward_kinematics(clip), skel, map ? *map : *detect_joint_map(skel), path);
}

Motion every_other_frame(const Motion& m) {
  Motion out(m.fps / 2, (m.frames + 1) / 2, m.joints);
  for (int f = 0; f < out.frames; ++f)
    for (int j = 0; j < m.joints; ++j) out.set(f, j, m.position(2 * f, j));
  return out;
}

// Mean |second difference| over odd frames / over even frames (all joints and axes).
double odd_even_ratio(const Motion& m) {
  double sum[2] = {0, 0};
  for (int f = 1; f + 1 < m.frames; ++f)
    for (int j = 0; j < m.joints; ++j)
      sum[f % 2] += (m.position(f - 1, j) + m.position(f + 1, j) - m.position(f, j) * 2).norm();
  return sum[0] > 0 ? sum[1] / sum[0] : 0;
}

// Joint-velocity power (m²/s², summed over joints and axes) in the bands [edges[i], edges[i+1]).
std::vector<double> band_power(const Motion& m, const std::vector<double>& edges) {
  std::vector<double> power(edges.size() - 1, 0.0);
  const int n = m.frames - 1;
  if (n < 4) return power;
  for (int j = 0; j < m.joints; ++j)
    for (int c = 0; c < 3; ++c) {
      std::vector<double> v(static_cast<std::size_t>(n));
      double mean = 0;
      for (int f = 0; f < n; ++f)
        mean += v[static_cast<std::size_t>(f)] = (m.at(f + 1, j)[c] - m.at(f, j)[c]) * m.fps;
      mean /= n;
      for (int k = 1; k <= n / 2; ++k) {  // DFT bin k: k·fps/n Hz (O(n²), fine for a bench)
        std::complex<double> s = 0;
        for (int f = 0; f < n; ++f)
          s += (v[static_cast<std::size_t>(f)] - mean) * std::polar(1.0, -2 * M_PI * k * f / n);
        const double hz = k * m.fps / n, p = std::norm(s) / (double(n) * n);
        for (std::size_t b = 0; b + 1 < edges.size(); ++b)
          if (hz >= edges[b] && hz < edges[b + 1]) power[b] += p;
      }
    }
  return power;
}

void against_real_60fps(const std::string& path, const std::string& map_path) {
  const JointMap map = load_joint_map(map_path);
  const Motion real = standard_motion(path, &map);
  const Motion half = every_other_frame(real);
  std::printf("%s: %d frames at %.0f fps, cut to %d at %.0f fps and brought back\n", path.c_str(),
              real.frames, real.fps, half.frames, half.fps);
  std::printf("  %-8s %14s %14s %16s\n", "method", "mean error mm", "max error mm",
              "odd/even ratio");
  std::printf("  %-8s %14s %14s %16.3f\n", "real", "-", "-", odd_even_ratio(real));
  for (Interpolation method : kMethods) {
    const Motion back = resample(half, real.fps, method);
    if (method == Interpolation::lanczos) {  // its frames lie between the real ones: no pair
      std::printf("  %-8s %14s %14s %16.3f\n", interpolation_name(method), "(between)", "(between)",
                  odd_even_ratio(back));
      continue;
    }
    double sum = 0, worst = 0;
    long count = 0;
    for (int f = 1; f < std::min(back.frames, real.frames); f += 2)  // the frames left out
      for (int j = 0; j < real.joints; ++j) {
        const double e = (back.position(f, j) - real.position(f, j)).norm() * 1000;
        sum += e, worst = std::max(worst, e), ++count;
      }
    std::printf("  %-8s %14.3f %14.3f %16.3f\n", interpolation_name(method), sum / count, worst,
                odd_even_ratio(back));
  }
}

void bandai_spectra(const std::string& root) {
  // At most 40 takes, evenly spread, their first 8 s: the spectrum is a plain O(n²) DFT.
  const std::vector<std::string> all = collect_bvh_files({root});
  std::vector<std::string> files;
  for (std::size_t k = 0; k < std::min<std::size_t>(40, all.size()); ++k)
    files.push_back(all[k * all.size() / std::min<std::size_t>(40, all.size())]);
  const std::vector<double> edges = {0, 2, 4, 8, 15, 30.01};
  std::vector<Motion> native;
  for (const auto& f : files) {
    Motion m = standard_motion(f);
    const int keep = std::min(m.frames, static_cast<int>(8 * m.fps));
    m.frames = keep;
    m.xyz.resize(static_cast<std::size_t>(keep) * m.joints * 3);
    native.push_back(std::move(m));
  }
  std::printf("\n%zu takes from %s at %.0f fps, resampled to 60 fps\n", files.size(), root.c_str(),
              native.front().fps);
  std::vector<double> base(edges.size() - 1, 0.0);
  for (const auto& m : native) {
    auto p = band_power(m, edges);
    for (std::size_t b = 0; b < p.size(); ++b) base[b] += p[b];
  }
  double total = 0;
  for (double p : base) total += p;
  std::printf("  %-8s %9s", "method", "odd/even");
  for (std::size_t b = 0; b + 1 < edges.size(); ++b)
    std::printf("  %2.0f-%2.0f Hz", edges[b], std::floor(edges[b + 1]));
  std::printf("   (velocity power, share of the native total)\n  %-8s %9s", "native", "-");
  for (double p : base) std::printf(" %9.4f", p / total);
  std::printf("\n");
  for (Interpolation method : kMethods) {
    std::vector<double> power(base.size(), 0.0);
    double ratio = 0;
    auto t0 = std::chrono::steady_clock::now();
    std::vector<Motion> out;
    for (const auto& m : native) out.push_back(resample(m, 60.0, method));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& m : out) {
      ratio += odd_even_ratio(m) / static_cast<double>(out.size());
      auto p = band_power(m, edges);
      for (std::size_t b = 0; b < p.size(); ++b) power[b] += p[b];
    }
    std::printf("  %-8s %9.3f", interpolation_name(method), ratio);
    for (double p : power) std::printf(" %9.4f", p / total);
    std::printf("   resample %.3f s\n", seconds);
  }
}

}  // namespace

int main() {
  const std::string src = NATLAB_SOURCE_DIR;
  against_real_60fps(src + "/tests/data/bvh/cmu-cc-rig/002_03.bvh",
                     src + "/tests/data/bvh/cmu-cc-rig/cc-rig.toml");
  const std::string shared = src + "/../shared/data/bandai-namco/dataset-1";
  bandai_spectra(std::filesystem::is_directory(shared) ? shared
                                                       : src + "/tests/data/bvh/bandai-namco");
  return 0;
}
