#pragma once
// Power of a planned naturalness study by simulation: the design (levels, stimuli per level,
// repetitions, the rating scale) and the assumed effects (a mean rating per level, SDs of
// participants, stimuli and residual noise) in; for each number of participants, the share of
// simulated studies in which each analysis finds the effect, out.
//
// A simulated rating is  mean[level] + a[participant] + b[stimulus] + e,  a, b, e normal with
// the given SDs, rounded to the nearest whole number and clamped to the scale (or left
// continuous). Each study is then analysed as `natlab analyze` does:
//   anova  the one-way ANOVA on single ratings (the thesis's), significant at p < alpha;
//   tukey  Tukey's HSD, per pair (p adj < alpha, i.e. q > qtukey(1 - alpha, k, df));
//   clmm   the ordinal mixed model's likelihood-ratio test of the levels (ordinal_model.hpp);
//   lmm    the linear mixed model's F test of the levels, Satterthwaite df (mixed_model.hpp).
// Every simulation draws from its own generator (splitmix64 of seed, participants, index), so
// the result does not depend on the number of threads.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace natlab::analysis {

struct PowerDesign {
  std::vector<std::string> levels;  // e.g. Bln, Gen, Orig
  std::vector<int> stimuli;         // per level
  int repetitions = 3;              // ratings of each stimulus by each participant
  int scale_min = 1, scale_max = 5;
  bool discrete = true;   // round and clamp to the scale, as participants answer
  void validate() const;  // throws natlab::Error naming the problem
};

struct PowerEffects {
  std::vector<double> means;  // mean rating per level (before rounding)
  double sd_participant = 0, sd_stimulus = 0, sd_residual = 1;
  void validate(const PowerDesign& design) const;
};

struct PowerOptions {
  std::vector<int> participants{5, 10, 20, 40};
  long simulations = 1000;
  std::uint64_t seed = 1;
  double alpha = 0.05;
  bool anova = true, tukey = true, clmm = false, lmm = false;
  int threads = 1;
  // Called after each simulated study (from any thread, one at a time) with done, total.
  std::function<void(long, long)> progress;
  void validate() const;
};

struct PowerPoint {
  int participants = 0;
  long n_ratings = 0;  // per simulated study
  double anova = 0;    // share of studies with p < alpha (NaN when not run)
  // The noncentral-F power of the ANOVA, exact when the ratings are continuous and only the
  // residual varies (sd_participant = sd_stimulus = 0); NaN otherwise.
  double anova_exact = 0;
  std::vector<double> tukey;  // per pair, in Tukey's order (1,0), (2,0), ..., (2,1), ...
  double tukey_any = 0;       // share with at least one significant pair
  double clmm = 0;       // share with the likelihood-ratio test at p < alpha (NaN when not run)
  long clmm_failed = 0;  // studies in which the ordinal model could not be fitted (not significant)
  double lmm = 0;  // share with the linear mixed model's F test at p < alpha (NaN when not run)
  long lmm_failed = 0;
};

struct PowerResult {
  PowerDesign design;
  PowerEffects effects;
  PowerOptions options;
  std::vector<std::pair<std::size_t, std::size_t>>
      pairs;  // (a, b) level indices of PowerPoint::tukey
  std::vector<PowerPoint> points;
  std::vector<std::string> notes;
};

PowerResult simulate_power(const PowerDesign& design, const PowerEffects& effects,
                           const PowerOptions& options);

// Power of the one-way ANOVA with groups of n[i] normal observations of mean means[i] and
// common SD sd: P(F > F_crit) under the noncentral F with lambda = sum n_i (mu_i - mu)^2 / sd^2
// (Boost.Math non_central_f).
double anova_power(const std::vector<long>& n, const std::vector<double>& means, double sd,
                   double alpha);

// Monte Carlo standard error of a simulated share p from n studies: sqrt(p (1 - p) / n).
double power_mc_se(double p, long n);

// results.json (format natlab-power-results, version 1), power.csv and the figure.
inline constexpr const char* power_format = "natlab-power-results";
inline constexpr int power_version = 1;
nlohmann::json to_json(const PowerResult& r);
// Writes power.json, power.csv, power.svg and power.png into dir (created if needed); returns the paths.
std::vector<std::string> write_power_report(const PowerResult& r, const std::string& dir);

}  // namespace natlab::analysis
