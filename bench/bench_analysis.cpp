// Timing of the analysis: ptukey/qtukey call cost, and `natlab analyze`'s work (read, statistics,
// report with figure) on a simulated study of 10 participants x 135 ratings (3 categories x 15
// stimuli x 3 repetitions). Prints one figure per line.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "analysis/ratings.hpp"
#include "analysis/report.hpp"
#include "analysis/studentized_range.hpp"
#include "analysis/study.hpp"

namespace an = natlab::analysis;
using Clock = std::chrono::steady_clock;

template <class F>
double ms_per_call(F&& f, int n) {
  auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) f(i);
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / n;
}

int main() {
  volatile double sink = 0;
  std::printf("ptukey(3.5, 3, 27)            %.3f ms/call\n",
              ms_per_call([&](int i) { sink = an::ptukey(3.5 + 1e-3 * i, 3, 27); }, 50));
  std::printf("ptukey(3.5, 3, 27, upper)     %.3f ms/call\n",
              ms_per_call([&](int i) { sink = an::ptukey(3.5 + 1e-3 * i, 3, 27, false); }, 50));
  std::printf("ptukey(4.5, 10, 1347, upper)  %.3f ms/call\n",
              ms_per_call([&](int i) { sink = an::ptukey(4.5 + 1e-3 * i, 10, 1347, false); }, 20));
  std::printf(
      "ptukey(3.5, 3, inf)           %.3f ms/call\n",
      ms_per_call([&](int i) { sink = an::ptukey(3.5 + 1e-3 * i, 3, an::infinite_df); }, 500));
  std::printf("qtukey(0.95, 3, 1347)         %.3f ms/call\n",
              ms_per_call([&](int i) { sink = an::qtukey(0.95 - 1e-4 * i, 3, 1347); }, 5));

  // A simulated study in the study app's layout.
  const auto dir = std::filesystem::temp_directory_path() / "natlab-bench-analysis";
  std::filesystem::remove_all(dir);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 1);
  const char* cats[] = {"Gen", "Orig", "Bln"};
  const double means[] = {2.4, 3.4, 3.2};
  for (int p = 1; p <= 10; ++p) {
    char id[16];
    std::snprintf(id, sizeof id, "sub-%02d", p);
    auto beh = dir / id / "beh";
    std::filesystem::create_directories(beh);
    std::ofstream out(beh / (std::string(id) + "_task-naturalness_beh.tsv"));
    out << "participant\tsession\ttrial\tblock\tstimulus\tcategory\trepetition\trating\tresponse_"
           "time_ms\n";
    int trial = 0;
    for (int rep = 1; rep <= 3; ++rep)
      for (int c = 0; c < 3; ++c)
        for (int s = 1; s <= 15; ++s) {
          int r = static_cast<int>(std::lround(means[c] + noise(rng)));
          r = std::min(5, std::max(1, r));
          ++trial;
          out << id << "\t1\t" << trial << "\t" << rep << "\t" << cats[c] << "_" << s << "\t"
              << cats[c] << "\t" << rep << "\t" << r << "\t" << 800 + trial << "\n";
        }
  }
  const auto out_dir = dir / "report";
  auto t0 = Clock::now();
  const an::RatingTable table = an::read_ratings({dir.string()});
  auto t1 = Clock::now();
  const an::StudyResults res = an::analyze_study(table, an::StudyConfig{});
  auto t2 = Clock::now();
  an::write_report(res, out_dir);
  auto t3 = Clock::now();
  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::printf(
      "analyze 10 x 135 ratings: read %.1f ms, statistics %.1f ms, report+figure %.1f ms, total "
      "%.1f ms\n",
      ms(t0, t1), ms(t1, t2), ms(t2, t3), ms(t0, t3));
  std::filesystem::remove_all(dir);
  return sink > 2 ? 1 : 0;
}
