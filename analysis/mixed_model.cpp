#include "analysis/mixed_model.hpp"

#include <nlopt.h>

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include "analysis/studentized_range.hpp"
#include "core/error.hpp"

namespace natlab::analysis {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double inf = std::numeric_limits<double>::infinity();

// One random-effects term (1 | g) or (1 + category | g): k columns per level of g.
struct Term {
  std::string group;
  std::vector<std::string> cnames;
  int k = 1;
  int nl = 0;
  std::vector<int> g;  // level of each row
  int theta_offset = 0;
  std::vector<MatrixXd> M;  // per level: sum of z z' over its rows (k x k)
  MatrixXd ZtX;             // (nl k) x p
  VectorXd Zty;             // nl k
  int q() const { return nl * k; }
  int n_theta() const { return k * (k + 1) / 2; }
};

// The lower-triangular relative covariance factor of a term, filled column by column (lme4).
MatrixXd factor_of(const Term& t, const double* theta) {
  MatrixXd T = MatrixXd::Zero(t.k, t.k);
  int i = t.theta_offset;
  for (int c = 0; c < t.k; ++c)
    for (int r = c; r < t.k; ++r) T(r, c) = theta[i++];
  return T;
}

// The model's sufficient statistics, and the penalised least squares solution at a theta.
//
// With Lambda = blockdiag(I (x) T_t) and u ~ N(0, sigma^2 I), b = Lambda u, lme4's sparse
// Cholesky factor L of Lambda' Z'Z Lambda + I is taken here block by block: the term with more
// random effects ("big", its own block is block diagonal: every rating has one level of it) first,
// then the Schur complement of the other term, dense. Cost per evaluation: O(q_big k^3 +
// q_small^2 q_big + n), so 200 participants x 135 ratings take well under a millisecond.
struct Problem {
  int n = 0, p = 0;
  VectorXd y;
  std::vector<int> cat;  // level of each row
  MatrixXd Xlev;         // K x p: the fixed-effects row of each level (treatment contrasts)
  MatrixXd XtX;
  VectorXd Xty;
  std::vector<Term> terms;  // in theta order
  int big = 0, small = 1;
  MatrixXd C;  // Z_small' Z_big
  std::vector<double> lower;

  template <class S>
  struct SolutionT {
    S ldL2 = 0, ldRX2 = 0, pwrss = 0;
    Eigen::Matrix<S, Eigen::Dynamic, 1> beta;
    Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>
        RXinv;  // R_X^{-1}: cov(beta) = sigma^2 RXinv RXinv'
  };
  using Solution = SolutionT<double>;

  Solution solve(const double* theta) const { return solve_as<double>(theta); }

