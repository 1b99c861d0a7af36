#pragma once
// Repeated-measures (within-subject) one-way ANOVA on a subjects x conditions table of means,
// with the Greenhouse-Geisser and Huynh-Feldt corrections, as R's anova.mlm(test = "Spherical").
#include <vector>

namespace natlab::analysis {

using SubjectTable = std::vector<std::vector<double>>;  // [subject][condition], complete

struct RepeatedMeasuresAnova {
  double n_subjects = 0, n_conditions = 0;
  double ss_conditions = 0, ss_subjects = 0, ss_error = 0;
  double df_conditions = 0, df_subjects = 0, df_error = 0;
  double ms_conditions = 0, ms_error = 0;
  double f = 0, p = 0;              // sphericity assumed
  double gg_epsilon = 1, p_gg = 0;  // Greenhouse-Geisser
  double hf_epsilon = 1, p_hf = 0;  // Huynh-Feldt (as R: epsilon may exceed 1, p uses min(1, eps))
  double partial_eta_squared = 0;   // SS_conditions / (SS_conditions + SS_error)
};

// Needs >= 2 subjects and >= 2 conditions. Throws natlab::Error.
RepeatedMeasuresAnova repeated_measures_anova(const SubjectTable& y);

}  // namespace natlab::analysis
