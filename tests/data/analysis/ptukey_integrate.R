# ptukey by R's integrate() of the defining double integral (rel.tol 1e-12): an independent
# reference where R's own ptukey is inexact. pt_int(q, k, df, upper) is P(Q <= q) or P(Q > q).
inner <- function(w, k, upper) {
  m <- k - 1
  f <- if (upper) function(z) {
    a <- pnorm(z, lower.tail = FALSE); fr <- pmin(pnorm(z + w, lower.tail = FALSE) / a, 1)
    ifelse(a > 0, dnorm(z) * a^m * ifelse(fr >= 1, 1, -expm1(m * log1p(-fr))), 0)
  } else function(z) dnorm(z) * pmax(pnorm(z + w) - pnorm(z), 0)^m
  c0 <- -w / 2
  k * (integrate(f, -Inf, c0, rel.tol = 1e-12, subdivisions = 1000L)$value +
       integrate(f, c0, Inf, rel.tol = 1e-12, subdivisions = 1000L)$value)
}
pt_int <- function(q, k, df, upper) {
  if (is.infinite(df)) return(inner(q, k, upper))
  g <- function(s) sapply(s, function(si) if (si <= 0) 0 else
         2 * df * si * dchisq(df * si^2, df) * inner(q * si, k, upper))
  mode <- sqrt((df - 1) / df); sd <- 1 / sqrt(2 * df)
  br <- c(0, max(0, mode - 3 * sd), mode, mode + 3 * sd, Inf)
  sum(sapply(1:4, function(i) integrate(g, br[i], br[i + 1], rel.tol = 1e-12, subdivisions = 1000L)$value))
}