  // S = double for the optimiser; long double for numDeriv's differences (less rounding noise).
  template <class S>
  SolutionT<S> solve_as(const double* theta) const {
    using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
    using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
    using std::log;
    const Term& B = terms[big];
    const Term& D = terms[small];
    const Mat TB = factor_of(B, theta).cast<S>(), TD = factor_of(D, theta).cast<S>();
    const int kB = B.k, kD = D.k, qB = B.q(), qD = D.q();
    SolutionT<S> s;
    std::vector<Mat> LB(B.nl);
    Vec cuB(qB);
    Mat RZXB(qB, p);
    for (int j = 0; j < B.nl; ++j) {
      Mat A = TB.transpose() * B.M[j].cast<S>() * TB;
      A.diagonal().array() += S(1);
      Eigen::LLT<Mat> llt(A);
      LB[j] = llt.matrixL();
      for (int c = 0; c < kB; ++c) s.ldL2 += 2 * log(LB[j](c, c));
      const auto L = LB[j].template triangularView<Eigen::Lower>();
      cuB.segment(j * kB, kB) = L.solve(TB.transpose() * B.Zty.segment(j * kB, kB).cast<S>());
      RZXB.middleRows(j * kB, kB) =
          L.solve(TB.transpose() * B.ZtX.middleRows(j * kB, kB).cast<S>());
    }
    // W = Lambda_D' Z_D'Z_B Lambda_B L_B^{-T}
    Mat W = C.cast<S>();
    for (int j = 0; j < B.nl; ++j) {
      Mat blk = W.middleCols(j * kB, kB) * TB;
      W.middleCols(j * kB, kB) =
          LB[j].template triangularView<Eigen::Lower>().solve(blk.transpose()).transpose();
    }
    for (int i = 0; i < D.nl; ++i)
      W.middleRows(i * kD, kD) = TD.transpose() * W.middleRows(i * kD, kD);
    Mat Sm = Mat::Zero(qD, qD);
    Vec rD(qD);
    Mat RZXD(qD, p);
    for (int i = 0; i < D.nl; ++i) {
      Sm.block(i * kD, i * kD, kD, kD) = TD.transpose() * D.M[i].cast<S>() * TD;
      rD.segment(i * kD, kD) = TD.transpose() * D.Zty.segment(i * kD, kD).cast<S>();
      RZXD.middleRows(i * kD, kD) = TD.transpose() * D.ZtX.middleRows(i * kD, kD).cast<S>();
    }
    Sm.diagonal().array() += S(1);
    Sm.noalias() -= W * W.transpose();
    Eigen::LLT<Mat> lltS(Sm);
    if (lltS.info() != Eigen::Success)
      throw Error("linear mixed model: the Cholesky factorisation failed (not positive definite)");
    const Mat LS = lltS.matrixL();
    for (int i = 0; i < qD; ++i) s.ldL2 += 2 * log(LS(i, i));
    const auto LSv = LS.template triangularView<Eigen::Lower>();
    const Vec cuD = LSv.solve(rD - W * cuB);
    RZXD = LSv.solve(RZXD - W * RZXB);

    Mat XtXr = XtX.cast<S>();
    XtXr.noalias() -= RZXB.transpose() * RZXB;
    XtXr.noalias() -= RZXD.transpose() * RZXD;
    Eigen::LLT<Mat> lltX(XtXr);
    if (lltX.info() != Eigen::Success)
      throw Error("linear mixed model: the fixed-effects model matrix is rank deficient");
    const Mat LX = lltX.matrixL();
    for (int i = 0; i < p; ++i) s.ldRX2 += 2 * log(LX(i, i));
    const auto LXv = LX.template triangularView<Eigen::Lower>();
    const Vec cb = LXv.solve(Xty.cast<S>() - RZXB.transpose() * cuB - RZXD.transpose() * cuD);
    s.beta = LXv.transpose().solve(cb);
    s.RXinv = LXv.transpose().solve(Mat::Identity(p, p));

    // Random effects, then the residuals row by row (as lme4's wrss).
    const Vec uD = LSv.transpose().solve(cuD - RZXD * s.beta);
    const Vec rhsB = cuB - RZXB * s.beta - W.transpose() * uD;
    Vec uB(qB);
    for (int j = 0; j < B.nl; ++j)
      uB.segment(j * kB, kB) =
          LB[j].template triangularView<Eigen::Lower>().transpose().solve(rhsB.segment(j * kB, kB));
    Vec bB(qB), bD(qD);
    for (int j = 0; j < B.nl; ++j) bB.segment(j * kB, kB) = TB * uB.segment(j * kB, kB);
    for (int i = 0; i < D.nl; ++i) bD.segment(i * kD, kD) = TD * uD.segment(i * kD, kD);
    const Mat XlevS = Xlev.cast<S>();
    const Vec eta = XlevS * s.beta;
    S wrss = 0;
    for (int r = 0; r < n; ++r) {
      const int c = cat[r];
      S mu = eta(c);
      mu += XlevS.row(c).head(kB).dot(bB.segment(B.g[r] * kB, kB));
      mu += XlevS.row(c).head(kD).dot(bD.segment(D.g[r] * kD, kD));
      const S e = S(y(r)) - mu;
      wrss += e * e;
    }
    s.pwrss = wrss + uB.squaredNorm() + uD.squaredNorm();
    return s;
  }

  // lme4's REML criterion (lmerResp::Laplace with REML).
  double reml(const double* theta) const {
    const Solution s = solve(theta);
    const double nmp = n - p;
    return s.ldL2 + s.ldRX2 + nmp * (1.0 + std::log(2.0 * M_PI * s.pwrss / nmp));
  }

  // lmerTest's devfun_vp: the REML deviance at (theta, sigma), not profiled over sigma.
  long double deviance_vp(const std::vector<double>& varpar) const {
    using S = long double;
    const S sigma2 = S(varpar.back()) * S(varpar.back());
    const SolutionT<S> s = solve_as<S>(varpar.data());
    const S two_pi = 6.283185307179586476925286766559L;
    S dev = s.ldL2 + s.pwrss / sigma2 + n * std::log(two_pi * sigma2);
    return dev + s.ldRX2 - p * std::log(two_pi * sigma2);
  }

