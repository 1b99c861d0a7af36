// Descriptives, one-way ANOVA, Tukey's HSD, repeated-measures ANOVA and the rank tests.
#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <numeric>

#include "analysis/anova.hpp"
#include "analysis/descriptives.hpp"
#include "analysis/nonparametric.hpp"
#include "analysis/repeated_measures.hpp"
#include "analysis/studentized_range.hpp"
#include "core/error.hpp"

namespace natlab::analysis {
namespace {

double round_to_digits(double x, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return std::strtod(buf, nullptr);
}

double mean_of(const std::vector<double>& x) {
  return std::accumulate(x.begin(), x.end(), 0.0) / x.size();
}

double f_upper(double f, double df1, double df2) {
  // No F distribution for df <= 0 (e.g. a Huynh-Feldt epsilon below 0 with 2 participants): NaN, as R's pf.
  if (!(df1 > 0) || !(df2 > 0)) return std::numeric_limits<double>::quiet_NaN();
  if (!(f >= 0) || std::isinf(f))
    return std::isinf(f) ? 0.0 : std::numeric_limits<double>::quiet_NaN();
  return boost::math::cdf(
      boost::math::complement(boost::math::fisher_f_distribution<double>(df1, df2), f));
}

double chi2_upper(double x, double df) {
  if (!(x >= 0)) return std::numeric_limits<double>::quiet_NaN();
  return boost::math::cdf(
      boost::math::complement(boost::math::chi_squared_distribution<double>(df), x));
}

void check_groups(const Groups& groups) {
  if (groups.size() < 2)
    throw Error("need at least 2 groups, got " + std::to_string(groups.size()));
  std::size_t n = 0;
  for (const auto& g : groups) {
    if (g.empty()) throw Error("a group has no observations");
    n += g.size();
  }
  if (n <= groups.size()) throw Error("need more observations than groups");
}

void check_table(const SubjectTable& y) {
  if (y.size() < 2)
    throw Error("need at least 2 subjects with every condition, got " + std::to_string(y.size()));
  if (y[0].size() < 2) throw Error("need at least 2 conditions");
  for (const auto& row : y)
    if (row.size() != y[0].size()) throw Error("subject table is not rectangular");
}

}  // namespace

Descriptives describe(const std::string& level, const std::vector<double>& x) {
  if (x.empty()) throw Error("no observations for '" + level + "'");
  Descriptives d;
  d.level = level;
  d.n = x.size();
  d.mean = mean_of(x);
  double ss = 0;
  for (double v : x) ss += (v - d.mean) * (v - d.mean);
  d.sd = d.n > 1 ? std::sqrt(ss / (d.n - 1)) : std::numeric_limits<double>::quiet_NaN();
  d.se = d.sd / std::sqrt(static_cast<double>(d.n));
  std::vector<double> s = x;
  std::sort(s.begin(), s.end());
  d.min = s.front();
  d.max = s.back();
  d.median = d.n % 2 ? s[d.n / 2] : 0.5 * (s[d.n / 2 - 1] + s[d.n / 2]);
  return d;
}

std::map<double, long> distribution(const std::vector<double>& x) {
  std::map<double, long> out;
  for (double v : x) ++out[v];
  return out;
}

OneWayAnova one_way_anova(const Groups& groups) {
  check_groups(groups);
  OneWayAnova a;
  double n = 0, sum = 0;
  for (const auto& g : groups) {
    n += g.size();
    sum += std::accumulate(g.begin(), g.end(), 0.0);
  }
  const double grand = sum / n;
  for (const auto& g : groups) {
    const double m = mean_of(g);
    a.ss_between += g.size() * (m - grand) * (m - grand);
    for (double v : g) a.ss_within += (v - m) * (v - m);
  }
  a.ss_total = a.ss_between + a.ss_within;
  a.df_between = groups.size() - 1.0;
  a.df_within = n - groups.size();
  a.df_total = n - 1;
  a.ms_between = a.ss_between / a.df_between;
  a.ms_within = a.ss_within / a.df_within;
  a.f = a.ms_between / a.ms_within;
  a.p = a.ms_within > 0 ? f_upper(a.f, a.df_between, a.df_within)
                        : std::numeric_limits<double>::quiet_NaN();
  a.eta_squared = a.ss_between / a.ss_total;
  a.omega_squared = (a.ss_between - a.df_between * a.ms_within) / (a.ss_total + a.ms_within);
  return a;
}

TukeyHsd tukey_hsd(const Groups& groups, const OneWayAnova& anova, double conf_level) {
  check_groups(groups);
  if (!(conf_level > 0 && conf_level < 1)) throw Error("confidence level must be in (0, 1)");
  const int k = static_cast<int>(groups.size());
  TukeyHsd t;
  t.conf_level = conf_level;
  t.q_crit = qtukey(conf_level, k, anova.df_within);
  std::vector<double> means;
  for (const auto& g : groups) means.push_back(mean_of(g));
  // Likert means are multiples of 1/n, so among many levels most pairs share their q with
  // another: each distinct q (to 12 digits, which moves p by < 1e-11) costs one ptukey.
  std::map<double, double> p_of_q;
  auto p_adj = [&](double q) {
    const double key = round_to_digits(q, 12);
    auto [it, fresh] = p_of_q.try_emplace(key, 0.0);
    if (fresh) it->second = ptukey(q, k, anova.df_within, false);
    return it->second;
  };
  for (std::size_t b = 0; b + 1 < groups.size(); ++b) {
    for (std::size_t a = b + 1; a < groups.size(); ++a) {
      TukeyPair p;
      p.a = a;
      p.b = b;
      p.diff = means[a] - means[b];
      p.se = std::sqrt(anova.ms_within / 2 * (1.0 / groups[a].size() + 1.0 / groups[b].size()));
      p.lwr = p.diff - t.q_crit * p.se;
      p.upr = p.diff + t.q_crit * p.se;
      p.q = std::abs(p.diff) / p.se;
      p.p_adj = p_adj(p.q);
      t.pairs.push_back(p);
    }
  }
  return t;
}

RepeatedMeasuresAnova repeated_measures_anova(const SubjectTable& y) {
  check_table(y);
  const std::size_t n = y.size(), k = y[0].size();
  RepeatedMeasuresAnova r;
  r.n_subjects = n;
  r.n_conditions = k;
  std::vector<double> col(k, 0.0), row(n, 0.0);
  double grand = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < k; ++j) {
      col[j] += y[i][j] / n;
      row[i] += y[i][j] / k;
      grand += y[i][j] / (n * k);
    }
  double ss_total = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < k; ++j) ss_total += (y[i][j] - grand) * (y[i][j] - grand);
  for (double c : col) r.ss_conditions += n * (c - grand) * (c - grand);
  for (double m : row) r.ss_subjects += k * (m - grand) * (m - grand);
  r.ss_error = std::max(0.0, ss_total - r.ss_conditions - r.ss_subjects);
  r.df_conditions = k - 1.0;
  r.df_subjects = n - 1.0;
  r.df_error = r.df_conditions * r.df_subjects;
  r.ms_conditions = r.ss_conditions / r.df_conditions;
  r.ms_error = r.ss_error / r.df_error;
  r.f = r.ms_conditions / r.ms_error;
  r.partial_eta_squared = r.ss_conditions / (r.ss_conditions + r.ss_error);

  // Greenhouse-Geisser: eps = tr(C S C)^2 / ((k-1) tr((C S C)^2)), S the covariance of the
  // conditions and C the centring matrix, i.e. S on orthonormal contrasts.
  std::vector<std::vector<double>> s(k, std::vector<double>(k, 0.0));
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = 0; b < k; ++b) {
      double acc = 0;
      for (std::size_t i = 0; i < n; ++i) acc += (y[i][a] - col[a]) * (y[i][b] - col[b]);
      s[a][b] = acc / (n - 1.0);
    }
  std::vector<double> srow(k, 0.0);
  double sall = 0;
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = 0; b < k; ++b) {
      srow[a] += s[a][b] / k;
      sall += s[a][b] / (k * k);
    }
  double trace = 0, trace_sq = 0;
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = 0; b < k; ++b) {
      const double c = s[a][b] - srow[a] - srow[b] + sall;
      if (a == b) trace += c;
      trace_sq += c * c;
    }
  const double d = r.df_conditions;
  r.gg_epsilon = trace_sq > 0 ? trace * trace / (d * trace_sq) : 1.0;
  const double nr = n - 1.0;  // residual df of the intercept-only multivariate model
  r.hf_epsilon = ((nr + 1) * d * r.gg_epsilon - 2) / (d * (nr - d * r.gg_epsilon));
  if (r.ms_error > 0) {
    r.p = f_upper(r.f, r.df_conditions, r.df_error);
    r.p_gg = f_upper(r.f, r.gg_epsilon * r.df_conditions, r.gg_epsilon * r.df_error);
    const double hf = std::min(1.0, r.hf_epsilon);
    r.p_hf = f_upper(r.f, hf * r.df_conditions, hf * r.df_error);
  } else {
    r.p = r.p_gg = r.p_hf = std::numeric_limits<double>::quiet_NaN();
  }
  return r;
}

