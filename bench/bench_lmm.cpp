// Timing of the linear mixed model (analysis/mixed_model.hpp) beside R's lme4::lmer (and lmerTest's
// anova, emmeans' pairs) on the same data in the same run: simulated studies of 10 and 200
// participants x 135 ratings (3 categories x 15 stimuli x 3 repetitions, ratings 1-5 rounded from
// a normal model with participant SD 0.5, stimulus SD 0.4, residual SD 0.9). natlab's figure is
// the whole of what natlab analyze reports (REML fit, Satterthwaite F test and df of every
// coefficient, mean and pair, Tukey's p); R's are the lmer fit alone and the fit with anova(m)
// and emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"). R runs when Rscript with lme4,
// lmerTest and emmeans is installed (Debian: r-cran-lme4 r-cran-lmertest r-cran-emmeans).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "analysis/mixed_model.hpp"
#include "analysis/ratings.hpp"
#include "bench_support.hpp"

namespace an = natlab::analysis;
namespace bench = natlab::bench;

int main() {
  const bench::ScratchDir dir("natlab-bench-lmm");
  const bool r = bench::have_r("library(lmerTest); library(emmeans)");
  for (bool slopes : {false, true})
    for (int participants : {10, 200}) {
      // Ratings rounded from a normal model: participant SD 0.5, stimulus SD 0.4, residual 0.9.
      const std::string file = bench::write_study(
          dir.path / ("lmm-bench-" + std::to_string(participants) + ".tsv"), participants, 7,
          {0.5, 0.4, true, true}, [](int category, double a, double b, bench::Random& random) {
            const double means[] = {3.2, 2.4, 3.5};
            return static_cast<int>(std::min(
                5.0, std::max(1.0, std::round(means[category] + a + b + 0.9 * random.gaussian()))));
          });
      const an::RatingTable table = an::read_ratings({file});
      an::LmmOptions o;
      o.random_slopes = slopes;
      const char* what = slopes ? "lmm slopes" : "lmm       ";
      const std::string label = bench::label(what, participants);
      double reml = 0, ddf = 0;
      const int runs = participants <= 10 ? 5 : 3;
      const double best = bench::best_of(runs, [&] {
        const an::LinearMixedModel m = an::fit_lmm(table, {"Bln", "Gen", "Orig"}, o);
        reml = m.reml;
        ddf = m.anova.den_df;
      });
      std::printf(
          "%s: natlab %.3f s (best of %d; fit, F test, df of every contrast, Tukey), REML %.6f, F "
          "ddf %.4f\n",
          label.c_str(), best, runs, reml, ddf);
      std::fflush(stdout);
      const std::string formula =
          slopes ? "rating ~ category + (1 + category | participant) + (1 | stimulus)"
                 : "rating ~ category + (1 | participant) + (1 | stimulus)";
      bench::run_r(
          r, label,
          "suppressPackageStartupMessages({library(lmerTest); library(emmeans)}); d <- "
          "read.delim(\"" +
              file + "\"); d$category <- factor(d$category); f <- " + formula +
              "; t1 <- system.time(m1 <- lme4::lmer(f, data = d))[[\"elapsed\"]]; "
              "t2 <- system.time({m <- lmerTest::lmer(f, data = d); a <- anova(m); "
              "e <- summary(emmeans(m, pairwise ~ category, lmer.df = \"satterthwaite\", "
              "lmerTest.limit = 1e6)$contrasts)})[[\"elapsed\"]]; "
              "cat(sprintf(\"%s: R      %.3f s (lmer alone), %.3f s (with anova and emmeans; lme4 "
              "%s, R %s), REML %.6f, F ddf %.4f\\n\", \"" +
              label + "\", t1, t2, packageVersion(\"lme4\"), getRversion(), REMLcrit(m), a$DenDF))",
          "Rscript with lme4, lmerTest, emmeans: apt-get install r-cran-lmertest r-cran-emmeans");
    }
  return 0;
}