  // lmerTest's get_covbeta: sigma^2 RXinv RXinv' at (theta, sigma), column-major p*p.
  std::vector<long double> covbeta(const std::vector<double>& varpar) const {
    using S = long double;
    const S sigma = varpar.back();
    const SolutionT<S> s = solve_as<S>(varpar.data());
    const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> V =
        sigma * sigma * s.RXinv * s.RXinv.transpose();
    return std::vector<long double>(V.data(), V.data() + V.size());
  }
};

// numDeriv's Richardson extrapolation settings (method.args defaults).
constexpr double nd_d = 1e-4, nd_eps = 1e-4;
constexpr int nd_r = 4;
const double nd_zero_tol = std::sqrt(DBL_EPSILON / 7e-7);

std::vector<double> nd_h0(const std::vector<double>& x) {
  std::vector<double> h(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    h[i] = std::abs(nd_d * x[i]) + nd_eps * (std::abs(x[i]) < nd_zero_tol ? 1.0 : 0.0);
  return h;
}

void richardson(std::vector<long double>& a) {
  for (int m = 1; m < nd_r; ++m) {
    const long double f = std::pow(4.0L, m);
    for (int k = 0; k < nd_r - m; ++k) a[k] = (a[k + 1] * f - a[k]) / (f - 1);
  }
}

// numDeriv::hessian(func, x) (method "Richardson", via genD), to the order of its operations; the
// steps are numDeriv's (in double), the differences are taken in long double: with the default
// d = 1e-4 the last step is ~1e-6, and the rounding of a deviance of ~3000 to double alone would
// put ~0.5 % of noise into the second differences.
MatrixXd nd_hessian(const std::function<long double(const std::vector<double>&)>& f,
                    const std::vector<double>& x) {
  const std::size_t n = x.size();
  const long double f0 = f(x);
  const std::vector<double> h0 = nd_h0(x);
  std::vector<long double> hdiag(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> h = h0;
    std::vector<long double> a(nd_r);
    for (int k = 0; k < nd_r; ++k) {
      std::vector<double> xp = x, xm = x;
      xp[i] = x[i] + h[i];
      xm[i] = x[i] - h[i];
      const long double f1 = f(xp), f2 = f(xm);
      a[k] = (f1 - 2 * f0 + f2) / (static_cast<long double>(h[i]) * h[i]);
      for (auto& v : h) v /= 2;
    }
    richardson(a);
    hdiag[i] = a[0];
  }
  MatrixXd H(n, n);
  for (std::size_t i = 0; i < n; ++i) {
    H(i, i) = static_cast<double>(hdiag[i]);
    for (std::size_t j = 0; j < i; ++j) {
      std::vector<double> h = h0;
      std::vector<long double> a(nd_r);
      for (int k = 0; k < nd_r; ++k) {
        std::vector<double> xp = x, xm = x;
        xp[i] = x[i] + h[i];
        xp[j] = x[j] + h[j];
        xm[i] = x[i] - h[i];
        xm[j] = x[j] - h[j];
        const long double f1 = f(xp), f2 = f(xm), hi = h[i], hj = h[j];
        a[k] = (f1 - 2 * f0 + f2 - hdiag[i] * (hi * hi) - hdiag[j] * (hj * hj)) / (2 * hi * hj);
        for (auto& v : h) v /= 2;
      }
      richardson(a);
      H(i, j) = H(j, i) = static_cast<double>(a[0]);
    }
  }
  return H;
}

// numDeriv::jacobian(func, x) (method "Richardson"): column i is d func / d x_i.
MatrixXd nd_jacobian(const std::function<std::vector<long double>(const std::vector<double>&)>& f,
                     const std::vector<double>& x) {
  const std::size_t n = x.size();
  const std::size_t m = f(x).size();
  std::vector<double> h = nd_h0(x);
  std::vector<std::vector<std::vector<long double>>> a(
      m, std::vector<std::vector<long double>>(n, std::vector<long double>(nd_r)));
  for (int k = 0; k < nd_r; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<double> xp = x, xm = x;
      xp[i] = x[i] + h[i];
      xm[i] = x[i] - h[i];
      const std::vector<long double> f1 = f(xp), f2 = f(xm);
      for (std::size_t o = 0; o < m; ++o)
        a[o][i][k] = (f1[o] - f2[o]) / (2 * static_cast<long double>(h[i]));
    }
    for (auto& v : h) v /= 2;
  }
  MatrixXd J(m, n);
  for (std::size_t o = 0; o < m; ++o)
    for (std::size_t i = 0; i < n; ++i) {
      richardson(a[o][i]);
      J(o, i) = static_cast<double>(a[o][i][0]);
    }
  return J;
}

// lmerTest's doolittle(x)$L (the unit lower factor of an LU decomposition, tiny entries zeroed).
MatrixXd doolittle_L(const MatrixXd& x, double eps = 1e-6) {
  const int n = static_cast<int>(x.rows());
  MatrixXd L = MatrixXd::Identity(n, n), U = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      U(i, j) = x(i, j);
      for (int k = 0; k < i; ++k) U(i, j) -= L(i, k) * U(k, j);
    }
    for (int j = i + 1; j < n; ++j) {
      L(j, i) = x(j, i);
      for (int k = 0; k < i; ++k) L(j, i) -= L(j, k) * U(k, i);
      L(j, i) = std::abs(U(i, i)) < eps ? 0.0 : L(j, i) / U(i, i);
    }
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (std::abs(L(i, j)) < eps) L(i, j) = 0;
  return L;
}

