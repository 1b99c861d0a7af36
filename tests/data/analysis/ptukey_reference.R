# Reference values for tests/analysis/studentized_range_test.cpp, produced with R 4.2.2:
#   cd tests/data/analysis && Rscript ptukey_reference.R > ptukey_reference.tsv
# Columns: k, df, q, R's ptukey (lower, upper) and the same probabilities by R's integrate() of the
# defining double integral (lower_int, upper_int; rel.tol 1e-12), an independent check where R's
# ptukey is known to be inexact (df = 2, far tails; its upper tail is 1 - lower).
options(digits = 17)
source("ptukey_integrate.R")
cat("k\tdf\tq\tlower\tupper\tlower_int\tupper_int\n")
for (k in c(2, 3, 4, 5, 6, 8, 10, 12, 15, 20))
  for (df in c(2, 3, 5, 10, 30, 100, 1000, Inf))
    for (q in c(0.5, 1, 2, 3.5, 5, 8)) {
      cat(k, df, q, format(ptukey(q, k, df), digits = 17), format(ptukey(q, k, df, lower.tail = FALSE), digits = 17),
          format(pt_int(q, k, df, FALSE), digits = 17), format(pt_int(q, k, df, TRUE), digits = 17), sep = "\t")
      cat("\n")
    }
