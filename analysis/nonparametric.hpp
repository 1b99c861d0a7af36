#pragma once
// Rank tests for ordinal (Likert) data, with the tie corrections of R's kruskal.test and
// friedman.test; p-values from the chi-squared approximation, as R gives them.
#include "analysis/anova.hpp"
#include "analysis/repeated_measures.hpp"

namespace natlab::analysis {

struct RankTest {
  double statistic = 0;  // Kruskal-Wallis H or Friedman chi-squared
  double df = 0;
  double p = 0;
};

RankTest kruskal_wallis(const Groups& groups);
RankTest friedman(const SubjectTable& y);

// Mid-ranks (1-based, ties get their average rank) and the tie term sum(t^3 - t).
std::vector<double> mid_ranks(const std::vector<double>& x, double* tie_term = nullptr);

}  // namespace natlab::analysis