// The 97.5 % t quantile for a CI; NaN when Satterthwaite's df is 0 or so small that the
// quantile overflows (one participant per level: the mean has no error df), so the report
// shows no interval instead of stopping.
double t_quantile_975(double df) {
  if (!(df > 0) || !std::isfinite(df)) return std::nan("");
  try {
    return boost::math::quantile(boost::math::students_t(df), 0.975);
  } catch (const std::exception&) {
    return std::nan("");
  }
}

double t_p_two_sided(double t, double df) {
  if (!std::isfinite(t) || !(df > 0)) return std::nan("");
  return 2 * boost::math::cdf(boost::math::complement(boost::math::students_t(df), std::abs(t)));
}

std::string num_text(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1e", x);
  return buf;
}

// The Satterthwaite machinery of lmerTest (as_lmerModLT, contest1D, contestMD).
struct Satterthwaite {
  VectorXd beta;
  MatrixXd vcov_beta;
  MatrixXd vcov_varpar;       // 2 H^+ of the deviance in (theta, sigma)
  std::vector<MatrixXd> jac;  // d cov(beta) / d varpar_i
  std::vector<std::string> warnings;

  Satterthwaite(const Problem& pr, const std::vector<double>& theta, double sigma,
                const Problem::Solution& s) {
    const int p = pr.p;
    beta = s.beta;
    vcov_beta = sigma * sigma * s.RXinv * s.RXinv.transpose();
    std::vector<double> varpar = theta;
    varpar.push_back(sigma);
    const MatrixXd h =
        nd_hessian([&](const std::vector<double>& v) { return pr.deviance_vp(v); }, varpar);
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(h);
    const VectorXd& ev = eig.eigenvalues();
    const double tol = 1e-8;
    std::string neg, zero;
    int n_neg = 0, n_zero = 0;
    for (int i = static_cast<int>(ev.size()) - 1; i >= 0;
         --i) {  // R lists them in decreasing order
      if (ev(i) < -tol) neg += (n_neg++ ? " " : "") + num_text(ev(i));
      if (ev(i) > -tol && ev(i) < tol) zero += (n_zero++ ? " " : "") + num_text(ev(i));
    }
    if (n_neg)
      warnings.push_back("Model failed to converge with " + std::to_string(n_neg) +
                         " negative eigenvalue(s): " + neg);
    if (n_zero)
      warnings.push_back("Model may not have converged with " + std::to_string(n_zero) +
                         " eigenvalue(s) close to zero: " + zero);
    MatrixXd hinv = MatrixXd::Zero(h.rows(), h.cols());
    for (int i = 0; i < ev.size(); ++i)
      if (ev(i) > tol)
        hinv += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / ev(i);
    vcov_varpar = 2 * hinv;
    const MatrixXd J =
        nd_jacobian([&](const std::vector<double>& v) { return pr.covbeta(v); }, varpar);
    for (int i = 0; i < J.cols(); ++i)
      jac.push_back(Eigen::Map<const MatrixXd>(J.col(i).data(), p, p));
  }

  double df(const VectorXd& L, double* var_out = nullptr) const {
    const double var_con = L.dot(vcov_beta * L);
    VectorXd grad(static_cast<int>(jac.size()));
    for (std::size_t i = 0; i < jac.size(); ++i) grad(static_cast<int>(i)) = L.dot(jac[i] * L);
    const double denom = grad.dot(vcov_varpar * grad);
    if (var_out) *var_out = var_con;
    return 2 * var_con * var_con / denom;
  }

