// Timing of the ordinal mixed model (analysis/ordinal_model.hpp) beside R's ordinal::clmm on the
// same data in the same run: simulated studies of 10 and 200 participants x 135 ratings (3
// categories x 15 stimuli x 3 repetitions, ratings 1-5 from a latent logistic model with
// participant SD 0.8 and stimulus SD 0.5). Each fits the model with and without category (what
// natlab analyze reports: the likelihood-ratio test needs both). R runs when Rscript and the
// ordinal package are installed (Debian: r-cran-ordinal). Prints one line per data set and program.
#include <cmath>
#include <cstdio>
#include <string>

#include "analysis/ordinal_model.hpp"
#include "analysis/ratings.hpp"
#include "bench_support.hpp"

namespace an = natlab::analysis;
namespace bench = natlab::bench;

int main() {
  const bench::ScratchDir dir("natlab-bench-ordinal");
  const bool r = bench::have_r("library(ordinal)");
  for (int participants : {10, 200}) {
    // Latent logistic model: participant SD 0.8, stimulus SD 0.5, cut into 1..5.
    const std::string file = bench::write_study(
        dir.path / ("clmm-bench-" + std::to_string(participants) + ".tsv"), participants, 7,
        {0.8, 0.5, false, false}, [](int category, double a, double b, bench::Random& random) {
          const double effect[] = {0.0, -1.0, 0.4}, cuts[] = {-2.0, -0.7, 0.5, 1.8};
          const double u = random.uniform(),
                       ystar = effect[category] + a + b + std::log(u / (1 - u));
          int v = 1;
          for (double c : cuts) v += ystar > c;
          return v;
        });
    const an::RatingTable table = an::read_ratings({file});
    const std::string label = bench::label("clmm", participants);
    double ll = 0;
    const int runs = participants <= 10 ? 5 : 3;
    const double best = bench::best_of(runs, [&] {
      ll = an::analyze_ordinal(table, {"Bln", "Gen", "Orig"}).fit.log_likelihood;
    });
    std::printf("%s: natlab %.3f s (best of %d; model and null model), logLik %.6f\n",
                label.c_str(), best, runs, ll);
    std::fflush(stdout);
    bench::run_r(r, label,
                 "suppressPackageStartupMessages(library(ordinal)); d <- read.delim(\"" + file +
                     "\"); d$category <- factor(d$category); "
                     "t <- system.time({m <- clmm(ordered(rating) ~ category + (1 | participant) + "
                     "(1 | stimulus), data = d); "
                     "m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = "
                     "d)})[[\"elapsed\"]]; "
                     "cat(sprintf(\"%s: R     %.3f s (ordinal %s, R %s; model and null model), "
                     "logLik %.6f\\n\", \"" +
                     label +
                     "\", t, packageVersion(\"ordinal\"), getRversion(), "
                     "as.numeric(logLik(m))))",
                 "Rscript with the ordinal package: apt-get install r-cran-ordinal");
  }
  return 0;
}
