# Reference values for the "Ratings and motion cues" correlations (tests/analysis/cues_test.cpp),
# produced with R 4.2.2:
#   cd tests/data/analysis && Rscript cue_correlations.R > cue_correlations_reference.txt
# Each data set: x = a cue per stimulus, y = the stimulus's mean rating. Printed: the data, then
#   cor.test(x, y): r, t, df, p (two-sided)
#   cor.test(x, y, method = "spearman", exact = FALSE): rho, p (two-sided, t approximation)
options(digits = 17)
cpp <- function(x) paste(format(x, digits = 17), collapse = ", ")
report <- function(name, x, y) {
  cat("// ---- ", name, "\n", sep = "")
  cat("x: {", cpp(x), "}\n")
  cat("y: {", cpp(y), "}\n")
  p <- cor.test(x, y)
  cat("// cor.test(x, y): r, t, df, p\n")
  cat("pearson: {", cpp(c(p$estimate, p$statistic, p$parameter, p$p.value)), "}\n")
  s <- suppressWarnings(cor.test(x, y, method = "spearman", exact = FALSE))
  cat("// cor.test(x, y, method = \"spearman\", exact = FALSE): rho, p\n")
  cat("spearman: {", cpp(c(s$estimate, s$p.value)), "}\n")
}
# 15 stimuli (5 Orig, 5 Bln, 5 Gen): planted-foot speed (m/s) and mean ratings of 4 participants.
report("planted",
       c(0.011, 0.008, 0.015, 0.020, 0.006, 0.047, 0.052, 0.031, 0.060, 0.044, 0.353, 0.290, 0.410, 0.120, 0.380),
       c(4.25, 4.00, 3.75, 4.50, 4.00, 3.50, 3.75, 4.00, 3.25, 3.50, 2.00, 2.50, 1.75, 3.00, 2.25))
# Ties in x (frozen frames: mostly none) and in y.
report("frozen",
       c(0, 0, 0, 0, 42, 0, 0, 84, 0, 0, 0, 12),
       c(3.5, 4.0, 3.5, 4.5, 2.0, 3.0, 4.0, 1.5, 3.5, 3.0, 4.0, 3.0))
# A weak relation: p well above .05.
report("weak",
       c(0.61, 0.55, 0.72, 0.66, 0.58, 6.1, 5.2, 0.49, 0.80, 0.63),
       c(3.2, 3.8, 3.1, 3.5, 2.9, 3.3, 3.6, 3.4, 3.0, 3.7))
# natlab analyze --stimuli on a made-up set of 6 stimuli (tests/analysis/analyze_cli_test.cpp):
# y is the mean of two participants' ratings (5, 4, 4, 3, 2, 1 and 4, 4, 4, 4, 2, 2).
report("cli",
       c(0.01, 0.02, 0.05, 0.06, 0.3, 0.4),
       c(4.5, 4, 4, 3.5, 2, 1.5))
