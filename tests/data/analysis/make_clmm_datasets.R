# Writes the data sets of tests/analysis/ordinal_model_test.cpp (clmm-*.tsv, study-app TSV layout)
# and prints R's cumulative link mixed models for them (package ordinal), which the test reads
# (tests/analysis/r_reference.hpp); R 4.2.2, r-cran-ordinal 2022.11.16:
#   cd tests/data/analysis && Rscript make_clmm_datasets.R > clmm_reference.txt
# Ratings come from a latent logistic model: y* = effect[category] + a[participant] + b[stimulus]
# + logistic noise, cut at fixed thresholds into 1..5.
options(digits = 17)
suppressPackageStartupMessages(library(ordinal))
source("study_tsv.R")
make <- function(name, effect, sd_part, sd_stim, n_part, n_stim, reps, seed, drop = 0, na = 0,
                 cuts = c(-2, -0.7, 0.5, 1.8)) {
  set.seed(seed)
  cats <- names(effect)
  a <- rnorm(n_part, 0, sd_part)
  rows <- list()
  for (ci in seq_along(cats)) {
    ns <- if (length(n_stim) > 1) n_stim[ci] else n_stim
    b <- rnorm(ns, 0, sd_stim)
    for (p in seq_len(n_part)) for (s in seq_len(ns)) for (r in seq_len(reps)) {
      ystar <- effect[ci] + a[p] + b[s] + rlogis(1)
      v <- 1 + sum(ystar > cuts)
      rows[[length(rows) + 1]] <- data.frame(participant = sprintf("sub-%02d", p), session = 1,
        trial = length(rows) + 1, block = r, stimulus = sprintf("%s_%02d", cats[ci], s), category = cats[ci],
        repetition = r, rating = as.character(v), response_time_ms = round(runif(1, 400, 3000)))
    }
  }
  d <- do.call(rbind, rows)
  d <- d[order(d$participant, d$trial), ]
  write_study(d, paste0("clmm-", name, ".tsv"), na, drop)
}
cpp <- function(x) paste(format(unname(x), digits = 17), collapse = ", ")
values <- function(m) {
  s <- summary(m)$coefficients
  list(coef = s[, "Estimate"], se = s[, "Std. Error"], sd = unlist(m$ST), ll = as.numeric(logLik(m)),
       maxgrad = max(abs(m$gradient)))
}
report <- function(file, d) {
  cat("// ---- ", file, ": ", nrow(d), " ratings, ", nlevels(factor(d$participant)), " participants, ",
      nlevels(factor(d$stimulus)), " stimuli\n", sep = "")
  cat("// d <- read.delim(\"", file, "\", na.strings = \"n/a\"); d <- d[!is.na(d$rating), ]; ",
      "d$category <- factor(d$category)\n", sep = "")
  cat("// m <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), data = d, link = \"logit\")\n")
  m <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), data = d, link = "logit")
  cat("// m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = d, link = \"logit\"); a <- anova(m0, m)  (ordinal:::anova.clm)\n")
  m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = d, link = "logit")
  a <- ordinal:::anova.clm(m0, m)  # what anova(m0, m) runs
  v <- values(m); v0 <- values(m0)
  cat("// coefficients (", paste(names(v$coef), collapse = ", "), "): summary(m)$coefficients[, \"Estimate\"]\n", sep = "")
  cat("coef: {", cpp(v$coef), "}\n")
  cat("// summary(m)$coefficients[, \"Std. Error\"] (vcov: the inverse of a finite-difference Hessian, step 1e-4)\n")
  cat("se: {", cpp(v$se), "}\n")
  cat("// random-effect SDs, unlist(m$ST) (", paste(names(m$ST), collapse = ", "), ")\n", sep = "")
  cat("sd: {", cpp(v$sd), "}\n")
  cat("// logLik(m), logLik(m0); anova(m0, m): LR.stat, df, Pr(>Chisq)\n")
  cat("loglik: {", cpp(c(v$ll, v0$ll)), "}\n")
  cat("lrt: {", cpp(c(a$LR.stat[2], a$df[2], a$`Pr(>Chisq)`[2])), "}\n")
  cat("// m0: coefficients, SDs\n")
  cat("null_coef: {", cpp(v0$coef), "}\n")
  cat("null_sd: {", cpp(v0$sd), "}\n")
  cat("// max |gradient| at R's optimum (m, m0):", format(c(v$maxgrad, v0$maxgrad), digits = 3), "\n")
  # How exact R itself is: the same model with a tighter inner Newton (gradTol) and outer nlminb.
  tight <- clmm.control(gradTol = 1e-10, rel.tol = 1e-15, x.tol = 1e-12, eval.max = 2000, iter.max = 1000)
  mt <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), data = d, link = "logit", control = tight)
  vt <- values(mt)
  cat("// tight: the same with control = clmm.control(gradTol = 1e-10, rel.tol = 1e-15, x.tol = 1e-12,",
      "eval.max = 2000, iter.max = 1000)\n")
  cat("tight_coef: {", cpp(vt$coef), "}\n")
  cat("tight_se: {", cpp(vt$se), "}\n")
  cat("tight_sd: {", cpp(vt$sd), "}\n")
  cat("tight_loglik: {", cpp(vt$ll), "}\n")
  cat("// default - tight: max |coef|", format(max(abs(v$coef - vt$coef)), digits = 3),
      " max |se|", format(max(abs(v$se - vt$se)), digits = 3),
      " max |sd|", format(max(abs(v$sd - vt$sd)), digits = 3),
      " |logLik|", format(abs(v$ll - vt$ll), digits = 3), "\n")
  # Wald intervals on the log-odds scale, as confint() gives for a clmm fit.
  ci <- confint(m, level = 0.95)
  b <- grep("^category", rownames(ci))
  cat("// confint(m) (Wald) for", paste(rownames(ci)[b], collapse = ", "), ": lower, upper\n")
  cat("wald: {", cpp(t(ci[b, ])), "}\n")
}
balanced <- make("balanced", c(Bln = 0, Gen = -1.2, Orig = 0.4), sd_part = 0.8, sd_stim = 0.5,
                 n_part = 10, n_stim = 15, reps = 3, seed = 11)
report("clmm-balanced.tsv", balanced)
unbalanced <- make("unbalanced", c(Bln = 0, Gen = -0.8, Orig = 0.5), sd_part = 0.6, sd_stim = 0.7,
                   n_part = 12, n_stim = c(12, 15, 9), reps = 2, seed = 12, drop = 60, na = 40)
report("clmm-unbalanced.tsv", unbalanced)
nearzero <- make("nearzero", c(Bln = 0, Gen = -1, Orig = 0.3), sd_part = 0, sd_stim = 0.6,
                 n_part = 10, n_stim = 15, reps = 3, seed = 13)
report("clmm-nearzero.tsv", nearzero)
# The ANOVA tests' unbalanced.tsv (written by make_datasets.R; 4 levels, 8 participants, 18
# stimuli): no participant or stimulus variation left, both SDs at the boundary.
report("unbalanced.tsv", read_ratings("unbalanced.tsv"))
