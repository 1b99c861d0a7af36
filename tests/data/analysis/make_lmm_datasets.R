# Writes the data sets of tests/analysis/mixed_model_test.cpp (study-app TSV layout) and prints
# lme4 / lmerTest / emmeans results for them, which the test reads through
# tests/analysis/r_reference.hpp (R 4.2.2, lme4 1.1-31, lmerTest 3.1-3, emmeans 1.8.4-1,
# Debian's r-cran-* packages):
#   cd tests/data/analysis && Rscript make_lmm_datasets.R > lmm_reference.txt
# Ratings are simulated with crossed random effects (participant intercepts, optionally slopes per
# category, stimulus intercepts), rounded and clipped to the 1-5 scale.
options(digits = 17)
suppressMessages({ library(lmerTest); library(emmeans) })
source("study_tsv.R")
make <- function(name, means, n_part, n_stim, reps, seed, sd_p = 0.5, sd_s = 0.4, sd_e = 0.9, sd_slope = 0,
                 drop = 0, na = 0) {
  set.seed(seed)
  cats <- names(means)
  rows <- list()
  up <- rnorm(n_part, 0, sd_p)
  slope <- matrix(rnorm(n_part * length(cats), 0, sd_slope), n_part)
  for (ci in seq_along(cats)) {
    ns <- if (length(n_stim) > 1) n_stim[ci] else n_stim
    assign(paste0("us", ci), rnorm(ns, 0, sd_s))
  }
  for (p in seq_len(n_part)) {
    trial <- 0
    for (r in seq_len(reps)) for (ci in seq_along(cats)) {
      ns <- if (length(n_stim) > 1) n_stim[ci] else n_stim
      us <- get(paste0("us", ci))
      for (s in seq_len(ns)) {
        trial <- trial + 1
        mu <- means[ci] + up[p] + slope[p, ci] + us[s]
        v <- min(5, max(1, round(rnorm(1, mu, sd_e))))
        rows[[length(rows) + 1]] <- data.frame(participant = sprintf("sub-%02d", p), session = 1, trial = trial,
          block = r, stimulus = sprintf("%s_%02d", cats[ci], s), category = cats[ci], repetition = r,
          rating = as.character(v), response_time_ms = round(runif(1, 400, 3000)))
      }
    }
  }
  d <- do.call(rbind, rows)
  write_study(d, paste0(name, ".tsv"), na, drop)
}
cpp <- function(x) paste(format(unname(x), digits = 17), collapse = ", ")
# tight: the optimum itself rather than where lme4's default stopping rules leave BOBYQA.
tight <- lmerControl(optCtrl = list(xtol_rel = 1e-13, xtol_abs = 1e-13, ftol_abs = 1e-14))
report <- function(name, d, slopes = FALSE, control = lmerControl()) {
  f <- if (slopes) rating ~ category + (1 + category | participant) + (1 | stimulus)
       else rating ~ category + (1 | participant) + (1 | stimulus)
  cat("// ---- ", name, ".tsv, ", deparse(f), if (!identical(control, lmerControl())) ", control = tight", "\n", sep = "")
  m <- lmerTest::lmer(f, data = d, REML = TRUE, control = control)
  cat("// getME(m, \"theta\"); REMLcrit(m); sigma(m); isSingular(m)\n")
  cat("theta: {", cpp(getME(m, "theta")), "}\n")
  cat("reml: ", cpp(REMLcrit(m)), "; sigma: ", cpp(sigma(m)), "; singular: ", isSingular(m), "\n", sep = "")
  cat("// as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor\n")
  vc <- as.data.frame(VarCorr(m))
  for (i in seq_len(nrow(vc)))
    cat("vc {\"", vc$grp[i], "\", \"", vc$var1[i], "\", \"", ifelse(is.na(vc$var2[i]), "", vc$var2[i]), "\", ",
        cpp(c(vc$vcov[i], vc$sdcor[i])), "}\n", sep = "")
  cat("// coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)\n")
  cf <- coef(summary(m))
  for (i in seq_len(nrow(cf))) cat("fixed {\"", rownames(cf)[i], "\", ", cpp(cf[i, ]), "}\n", sep = "")
  cat("// anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)\n")
  a <- anova(m)
  cat("anova: {", cpp(unlist(a[1, ])), "}\n")
  cat("// emmeans(m, pairwise ~ category, lmer.df = \"satterthwaite\"): $emmeans emmean, SE, df; $contrasts\n")
  cat("//   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))\n")
  e <- emmeans(m, pairwise ~ category, lmer.df = "satterthwaite", lmerTest.limit = 1e6)
  es <- as.data.frame(summary(e$emmeans))
  for (i in seq_len(nrow(es))) cat("emm {\"", as.character(es$category[i]), "\", ", cpp(c(es$emmean[i], es$SE[i], es$df[i])), "}\n", sep = "")
  cs <- as.data.frame(summary(e$contrasts))
  for (i in seq_len(nrow(cs)))
    cat("contrast {\"", as.character(cs$contrast[i]), "\", ", cpp(c(cs$estimate[i], cs$SE[i], cs$df[i], cs$t.ratio[i], cs$p.value[i])), "}\n", sep = "")
}
balanced <- make("lmm-balanced", c(Bln = 3.2, Gen = 2.4, Orig = 3.5), n_part = 10, n_stim = 15, reps = 3, seed = 11)
report("lmm-balanced", balanced)
report("lmm-balanced", balanced, slopes = TRUE)
unb <- make("lmm-unbalanced", c(Bln = 3.0, Gen = 2.6, Orig = 3.4), n_part = 14, n_stim = c(12, 10, 14), reps = 2,
            seed = 12, drop = 90, na = 25)
unb <- unb[!(unb$participant == "sub-03" & unb$category == "Gen"), ]  # one participant never rated Gen
write.table(read.delim("lmm-unbalanced.tsv", colClasses = "character")[
  !(read.delim("lmm-unbalanced.tsv")$participant == "sub-03" & read.delim("lmm-unbalanced.tsv")$category == "Gen"), ],
  "lmm-unbalanced.tsv", sep = "\t", quote = FALSE, row.names = FALSE)
report("lmm-unbalanced", unb)
sing <- make("lmm-singular", c(Bln = 3.1, Gen = 2.7, Orig = 3.3), n_part = 8, n_stim = 10, reps = 2, seed = 13, sd_p = 0)
report("lmm-singular", sing)
slopes <- make("lmm-slopes", c(Bln = 3.2, Gen = 2.3, Orig = 3.6), n_part = 16, n_stim = 12, reps = 2, seed = 14,
               sd_p = 0.6, sd_slope = 0.6)
report("lmm-slopes", slopes, slopes = TRUE)
report("lmm-slopes", slopes, slopes = TRUE, control = tight)