std::vector<double> mid_ranks(const std::vector<double>& x, double* tie_term) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> r(x.size());
  double ties = 0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && x[order[j + 1]] == x[order[i]]) ++j;
    const double rank = 0.5 * (i + j) + 1.0;
    for (std::size_t m = i; m <= j; ++m) r[order[m]] = rank;
    const double t = j - i + 1.0;
    ties += t * t * t - t;
    i = j + 1;
  }
  if (tie_term) *tie_term = ties;
  return r;
}

RankTest kruskal_wallis(const Groups& groups) {
  check_groups(groups);
  std::vector<double> all;
  for (const auto& g : groups) all.insert(all.end(), g.begin(), g.end());
  double ties = 0;
  const auto r = mid_ranks(all, &ties);
  const double n = all.size();
  double h = 0;
  std::size_t at = 0;
  for (const auto& g : groups) {
    double sum = 0;
    for (std::size_t i = 0; i < g.size(); ++i) sum += r[at++];
    h += sum * sum / g.size();
  }
  h = 12.0 / (n * (n + 1)) * h - 3 * (n + 1);
  h /= 1.0 - ties / (n * n * n - n);
  RankTest t{h, groups.size() - 1.0, 0};
  t.p = chi2_upper(h, t.df);
  return t;
}

RankTest friedman(const SubjectTable& y) {
  check_table(y);
  const double n = y.size(), k = y[0].size();
  std::vector<double> col(y[0].size(), 0.0);
  double ties = 0;
  for (const auto& row : y) {
    double t = 0;
    const auto r = mid_ranks(row, &t);
    ties += t;
    for (std::size_t j = 0; j < r.size(); ++j) col[j] += r[j];
  }
  double ss = 0;
  for (double c : col) ss += (c - n * (k + 1) / 2) * (c - n * (k + 1) / 2);
  RankTest t;
  t.statistic = 12 * ss / (n * k * (k + 1) - ties / (k - 1));
  t.df = k - 1;
  t.p = chi2_upper(t.statistic, t.df);
  return t;
}

}  // namespace natlab::analysis