  // contestMD: the F test of L beta = 0.
  LmmFTest f_test(const MatrixXd& L, double sigma) const {
    LmmFTest out;
    const MatrixXd VL = L * vcov_beta * L.transpose();
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(VL);
    const int r = static_cast<int>(VL.rows());
    // Decreasing order, as R's eigen.
    std::vector<double> d(r);
    MatrixXd P(r, r);
    for (int i = 0; i < r; ++i) {
      d[i] = eig.eigenvalues()(r - 1 - i);
      P.col(i) = eig.eigenvectors().col(r - 1 - i);
    }
    const double tol = std::max(std::sqrt(DBL_EPSILON) * d[0], 0.0);
    int q = 0;
    for (double v : d) q += v > tol;
    if (q <= 0) throw Error("linear mixed model: the F test's contrast matrix has rank 0");
    const MatrixXd PtL = (P.transpose() * L).topRows(q);
    if (q == 1) {
      double var = 0;
      const double ddf = df(PtL.row(0).transpose(), &var);
      const double t = PtL.row(0).dot(beta) / std::sqrt(var);
      out.f = t * t;
      out.den_df = ddf;
    } else {
      double sum_t2 = 0;
      std::vector<double> nu(q);
      for (int m = 0; m < q; ++m) {
        const VectorXd l = PtL.row(m).transpose();
        const double e = l.dot(beta);
        sum_t2 += e * e / d[m];
        VectorXd grad(static_cast<int>(jac.size()));
        for (std::size_t i = 0; i < jac.size(); ++i) grad(static_cast<int>(i)) = l.dot(jac[i] * l);
        nu[m] = 2 * d[m] * d[m] / grad.dot(vcov_varpar * grad);
      }
      out.f = sum_t2 / q;
      // get_Fstat_ddf
      bool equal = true;
      for (int m = 1; m < q; ++m) equal = equal && std::abs(nu[m] - nu[m - 1]) < 1e-8;
      if (equal) {
        double s = 0;
        for (double v : nu) s += v;
        out.den_df = s / q;
      } else if (std::any_of(nu.begin(), nu.end(), [](double v) { return v <= 2; })) {
        out.den_df = 2;
      } else {
        double E = 0;
        for (double v : nu) E += v / (v - 2);
        out.den_df = 2 * E / (E - q);
      }
    }
    out.num_df = q;
    out.mean_sq = out.f * sigma * sigma;
    out.sum_sq = out.mean_sq * q;
    out.p = std::isfinite(out.f) && out.den_df > 0
                ? boost::math::cdf(
                      boost::math::complement(boost::math::fisher_f(out.num_df, out.den_df), out.f))
                : std::nan("");
    return out;
  }
};

// R's var(x): the mean in long double with R's second pass, then the sum of squares in long double.
double r_var(const std::vector<double>& x) {
  const long double n = static_cast<long double>(x.size());
  long double sum = 0;
  for (double v : x) sum += v;
  long double tmp = sum / n;
  sum = 0;
  for (double v : x) sum += v - tmp;
  const double mean = static_cast<double>(tmp + sum / n);
  long double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return static_cast<double>(ss / (n - 1));
}

struct NloptDeleter {
  void operator()(nlopt_opt o) const noexcept { nlopt_destroy(o); }
};

struct Objective {
  const Problem* problem;
  int count = 0;
};

double nlopt_objective(unsigned, const double* x, double*, void* data) {
  auto* o = static_cast<Objective*>(data);
  ++o->count;
  return o->problem->reml(x);
}

// lme4's nloptwrap: BOBYQA, xtol_abs 1e-8, ftol_abs 1e-8, maxeval 1e5, with nloptr's defaults
// for the rest (xtol_rel 1e-4, ftol_rel 0, stopval -Inf).
std::vector<double> bobyqa(Objective& obj, std::vector<double> x, const std::vector<double>& lower,
                           const LmmOptions& o, double& fval, std::vector<std::string>& warnings) {
  const unsigned n = static_cast<unsigned>(x.size());
  std::unique_ptr<nlopt_opt_s, NloptDeleter> opt(nlopt_create(NLOPT_LN_BOBYQA, n));
  if (!opt) throw Error("linear mixed model: cannot create NLopt's BOBYQA optimiser");
  const std::vector<double> upper(n, HUGE_VAL), xtol_abs(n, o.xtol_abs);
  nlopt_set_lower_bounds(opt.get(), lower.data());
  nlopt_set_upper_bounds(opt.get(), upper.data());
  nlopt_set_min_objective(opt.get(), nlopt_objective, &obj);
  nlopt_set_stopval(opt.get(), -HUGE_VAL);
  nlopt_set_ftol_rel(opt.get(), 0.0);
  nlopt_set_ftol_abs(opt.get(), o.ftol_abs);
  nlopt_set_xtol_rel(opt.get(), o.xtol_rel);
  nlopt_set_xtol_abs(opt.get(), xtol_abs.data());
  nlopt_set_maxeval(opt.get(), 100000);
  nlopt_set_maxtime(opt.get(), -1.0);
  double f = 0;
  const nlopt_result res = nlopt_optimize(opt.get(), x.data(), &f);
  if (res < 0 || res == NLOPT_MAXEVAL_REACHED)
    warnings.push_back("convergence code " + std::to_string(static_cast<int>(res)) +
                       " from nloptwrap (NLopt BOBYQA)");
  fval = f;
  return x;
}

}  // namespace

