# Reference values for the qtukey tests, produced with R 4.2.2:
#   cd tests/data/analysis && Rscript qtukey_reference.R > qtukey_reference.tsv
# qtukey(p, k, df) (lower tail) and qtukey(p, k, df, lower.tail = FALSE) for the same p, i.e. the
# quantile of 1 - p.
options(digits = 17)
cat("k\tdf\tp\tq_lower\tq_upper\n")
for (k in c(2, 3, 5, 10, 20))
  for (df in c(2, 5, 10, 30, 100, 1000, Inf))
    for (p in c(0.05, 0.5, 0.9, 0.95, 0.99))
      cat(k, df, p, format(qtukey(p, k, df), digits = 17), format(qtukey(p, k, df, lower.tail = FALSE), digits = 17), sep = "\t", "\n")
