#pragma once
// One-way ANOVA and Tukey's HSD (Tukey-Kramer for unequal group sizes), as R's aov + TukeyHSD.
#include <string>
#include <vector>

namespace natlab::analysis {

using Groups = std::vector<std::vector<double>>;  // observations per level, in level order

struct OneWayAnova {
  double ss_between = 0, ss_within = 0, ss_total = 0;
  double df_between = 0, df_within = 0, df_total = 0;
  double ms_between = 0, ms_within = 0;
  double f = 0, p = 0;       // p = P(F > f), from Boost.Math's F distribution via complement
  double eta_squared = 0;    // SS_between / SS_total
  double omega_squared = 0;  // (SS_between - df_between MS_within) / (SS_total + MS_within)
};

// Needs >= 2 groups, each non-empty, and more observations than groups. Throws natlab::Error.
OneWayAnova one_way_anova(const Groups& groups);

struct TukeyPair {
  std::size_t a = 0, b = 0;  // level indices, a > b (R's "a-b" row)
  double diff = 0;           // mean(a) - mean(b)
  double lwr = 0, upr = 0;   // simultaneous confidence interval of diff
  double p_adj = 0;          // P(Q > q) for the studentized range with k groups
  double se = 0;             // sqrt(MS_within / 2 * (1/n_a + 1/n_b))
  double q = 0;              // |diff| / se
};

struct TukeyHsd {
  double conf_level = 0.95;
  double q_crit = 0;             // qtukey(conf_level, k, df_within)
  std::vector<TukeyPair> pairs;  // R's order: (1,0), (2,0), ..., (k-1,0), (2,1), ...
};

TukeyHsd tukey_hsd(const Groups& groups, const OneWayAnova& anova, double conf_level = 0.95);

}  // namespace natlab::analysis