std::string lmm_formula(const std::string& by, bool random_slopes) {
  return "rating ~ " + by + " + (1" + (random_slopes ? " + " + by : std::string()) +
         " | participant) + (1 | stimulus)";
}

LinearMixedModel fit_lmm(const RatingTable& table, const std::vector<std::string>& levels,
                         const LmmOptions& options) {
  LinearMixedModel out;
  out.formula = lmm_formula(options.by, options.random_slopes);
  out.levels = levels;
  const int K = static_cast<int>(levels.size());
  if (K < 2)
    throw Error("only " + std::to_string(K) + " level of '" + options.by +
                "': the mixed model needs at least 2 to compare");
  std::map<std::string, int> level_index, part_index, stim_index;
  for (int i = 0; i < K; ++i) level_index[levels[i]] = i;
  for (const auto& r : table.rows) {
    if (!level_index.count(r.group))
      throw Error("level '" + r.group + "' of '" + options.by + "' is not in the level list");
    part_index.emplace(r.participant, 0);
    stim_index.emplace(r.stimulus, 0);
  }
  {
    int i = 0;
    for (auto& [k, v] : part_index) v = i++;
    i = 0;
    for (auto& [k, v] : stim_index) v = i++;
  }
  const int n = static_cast<int>(table.rows.size());
  out.n_obs = static_cast<std::size_t>(n);
  out.n_participants = part_index.size();
  out.n_stimuli = stim_index.size();
  if (part_index.size() < 2)
    throw Error("ratings from only " + std::to_string(part_index.size()) +
                " participant: the participant variance cannot be estimated (the mixed model needs "
                "at least 2)");
  {
    std::vector<std::set<std::string>> stimuli_of(K);
    for (const auto& r : table.rows) stimuli_of[level_index[r.group]].insert(r.stimulus);
    bool more = false;
    for (int i = 0; i < K; ++i) {
      if (stimuli_of[i].empty())
        throw Error("level '" + levels[i] + "' of '" + options.by + "' has no ratings");
      more = more || stimuli_of[i].size() > 1;
    }
    if (!more)
      throw Error("each level of '" + options.by +
                  "' has only one stimulus: the stimulus variance cannot be told apart from the " +
                  options.by + " effect");
  }
  {
    bool varies = false;
    for (const auto& r : table.rows) varies = varies || r.value != table.rows.front().value;
    if (!varies) {
      char value[32] = "";
      if (n) std::snprintf(value, sizeof value, " (%g)", table.rows.front().value);
      throw Error("all " + std::to_string(n) + " ratings are equal" + value +
                  ": there is no variance to model");
    }
  }

  Problem pr;
  pr.n = n;
  pr.p = K;
  pr.y.resize(n);
  pr.cat.resize(n);
  pr.Xlev = MatrixXd::Zero(K, K);
  for (int c = 0; c < K; ++c) {
    pr.Xlev(c, 0) = 1;
    if (c > 0) pr.Xlev(c, c) = 1;
  }
  Term tp, ts;
  tp.group = "participant";
  tp.k = options.random_slopes ? K : 1;
  tp.cnames = {"(Intercept)"};
  if (options.random_slopes)
    for (int c = 1; c < K; ++c) tp.cnames.push_back(options.by + levels[c]);
  tp.nl = static_cast<int>(part_index.size());
  ts.group = "stimulus";
  ts.k = 1;
  ts.cnames = {"(Intercept)"};
  ts.nl = static_cast<int>(stim_index.size());
  for (int r = 0; r < n; ++r) {
    const Rating& row = table.rows[static_cast<std::size_t>(r)];
    pr.y(r) = row.value;
    pr.cat[r] = level_index[row.group];
    tp.g.push_back(part_index[row.participant]);
    ts.g.push_back(stim_index[row.stimulus]);
  }
  // lme4's mkReTrms: terms by decreasing number of levels when a later one has more.
  if (ts.nl > tp.nl) {
    pr.terms = {ts, tp};
  } else {
    pr.terms = {tp, ts};
  }
  std::vector<double> theta;
  for (auto& t : pr.terms) {
    t.theta_offset = static_cast<int>(theta.size());
    for (int c = 0; c < t.k; ++c)
      for (int r = c; r < t.k; ++r) {
        theta.push_back(r == c ? 1.0 : 0.0);
        pr.lower.push_back(r == c ? 0.0 : -inf);
        out.theta_names.push_back(t.group + "." + t.cnames[r] + (r == c ? "" : "." + t.cnames[c]));
      }
    if (n <= t.nl)
      throw Error("every rating has its own " + t.group + ": the " + t.group +
                  " variance cannot be told apart from the residual");
    if (n <= t.q())
      throw Error(std::to_string(n) + " ratings for " + std::to_string(t.q()) +
                  " random effects of the " + t.group +
                  " term: its variances and the residual variance cannot be told apart (lme4 needs "
                  "more ratings than random effects)");
  }
  out.lower = pr.lower;
  pr.big = pr.terms[0].q() >= pr.terms[1].q() ? 0 : 1;
  pr.small = 1 - pr.big;

  // Sufficient statistics.
  pr.XtX = MatrixXd::Zero(K, K);
  pr.Xty = VectorXd::Zero(K);
  for (auto& t : pr.terms) {
    t.M.assign(t.nl, MatrixXd::Zero(t.k, t.k));
    t.ZtX = MatrixXd::Zero(t.q(), K);
    t.Zty = VectorXd::Zero(t.q());
  }
  Term& B = pr.terms[pr.big];
  Term& D = pr.terms[pr.small];
  pr.C = MatrixXd::Zero(D.q(), B.q());
  for (int r = 0; r < n; ++r) {
    const VectorXd x = pr.Xlev.row(pr.cat[r]).transpose();
    pr.XtX += x * x.transpose();
    pr.Xty += x * pr.y(r);
    for (auto& t : pr.terms) {
      const VectorXd z = x.head(t.k);
      const int g = t.g[r];
      t.M[g] += z * z.transpose();
      t.ZtX.middleRows(g * t.k, t.k) += z * x.transpose();
      t.Zty.segment(g * t.k, t.k) += z * pr.y(r);
    }
    pr.C.block(D.g[r] * D.k, B.g[r] * B.k, D.k, B.k) += x.head(D.k) * x.head(B.k).transpose();
  }

  // lme4's mkLmerDevfun starts a model of intercepts only at theta = sqrt(v / v_e): v the variance
  // of the group means (R's var(ave(y, f))) of each grouping factor, v_e = var(y) - sum(v) when > 0.
  if (!options.random_slopes) {
    std::vector<double> v;
    for (const auto& t : pr.terms) {
      std::vector<long double> sum(t.nl, 0.0L);
      std::vector<long> count(t.nl, 0);
      for (int r = 0; r < n; ++r) {
        sum[t.g[r]] += pr.y(r);
        ++count[t.g[r]];
      }
      std::vector<long double> corr(t.nl, 0.0L);
      std::vector<double> mean(t.nl);
      for (int j = 0; j < t.nl; ++j) mean[j] = static_cast<double>(sum[j] / count[j]);
      for (int r = 0; r < n; ++r) corr[t.g[r]] += pr.y(r) - static_cast<long double>(mean[t.g[r]]);
      for (int j = 0; j < t.nl; ++j)
        mean[j] = static_cast<double>(static_cast<long double>(mean[j]) + corr[j] / count[j]);
      std::vector<double> ave(static_cast<std::size_t>(n));
      for (int r = 0; r < n; ++r) ave[static_cast<std::size_t>(r)] = mean[t.g[r]];
      v.push_back(r_var(ave));
    }
    std::vector<double> yv(pr.y.data(), pr.y.data() + n);
    long double sum_v = 0;
    for (double x : v) sum_v += x;
    const double v_e = r_var(yv) - static_cast<double>(sum_v);
    if (std::isfinite(v_e) && v_e > 0)
      for (std::size_t i = 0; i < v.size(); ++i) theta[i] = std::sqrt(v[i] / v_e);
  }

  // Optimise (lme4's optimizeLmer: nloptwrap, restart at the edge, boundary check).
  Objective obj{&pr};
  double fval = 0;
  theta = bobyqa(obj, theta, pr.lower, options, fval, out.warnings);
  {
    std::vector<std::size_t> at_bound;
    for (std::size_t i = 0; i < theta.size(); ++i)
      if (theta[i] == pr.lower[i]) at_bound.push_back(i);
    if (!at_bound.empty()) {
      const double d0 = pr.reml(theta.data());
      bool restart = false;
      for (std::size_t i : at_bound) {
        std::vector<double> th = theta;
        th[i] = pr.lower[i] + 1e-5;
        restart = restart || (pr.reml(th.data()) - d0) / 1e-5 < 0;
      }
      if (restart) theta = bobyqa(obj, theta, pr.lower, options, fval, out.warnings);
    }
  }
  {
    const double boundary_tol = 1e-5;
    std::vector<double> pp = theta;
    bool edge = false;
    for (std::size_t i = 0; i < theta.size(); ++i) {
      const double bdiff = theta[i] - pr.lower[i];
      if (0 < bdiff && bdiff < boundary_tol) {
        edge = true;
        std::vector<double> tmp = pp;
        tmp[i] = pr.lower[i];
        if (pr.reml(tmp.data()) < fval) pp[i] = tmp[i];
      }
    }
    if (edge) theta = pp;
  }
  if (options.random_slopes && options.polish_slopes) {
    LmmOptions tight = options;
    tight.xtol_rel = std::min(options.xtol_rel, 1e-13);
    tight.xtol_abs = std::min(options.xtol_abs, 1e-13);
    tight.ftol_abs = std::min(options.ftol_abs, 1e-14);
    theta = bobyqa(obj, theta, pr.lower, tight, fval, out.warnings);
  }
  out.evaluations = obj.count;
  out.theta = theta;
  const Problem::Solution s = pr.solve(theta.data());
  const double nmp = n - K;
  out.reml = s.ldL2 + s.ldRX2 + nmp * (1.0 + std::log(2.0 * M_PI * s.pwrss / nmp));
  out.sigma = std::sqrt(s.pwrss / nmp);
  const double sigma = out.sigma;
  for (std::size_t i = 0; i < theta.size(); ++i)
    if (pr.lower[i] == 0 && theta[i] < options.singular_tol)
      out.singular_terms.push_back(out.theta_names[i]);
  out.singular = !out.singular_terms.empty();

  // Variance components, as as.data.frame(VarCorr(m)).
  for (const auto& t : pr.terms) {
    const MatrixXd T = factor_of(t, theta.data());
    const MatrixXd S = sigma * sigma * T * T.transpose();
    for (int a = 0; a < t.k; ++a)
      out.variances.push_back({t.group, t.cnames[a], "", S(a, a), std::sqrt(S(a, a))});
    for (int a = 0; a < t.k; ++a)
      for (int b = a + 1; b < t.k; ++b)
        out.variances.push_back(
            {t.group, t.cnames[a], t.cnames[b], S(a, b), S(a, b) / std::sqrt(S(a, a) * S(b, b))});
  }
  out.variances.push_back({"Residual", "", "", sigma * sigma, sigma});

  const Satterthwaite sat(pr, theta, sigma, s);
  out.warnings.insert(out.warnings.end(), sat.warnings.begin(), sat.warnings.end());
  for (int i = 0; i < K; ++i) {
    LmmFixedEffect f;
    f.name = i == 0 ? "(Intercept)" : options.by + levels[i];
    f.estimate = s.beta(i);
    VectorXd L = VectorXd::Zero(K);
    L(i) = 1;
    double var = 0;
    f.df = sat.df(L, &var);
    f.se = std::sqrt(var);
    f.t = f.estimate / f.se;
    f.p = t_p_two_sided(f.t, f.df);
    out.fixed.push_back(f);
  }
  {
    // lmerTest's type III contrasts for a model with one term are its type I ones: rows of
    // t(doolittle(X'X)$L) for the term's columns.
    const MatrixXd Lt = doolittle_L(pr.XtX).transpose();
    out.anova = sat.f_test(Lt.bottomRows(K - 1), sigma);
  }
  for (int i = 0; i < K; ++i) {
    LmmMean m;
    m.level = levels[i];
    const VectorXd L = pr.Xlev.row(i).transpose();
    m.emmean = L.dot(s.beta);
    double var = 0;
    m.df = sat.df(L, &var);
    m.se = std::sqrt(var);
    const double tq = t_quantile_975(m.df);
    m.lower = m.emmean - tq * m.se;
    m.upper = m.emmean + tq * m.se;
    out.means.push_back(m);
  }
  for (int a = 0; a < K; ++a)
    for (int b = a + 1; b < K; ++b) {
      LmmContrast c;
      c.a = static_cast<std::size_t>(a);
      c.b = static_cast<std::size_t>(b);
      const VectorXd L = (pr.Xlev.row(a) - pr.Xlev.row(b)).transpose();
      c.estimate = L.dot(s.beta);
      double var = 0;
      c.df = sat.df(L, &var);
      c.se = std::sqrt(var);
      c.t = c.estimate / c.se;
      c.p = std::isfinite(c.t) && c.df >= 1 ? ptukey(std::sqrt(2.0) * std::abs(c.t), K, c.df, false)
                                            : std::nan("");
      out.contrasts.push_back(c);
    }
  return out;
}

}  // namespace natlab::analysis
