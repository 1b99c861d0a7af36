// Timing of the linear mixed model (analysis/mixed_model.hpp) beside R's lme4::lmer (and lmerTest's
// anova, emmeans' pairs) on the same data in the same run: simulated studies of 10 and 200
// participants x 135 ratings (3 categories x 15 stimuli x 3 repetitions, ratings 1-5 rounded from
// a normal model with participant SD 0.5, stimulus SD 0.4, residual SD 0.9). natlab's figure is
// the whole of what natlab analyze reports (REML fit, Satterthwaite F test and df of every
// coefficient, mean and pair, Tukey's p); R's are the lmer fit alone and the fit with anova(m)
// and emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"). R runs when Rscript with lme4,
// lmerTest and emmeans is installed (Debian: r-cran-lme4 r-cran-lmertest r-cran-emmeans).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "analysis/mixed_model.hpp"
#include "analysis/ratings.hpp"

namespace an = natlab::analysis;
using Clock = std::chrono::steady_clock;

namespace {

std::string write_study(const std::filesystem::path& dir, int participants, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  const char* cats[] = {"Bln", "Gen", "Orig"};
  const double means[] = {3.2, 2.4, 3.5};
  std::vector<double> a(participants), b(45);
  for (double& x : a) x = 0.5 * normal(rng);
  for (double& x : b) x = 0.4 * normal(rng);
  const auto path = dir / ("lmm-bench-" + std::to_string(participants) + ".tsv");
  std::ofstream out(path);
  out << "participant\tstimulus\tcategory\trepetition\trating\n";
  for (int p = 0; p < participants; ++p)
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 45; ++s) {
        const double v = std::min(
            5.0, std::max(1.0, std::round(means[s / 15] + a[p] + b[s] + 0.9 * normal(rng))));
        char line[96];
        std::snprintf(line, sizeof line, "sub-%03d\t%s_%02d\t%s\t%d\t%d\n", p + 1, cats[s / 15],
                      s % 15 + 1, cats[s / 15], r + 1, static_cast<int>(v));
        out << line;
      }
  return path.string();
}

bool have_r() {
  return std::system(
             "Rscript -e 'suppressPackageStartupMessages({library(lmerTest); library(emmeans)})' "
             ">/dev/null 2>&1") == 0;
}

}  // namespace

int main() {
  const auto dir = std::filesystem::temp_directory_path() / "natlab-bench-lmm";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const bool r = have_r();
  for (bool slopes : {false, true})
    for (int participants : {10, 200}) {
      const std::string file = write_study(dir, participants, 7);
      const an::RatingTable table = an::read_ratings({file});
      an::LmmOptions o;
      o.random_slopes = slopes;
      const char* what = slopes ? "lmm slopes" : "lmm       ";
      double best = 1e30, reml = 0, ddf = 0;
      const int runs = participants <= 10 ? 5 : 3;
      for (int i = 0; i < runs; ++i) {
        const auto t0 = Clock::now();
        const an::LinearMixedModel m = an::fit_lmm(table, {"Bln", "Gen", "Orig"}, o);
        best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
        reml = m.reml;
        ddf = m.anova.den_df;
      }
      std::printf(
          "%s %3d x 135 ratings: natlab %.3f s (best of %d; fit, F test, df of every contrast, "
          "Tukey), REML %.6f, F ddf %.4f\n",
          what, participants, best, runs, reml, ddf);
      std::fflush(stdout);
      if (!r) {
        std::printf(
            "%s %3d x 135 ratings: R not run (needs Rscript with lme4, lmerTest, emmeans: apt-get "
            "install r-cran-lmertest "
            "r-cran-emmeans)\n",
            what, participants);
        continue;
      }
      const std::string formula =
          slopes ? "rating ~ category + (1 + category | participant) + (1 | stimulus)"
                 : "rating ~ category + (1 | participant) + (1 | stimulus)";
      const std::string cmd =
          "Rscript -e 'suppressPackageStartupMessages({library(lmerTest); library(emmeans)}); d <- "
          "read.delim(\"" +
          file + "\"); d$category <- factor(d$category); f <- " + formula +
          "; t1 <- system.time(m1 <- lme4::lmer(f, data = d))[[\"elapsed\"]]; "
          "t2 <- system.time({m <- lmerTest::lmer(f, data = d); a <- anova(m); "
          "e <- summary(emmeans(m, pairwise ~ category, lmer.df = \"satterthwaite\", "
          "lmerTest.limit = 1e6)$contrasts)})[[\"elapsed\"]]; "
          "cat(sprintf(\"%s %3d x 135 ratings: R      %.3f s (lmer alone), %.3f s (with anova and "
          "emmeans; lme4 %s, R %s), REML %.6f, "
          "F ddf %.4f\\n\", \"" +
          std::string(what) + "\", " + std::to_string(participants) +
          "L, t1, t2, packageVersion(\"lme4\"), getRversion(), REMLcrit(m), a$DenDF))' 2>/dev/null";
      if (std::system(cmd.c_str()) != 0)
        std::printf("%s %3d x 135 ratings: R failed\n", what, participants);
    }
  std::filesystem::remove_all(dir);
  return 0;
}
