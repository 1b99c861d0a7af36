#pragma once
// What the mixed-model benchmarks (bench_lmm, bench_ordinal) share: the simulated study design,
// natlab's best-of-N timing, and running R on the same file in the same run, each line printed
// as "<what> <participants> x 135 ratings: ...".
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace natlab::bench {

// A fresh folder under the temp dir for one benchmark's files, removed by the destructor.
struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& name)
      : path(std::filesystem::temp_directory_path() / name) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

// The random numbers of a simulated study: one engine, one normal distribution (it keeps the
// second value of each pair it draws, so every draw goes through this one).
struct Random {
  std::mt19937_64 engine;
  std::normal_distribution<double> normal{0, 1};
  explicit Random(unsigned seed) : engine(seed) {}
  double gaussian() { return normal(engine); }
  double uniform() { return std::uniform_real_distribution<double>(0, 1)(engine); }
};

// The simulated study of both benchmarks: `participants` x 45 stimuli (Bln_01..15, Gen_01..15,
// Orig_01..15) x 3 repetitions, 135 ratings each. The participant effects (SD `sd_participant`)
// and the stimulus effects (SD `sd_stimulus`) are drawn first, then
// `rating(category, participant effect, stimulus effect, random)` gives each rating 1-5
// (category 0..2). Rows go participant by participant; within one, with `blocks` the 45 stimuli
// once per repetition, else each stimulus's three repetitions in a row. With `repetition_column`
// the file has a repetition column.
struct StudyDesign {
  double sd_participant = 0, sd_stimulus = 0;
  bool blocks = true, repetition_column = true;
};

template <class Rating>
std::string write_study(const std::filesystem::path& path, int participants, unsigned seed,
                        const StudyDesign& design, Rating&& rating) {
  static const char* const cats[] = {"Bln", "Gen", "Orig"};
  Random random(seed);
  std::vector<double> a(participants), b(45);
  for (double& x : a) x = design.sd_participant * random.gaussian();
  for (double& x : b) x = design.sd_stimulus * random.gaussian();
  std::ofstream out(path);
  out << "participant\tstimulus\tcategory" << (design.repetition_column ? "\trepetition" : "")
      << "\trating\n";
  for (int p = 0; p < participants; ++p)
    for (int i = 0; i < 135; ++i) {
      const int s = design.blocks ? i % 45 : i / 3, r = design.blocks ? i / 45 : i % 3;
      const int v = rating(s / 15, a[p], b[s], random);
      char rep[16] = "";
      if (design.repetition_column) std::snprintf(rep, sizeof rep, "\t%d", r + 1);
      char line[96];
      std::snprintf(line, sizeof line, "sub-%03d\t%s_%02d\t%s%s\t%d\n", p + 1, cats[s / 15],
                    s % 15 + 1, cats[s / 15], rep, v);
      out << line;
    }
  return path.string();
}

// The shortest of `runs` runs of `f`, in seconds.
template <class F>
double best_of(int runs, F&& f) {
  double best = 1e30;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// Whether Rscript runs `libraries` (R code such as "library(ordinal)") without an error.
inline bool have_r(const std::string& libraries) {
  return std::system(
             ("Rscript -e 'suppressPackageStartupMessages({" + libraries + "})' >/dev/null 2>&1")
                 .c_str()) == 0;
}

// Runs `r_code` (which prints its own line) with Rscript when `available`, else prints that R was
// not run and what it needs; prints "R failed" when Rscript fails. `label` begins each line.
inline void run_r(bool available, const std::string& label, const std::string& r_code,
                  const std::string& needs) {
  if (!available) {
    std::printf("%s: R not run (needs %s)\n", label.c_str(), needs.c_str());
    return;
  }
  if (std::system(("Rscript -e '" + r_code + "' 2>/dev/null").c_str()) != 0)
    std::printf("%s: R failed\n", label.c_str());
}

// "<what> <participants, 3 wide> x 135 ratings", the start of every line.
inline std::string label(const std::string& what, int participants) {
  char s[64];
  std::snprintf(s, sizeof s, "%s %3d x 135 ratings", what.c_str(), participants);
  return s;
}

}  // namespace natlab::bench
