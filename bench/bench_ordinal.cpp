// Timing of the ordinal mixed model (analysis/ordinal_model.hpp) beside R's ordinal::clmm on the
// same data in the same run: simulated studies of 10 and 200 participants x 135 ratings (3
// categories x 15 stimuli x 3 repetitions, ratings 1-5 from a latent logistic model with
// participant SD 0.8 and stimulus SD 0.5). Each fits the model with and without category (what
// natlab analyze reports: the likelihood-ratio test needs both). R runs when Rscript and the
// ordinal package are installed (Debian: r-cran-ordinal). Prints one line per data set and program.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "analysis/ordinal_model.hpp"
#include "analysis/ratings.hpp"

namespace an = natlab::analysis;
using Clock = std::chrono::steady_clock;

namespace {

std::string write_study(const std::filesystem::path& dir, int participants, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> uniform(0, 1);
  const char* cats[] = {"Bln", "Gen", "Orig"};
  const double effect[] = {0.0, -1.0, 0.4}, cuts[] = {-2.0, -0.7, 0.5, 1.8};
  std::vector<double> a(participants), b(45);
  for (double& x : a) x = 0.8 * normal(rng);
  for (double& x : b) x = 0.5 * normal(rng);
  const auto path = dir / ("clmm-bench-" + std::to_string(participants) + ".tsv");
  std::ofstream out(path);
  out << "participant\tstimulus\tcategory\trating\n";
  for (int p = 0; p < participants; ++p)
    for (int s = 0; s < 45; ++s)
      for (int r = 0; r < 3; ++r) {
        const double u = uniform(rng), ystar = effect[s / 15] + a[p] + b[s] + std::log(u / (1 - u));
        int v = 1;
        for (double c : cuts) v += ystar > c;
        char line[96];
        std::snprintf(line, sizeof line, "sub-%03d\t%s_%02d\t%s\t%d\n", p + 1, cats[s / 15],
                      s % 15 + 1, cats[s / 15], v);
        out << line;
      }
  return path.string();
}

bool have_r_ordinal() {
  return std::system(
             "Rscript -e 'suppressPackageStartupMessages(library(ordinal))' >/dev/null 2>&1") == 0;
}

}  // namespace

int main() {
  const auto dir = std::filesystem::temp_directory_path() / "natlab-bench-ordinal";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const bool r = have_r_ordinal();
  for (int participants : {10, 200}) {
    const std::string file = write_study(dir, participants, 7);
    const an::RatingTable table = an::read_ratings({file});
    double best = 1e30, ll = 0;
    const int runs = participants <= 10 ? 5 : 3;
    for (int i = 0; i < runs; ++i) {
      const auto t0 = Clock::now();
      const an::OrdinalAnalysis o = an::analyze_ordinal(table, {"Bln", "Gen", "Orig"});
      best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
      ll = o.fit.log_likelihood;
    }
    std::printf(
        "clmm %3d x 135 ratings: natlab %.3f s (best of %d; model and null model), logLik %.6f\n",
        participants, best, runs, ll);
    std::fflush(stdout);
    if (!r) {
      std::printf(
          "clmm %3d x 135 ratings: R not run (needs Rscript with the ordinal package: apt-get "
          "install r-cran-ordinal)\n",
          participants);
      continue;
    }
    const std::string cmd =
        "Rscript -e 'suppressPackageStartupMessages(library(ordinal)); d <- read.delim(\"" + file +
        "\"); d$category <- factor(d$category); "
        "t <- system.time({m <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | "
        "stimulus), data = d); "
        "m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = "
        "d)})[[\"elapsed\"]]; "
        "cat(sprintf(\"clmm %3d x 135 ratings: R     %.3f s (ordinal %s, R %s; model and null "
        "model), logLik %.6f\\n\", " +
        std::to_string(participants) +
        "L, t, packageVersion(\"ordinal\"), getRversion(), as.numeric(logLik(m))))' 2>/dev/null";
    if (std::system(cmd.c_str()) != 0)
      std::printf("clmm %3d x 135 ratings: R failed\n", participants);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
