# Writes the test data sets of tests/analysis (study-app TSV layout, with extra columns) and
# prints R's results for them, which tests/analysis/against_r_test.cpp reads (through
# tests/analysis/r_reference.hpp):
#   cd tests/data/analysis && Rscript make_datasets.R > r_reference.txt
options(digits = 17)
source("ptukey_integrate.R")
source("study_tsv.R")
make <- function(name, means, n_part, n_stim, reps, seed, drop = 0, na = 0) {
  set.seed(seed)
  cats <- names(means)
  rows <- list()
  for (p in seq_len(n_part)) for (ci in seq_along(cats)) {
    ns <- if (length(n_stim) > 1) n_stim[ci] else n_stim
    for (s in seq_len(ns)) for (r in seq_len(reps)) {
      mu <- means[ci] + rnorm(1, 0, 0.4) * (p %% 3 - 1)
      v <- min(5, max(1, round(rnorm(1, mu, 1))))
      rows[[length(rows) + 1]] <- data.frame(participant = sprintf("sub-%02d", p), session = 1,
        trial = length(rows) + 1, block = r, stimulus = sprintf("%s_%02d", cats[ci], s), category = cats[ci],
        repetition = r, rating = as.character(v), response_time_ms = round(runif(1, 400, 3000)))
    }
  }
  d <- do.call(rbind, rows)
  write_study(d, paste0(name, ".tsv"), na, drop)
}
cpp <- function(x) paste(format(x, digits = 17), collapse = ", ")
report <- function(name, d) {
  cat("// ---- ", name, ".tsv\n", sep = "")
  fit <- aov(rating ~ category, data = d)
  s <- summary(fit)[[1]]
  cat("// summary(aov(rating ~ category, d)): Df, Sum Sq, Mean Sq, F, p\n")
  cat("anova: {", cpp(c(s$Df, s$`Sum Sq`, s$`Mean Sq`, s$`F value`[1], s$`Pr(>F)`[1])), "}\n")
  ss <- s$`Sum Sq`; df <- s$Df; msw <- ss[2] / df[2]
  cat("// eta2 = SSb/SSt, omega2 = (SSb - dfb*MSw)/(SSt + MSw)\n")
  cat("effect: {", cpp(c(ss[1] / sum(ss), (ss[1] - df[1] * msw) / (sum(ss) + msw))), "}\n")
  tk <- TukeyHSD(fit, conf.level = 0.95)$category
  cat("// TukeyHSD(aov): rows", paste(rownames(tk), collapse = " "), "; diff, lwr, upr, p adj\n")
  cat("// last column: the same p by R's integrate(), pt_int(q, k, df, TRUE) of ptukey_integrate.R with\n")
  cat("//   q = |diff| / sqrt(MSw / 2 * (1/n_a + 1/n_b)); R's ptukey takes its upper tail as 1 - lower\n")
  nn <- table(d$category); k <- nlevels(d$category)
  for (i in seq_len(nrow(tk))) {
    lv <- strsplit(rownames(tk)[i], "-")[[1]]
    q <- abs(tk[i, "diff"]) / sqrt(msw / 2 * (1 / nn[lv[1]] + 1 / nn[lv[2]]))
    cat("tukey", rownames(tk)[i], ": {", cpp(c(tk[i, ], pt_int(q, k, df[2], TRUE))), "}\n")
  }
  cat("// kruskal.test(rating ~ category, d): statistic, df, p\n")
  kw <- kruskal.test(rating ~ category, data = d)
  cat("kruskal: {", cpp(c(kw$statistic, kw$parameter, kw$p.value)), "}\n")
  # Participant x category means, complete participants only.
  m <- tapply(d$rating, list(d$participant, d$category), mean)
  m <- m[complete.cases(m), , drop = FALSE]
  cat("// m <- tapply(rating, list(participant, category), mean); friedman.test(m)\n")
  fr <- friedman.test(m)
  cat("friedman: {", cpp(c(fr$statistic, fr$parameter, fr$p.value)), "}\n")
  cat("// long <- data.frame(y = c(m), s = factor(row(m)), c = factor(col(m)))\n")
  cat("// summary(aov(y ~ c + Error(s/c), long)): SS cond, SS error, df cond, df error, F, p\n")
  long <- data.frame(y = c(m), s = factor(row(m)), c = factor(col(m)))
  e <- summary(aov(y ~ c + Error(s / c), data = long))
  w <- e[["Error: s:c"]][[1]]
  cat("rm: {", cpp(c(w$`Sum Sq`, w$Df, w$`F value`[1], w$`Pr(>F)`[1])), "}\n")
  cat("// sp <- anova(lm(m ~ 1), X = ~1, test = \"Spherical\"); by hand with C <- contr.poly(k), S <- t(C) %*% cov(m) %*% C:\n")
  cat("//   gg = sum(diag(S))^2 / (d * sum(S^2)), hf = ((n + 1) * d * gg - 2) / (d * (n - d * gg)), n = nrow(m) - 1\n")
  sp <- anova(lm(m ~ 1), X = ~1, test = "Spherical")
  C <- contr.poly(ncol(m)); S <- t(C) %*% cov(m) %*% C; dd <- ncol(m) - 1; nn <- nrow(m) - 1
  gg <- sum(diag(S))^2 / (dd * sum(S^2)); hf <- ((nn + 1) * dd * gg - 2) / (dd * (nn - dd * gg))
  cat("//   anova.mlm prints:", grep("epsilon", attr(sp, "heading"), value = TRUE), "\n")
  cat("sphericity: {", cpp(c(gg, hf, sp$`G-G Pr`[1], sp$`H-F Pr`[1])), "}\n")
}
strong <- make("strong", c(Bln = 3.3, Gen = 2.2, Orig = 3.5), n_part = 10, n_stim = 3, reps = 1, seed = 1)
report("strong", strong)
weak <- make("weak", c(Bln = 3.1, Gen = 2.9, Orig = 3.2), n_part = 10, n_stim = 5, reps = 3, seed = 2)
report("weak", weak)
unb <- make("unbalanced", c(Bln = 3.0, Gen = 2.5, Mix = 3.1, Orig = 3.6), n_part = 8, n_stim = c(5, 4, 3, 6), reps = 1,
            seed = 3, drop = 17, na = 6)
report("unbalanced", unb)
