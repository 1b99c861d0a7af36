// Cumulative link mixed model (logit) with crossed random intercepts, by the Laplace
// approximation, as R's ordinal::clmm (ordinal_model.hpp).
//
// Notation. Observation i has response category y, fixed level l, participant and stimulus.
// Its linear shift is s = beta[l] + tau_K u_K[k] + tau_G u_G[g] with u standard normal, where K is
// the grouping factor with fewer levels and G the other (the Schur complement below eliminates
// the larger, diagonal block). With eta_u = theta_y - s and eta_l = theta_{y-1} - s,
// P(y) = F(eta_u) - F(eta_l), F the logistic cdf. The conditional modes u^ minimise
//   f(u) = sum_i l_i + |u|^2 / 2,   l_i = -log P(y_i),
// and the Laplace objective is  NLA = f(u^) + log det(H) / 2,  H = I + A' W A, A the n x q
// matrix with tau_K at (i, k_i) and tau_G at (i, g_i), W = diag(d2 l_i / ds^2). (clmm's
// getNLA: nll.u + determinant(L) - q/2 log(2 pi), where nll.u holds the q/2 log(2 pi).)
//
// Gradient of NLA: by the envelope theorem f's share is df/dp at fixed u; log det H changes with p
// directly and through u^, du^/dp = -H^-1 d(grad_u f)/dp. With h_i = a_i' H^-1 a_i,
//   dNLA/dp = df/dp|u + sum_i h_i dw_i/dp|u / 2 + tr(H^-1 dH/dp|W) / 2 - z' d(grad_u f)/dp|u,
//   z = H^-1 r / 2,  r = sum_i h_i (dw_i/ds) a_i,
// each a sum over observations once H^-1's blocks are known: one gradient costs one pass over the
// data and one solve. Tests check it against finite differences.
#include "analysis/ordinal_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "core/error.hpp"

namespace natlab::analysis {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double inf = std::numeric_limits<double>::infinity();

// The logistic cdf F, density f = F(1 - F) and its derivatives f' = f(1 - 2F), f'' = f(1 - 6f).
struct Logistic {
  double F = 0, Fc = 1, f = 0, f1 = 0, f2 = 0;  // Fc = 1 - F, accurate in the upper tail
};
Logistic logistic(double x) {
  Logistic r;
  if (x == inf) {
    r.F = 1;
    r.Fc = 0;
    return r;
  }
  if (x == -inf) return r;
  const double e = std::exp(-std::abs(x));
  const double big = 1 / (1 + e), small = e / (1 + e);  // F(|x|), F(-|x|)
  r.F = x >= 0 ? big : small;
  r.Fc = x >= 0 ? small : big;
  r.f = big * small;
  r.f1 = r.f * (r.Fc - r.F);
  r.f2 = r.f * (1 - 6 * r.f);
  return r;
}

// One observation's -log P(y) and its derivatives in s and in the two thresholds.
struct ObsTerms {
  double l = 0;                  // -log P
  double d1 = 0, w = 0, w3 = 0;  // dl/ds, d2l/ds2, d3l/ds3
  double dl_u = 0, dl_l = 0;     // dl/dtheta_upper, dl/dtheta_lower
  double dd1_u = 0, dd1_l = 0;   // d(d1)/dtheta
  double dw_u = 0, dw_l = 0;     // d(w)/dtheta
};

// eta_u = theta_y - s (inf for the top category), eta_l = theta_{y-1} - s (-inf for the bottom).
// Returns false where P(y) is not positive (thresholds out of order, or beyond double range).
bool obs_terms(double eta_u, double eta_l, bool derivatives, ObsTerms& t) {
  const Logistic U = logistic(eta_u), L = logistic(eta_l);
  const double p = eta_l > 0 ? L.Fc - U.Fc : U.F - L.F;
  if (!(p > 0) || !std::isfinite(p)) return false;
  t.l = -std::log(p);
  t.d1 = (U.f - L.f) / p;
  const double e = (U.f1 - L.f1) / p;
  t.w = t.d1 * t.d1 - e;
  if (!derivatives) return true;
  t.dl_u = -U.f / p;
  t.dl_l = L.f / p;
  t.dd1_u = (U.f1 - t.d1 * U.f) / p;
  t.dd1_l = (-L.f1 + t.d1 * L.f) / p;
  const double de_u = (U.f2 - e * U.f) / p, de_l = (-L.f2 + e * L.f) / p;
  t.dw_u = 2 * t.d1 * t.dd1_u - de_u;
  t.dw_l = 2 * t.d1 * t.dd1_l - de_l;
  t.w3 = -(t.dw_u + t.dw_l);
  return true;
}

// H = I + A'WA in blocks [[D_K, B], [B', D_G]] with D_K, D_G diagonal; solved through the Schur
// complement M = D_K - B D_G^-1 B' (size of the smaller factor).
struct BlockHessian {
  VectorXd dK, dG;
  MatrixXd B;
  Eigen::LLT<MatrixXd> llt;
  bool factor() {
    MatrixXd M = -B * dG.cwiseInverse().asDiagonal() * B.transpose();
    M.diagonal() += dK;
    llt.compute(M);
    return llt.info() == Eigen::Success;
  }
  // x = H^-1 [gK; gG]
  void solve(const VectorXd& gK, const VectorXd& gG, VectorXd& xK, VectorXd& xG) const {
    const VectorXd tG = gG.cwiseQuotient(dG);
    xK = llt.solve(gK - B * tG);
    xG = (gG - B.transpose() * xK).cwiseQuotient(dG);
  }
  double log_det() const {
    double s = dG.array().log().sum();
    const MatrixXd& L = llt.matrixLLT();
    for (Eigen::Index i = 0; i < L.rows(); ++i) s += 2 * std::log(L(i, i));
    return s;
  }
};

class LaplaceObjective {
 public:
  LaplaceObjective(const OrdinalData& d, bool fixed) : d_(d), fixed_(fixed) {
    n_theta_ = d.n_categories - 1;
    n_beta_ = fixed ? d.n_levels - 1 : 0;
    k_is_stimulus_ = d.n_stimuli <= d.n_participants;
    nK_ = k_is_stimulus_ ? d.n_stimuli : d.n_participants;
    nG_ = k_is_stimulus_ ? d.n_participants : d.n_stimuli;
    const std::size_t n = d.y.size();
    k_.resize(n);
    g_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      k_[i] = k_is_stimulus_ ? d.stimulus[i] : d.participant[i];
      g_[i] = k_is_stimulus_ ? d.participant[i] : d.stimulus[i];
    }
    uK_ = VectorXd::Zero(nK_);
    uG_ = VectorXd::Zero(nG_);
    terms_.resize(n);
  }
  int n_par() const { return n_theta_ + n_beta_ + 2; }
  int n_theta() const { return n_theta_; }
  int n_beta() const { return n_beta_; }
  int evaluations() const { return evaluations_; }

  // NLA at par = (theta, beta, tau_stimulus, tau_participant); gradient if asked. inf where the
  // thresholds are out of order.
  double operator()(const VectorXd& par, VectorXd* grad) {
    ++evaluations_;
    for (Eigen::Index j = 0; j < par.size(); ++j)
      if (!std::isfinite(par[j])) return inf;
    for (int j = 1; j < n_theta_; ++j)
      if (!(par[j] > par[j - 1])) return inf;
    const double tS = par[n_theta_ + n_beta_], tP = par[n_theta_ + n_beta_ + 1];
    tK_ = k_is_stimulus_ ? tS : tP;
    tG_ = k_is_stimulus_ ? tP : tS;
    par_ = par;
    if (!inner()) {
      // A warm start from far away can fail where a cold one succeeds.
      uK_.setZero();
      uG_.setZero();
      if (!inner()) return inf;
    }
    double value = f_ + 0.5 * H_.log_det();
    if (grad) gradient(*grad);
    return value;
  }

 private:
  const OrdinalData& d_;
  bool fixed_;
  int n_theta_ = 0, n_beta_ = 0, nK_ = 0, nG_ = 0;
  bool k_is_stimulus_ = true;
  std::vector<int> k_, g_;
  VectorXd uK_, uG_, par_;
  double tK_ = 0, tG_ = 0, f_ = 0;
  BlockHessian H_;
  std::vector<ObsTerms> terms_;
  int evaluations_ = 0;

  double shift(std::size_t i, const VectorXd& uK, const VectorXd& uG) const {
    const int l = fixed_ ? d_.level[i] : 0;
    return (l > 0 ? par_[n_theta_ + l - 1] : 0.0) + tK_ * uK[k_[i]] + tG_ * uG[g_[i]];
  }
  double eta_u(std::size_t i, double s) const {
    return d_.y[i] < n_theta_ ? par_[d_.y[i]] - s : inf;
  }
  double eta_l(std::size_t i, double s) const { return d_.y[i] > 0 ? par_[d_.y[i] - 1] - s : -inf; }

  // f(u) with the terms of every observation; false where some P(y) is 0.
  bool evaluate_f(const VectorXd& uK, const VectorXd& uG, bool derivatives, double& f) {
    f = 0.5 * (uK.squaredNorm() + uG.squaredNorm());
    for (std::size_t i = 0; i < d_.y.size(); ++i) {
      const double s = shift(i, uK, uG);
      if (!obs_terms(eta_u(i, s), eta_l(i, s), derivatives, terms_[i])) return false;
      f += terms_[i].l;
    }
    return std::isfinite(f);
  }

  void build_hessian(VectorXd& gK, VectorXd& gG) {
    gK = uK_;
    gG = uG_;
    H_.dK = VectorXd::Ones(nK_);
    H_.dG = VectorXd::Ones(nG_);
    H_.B = MatrixXd::Zero(nK_, nG_);
    for (std::size_t i = 0; i < d_.y.size(); ++i) {
      const ObsTerms& t = terms_[i];
      gK[k_[i]] += tK_ * t.d1;
      gG[g_[i]] += tG_ * t.d1;
      H_.dK[k_[i]] += tK_ * tK_ * t.w;
      H_.dG[g_[i]] += tG_ * tG_ * t.w;
      H_.B(k_[i], g_[i]) += tK_ * tG_ * t.w;
    }
  }

  // Newton with step halving for the conditional modes (clmm's update.u), to max |grad| < 1e-10
  // or until no step lowers f (the floor of rounding); leaves f_, terms_ (with derivatives) and
  // H_ at the mode. clmm stops at max |grad| < 1e-4 (gradTol), which makes its objective
  // slightly rough (docs/analysis.md).
  bool inner() {
    double f = 0;
    if (!evaluate_f(uK_, uG_, false, f)) return false;
    VectorXd gK, gG, sK, sG, tryK, tryG;
    for (int it = 0; it < 100; ++it) {
      build_hessian(gK, gG);  // terms_ are those of (uK_, uG_) here
      const double max_grad = std::max(gK.lpNorm<Eigen::Infinity>(), gG.lpNorm<Eigen::Infinity>());
      if (max_grad < 1e-10) break;
      if (!H_.factor()) return false;
      H_.solve(gK, gG, sK, sG);
      if (max_grad <
          1e-5) {  // f is convex in u: from here Newton converges quadratically, f changes by rounding
        uK_ -= sK;
        uG_ -= sG;
        if (max_grad < 1e-8) break;
        if (!evaluate_f(uK_, uG_, false, f)) return false;
        continue;
      }
      double step = 1, f_try = inf;
      bool found = false;
      for (int half = 0; half < 40 && !found; ++half, step /= 2) {
        tryK = uK_ - step * sK;
        tryG = uG_ - step * sG;
        found = evaluate_f(tryK, tryG, false, f_try) && f_try <= f + 1e-14 * std::abs(f);
      }
      if (!found) break;  // terms_ are re-evaluated at (uK_, uG_) below
      uK_ = tryK;
      uG_ = tryG;
      f = f_try;
    }
    if (!evaluate_f(uK_, uG_, true, f_)) return false;
    build_hessian(gK, gG);
    return H_.factor();
  }

  void gradient(VectorXd& grad) {
    const Eigen::Index p = n_par();
    grad = VectorXd::Zero(p);
    const int iS = n_theta_ + n_beta_, iP = iS + 1;
    const int iK = k_is_stimulus_ ? iS : iP, iG = k_is_stimulus_ ? iP : iS;
    // Blocks of C = H^-1: C_KK = M^-1, C_KG = -M^-1 B D_G^-1, diag C_GG = 1/D_G + diag(B' M^-1 B)/D_G^2.
    const MatrixXd Minv = H_.llt.solve(MatrixXd::Identity(nK_, nK_));
    const MatrixXd Y = Minv * H_.B;
    VectorXd cGG(nG_);
    for (int g = 0; g < nG_; ++g)
      cGG[g] = 1 / H_.dG[g] + H_.B.col(g).dot(Y.col(g)) / (H_.dG[g] * H_.dG[g]);
    auto cKG = [&](int k, int g) { return -Y(k, g) / H_.dG[g]; };
    const std::size_t n = d_.y.size();
    std::vector<double> h(n);
    VectorXd rK = VectorXd::Zero(nK_), rG = VectorXd::Zero(nG_);
    for (std::size_t i = 0; i < n; ++i) {
      const int k = k_[i], g = g_[i];
      h[i] = tK_ * tK_ * Minv(k, k) + tG_ * tG_ * cGG[g] + 2 * tK_ * tG_ * cKG(k, g);
      rK[k] += h[i] * terms_[i].w3 * tK_;
      rG[g] += h[i] * terms_[i].w3 * tG_;
    }
    VectorXd zK, zG;
    H_.solve(rK, rG, zK, zG);
    for (std::size_t i = 0; i < n; ++i) {
      const ObsTerms& t = terms_[i];
      const int k = k_[i], g = g_[i];
      const double za = tK_ * zK[k] + tG_ * zG[g];
      const int y = d_.y[i];
      if (y < n_theta_) grad[y] += t.dl_u + 0.5 * h[i] * t.dw_u - 0.5 * za * t.dd1_u;
      if (y > 0) grad[y - 1] += t.dl_l + 0.5 * h[i] * t.dw_l - 0.5 * za * t.dd1_l;
      const double common =
          t.d1 + 0.5 * h[i] * t.w3 - 0.5 * za * t.w;  // d/ds of the terms through s
      if (fixed_ && d_.level[i] > 0) grad[n_theta_ + d_.level[i] - 1] += common;
      grad[iK] += common * uK_[k] - 0.5 * t.d1 * zK[k] + t.w * (Minv(k, k) * tK_ + cKG(k, g) * tG_);
      grad[iG] += common * uG_[g] - 0.5 * t.d1 * zG[g] + t.w * (cGG[g] * tG_ + cKG(k, g) * tK_);
    }
  }
};

void check_data(const OrdinalData& d, bool fixed) {
  const std::size_t n = d.y.size();
  if (d.level.size() != n || d.participant.size() != n || d.stimulus.size() != n)
    throw Error("ordinal model: the data's columns differ in length");
  if (n == 0) throw Error("ordinal model: no observations");
  std::vector<long> cat(std::max(d.n_categories, 0)), lev(std::max(d.n_levels, 0)),
      par(std::max(d.n_participants, 0)), sti(std::max(d.n_stimuli, 0));
  for (std::size_t i = 0; i < n; ++i) {
    if (d.y[i] < 0 || d.y[i] >= d.n_categories || d.level[i] < 0 || d.level[i] >= d.n_levels ||
        d.participant[i] < 0 || d.participant[i] >= d.n_participants || d.stimulus[i] < 0 ||
        d.stimulus[i] >= d.n_stimuli)
      throw Error("ordinal model: observation " + std::to_string(i + 1) +
                  " has a code out of range");
    ++cat[d.y[i]];
    ++lev[d.level[i]];
    ++par[d.participant[i]];
    ++sti[d.stimulus[i]];
  }
  if (d.n_categories < 2)
    throw Error(
        "ordinal model: the ratings use only one value, so there is no threshold to estimate");
  for (int j = 0; j < d.n_categories; ++j)
    if (!cat[j])
      throw Error("ordinal model: response category " + std::to_string(j + 1) +
                  " is never observed");
  if (d.n_participants < 3 || d.n_stimuli < 3)
    throw Error(
        "ordinal model: needs at least 3 participants and 3 stimuli (a random effect needs 3 "
        "levels, as in R's clmm); got " +
        std::to_string(d.n_participants) + " and " + std::to_string(d.n_stimuli));
  for (auto c : par)
    if (!c) throw Error("ordinal model: a participant has no observations");
  for (auto c : sti)
    if (!c) throw Error("ordinal model: a stimulus has no observations");
  if (fixed) {
    if (d.n_levels < 2)
      throw Error("ordinal model: needs at least 2 levels to estimate their effects");
    for (int l = 0; l < d.n_levels; ++l)
      if (!lev[l])
        throw Error("ordinal model: level " + std::to_string(l + 1) + " has no observations");
  }
}

// Central differences of the analytic gradient, symmetrised.
MatrixXd numeric_hessian(LaplaceObjective& obj, const VectorXd& x) {
  const Eigen::Index p = x.size();
  MatrixXd Hs(p, p);
  VectorXd gp, gm;
  for (Eigen::Index j = 0; j < p; ++j) {
    const double h = 1e-5 * std::max(1.0, std::abs(x[j]));
    VectorXd xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    const double fp = obj(xp, &gp), fm = obj(xm, &gm);
    if (!std::isfinite(fp) || !std::isfinite(fm))
      return MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
    Hs.col(j) = (gp - gm) / (2 * h);
  }
  return (Hs + Hs.transpose()) / 2;
}

}  // namespace

double clmm_objective(const OrdinalData& data, bool fixed_effects, const std::vector<double>& par,
                      std::vector<double>* gradient) {
  check_data(data, fixed_effects);
  LaplaceObjective obj(data, fixed_effects);
  if (static_cast<int>(par.size()) != obj.n_par())
    throw Error("ordinal model: wrong number of parameters");
  VectorXd x = Eigen::Map<const VectorXd>(par.data(), static_cast<Eigen::Index>(par.size())), g;
  const double v = obj(x, gradient ? &g : nullptr);
  if (gradient) gradient->assign(g.data(), g.data() + g.size());
  return v;
}

ClmmFit fit_clmm(const OrdinalData& data, const ClmmOptions& options) {
  check_data(data, options.fixed_effects);
  LaplaceObjective obj(data, options.fixed_effects);
  const int p = obj.n_par(), nt = obj.n_theta(), nb = obj.n_beta();
  // Start: thresholds at the logits of the cumulative proportions, no effects, both SDs 1 (clmm
  // starts its SDs at 1 too, its thresholds and effects at a fit without random effects).
  VectorXd x = VectorXd::Zero(p);
  {
    std::vector<double> count(data.n_categories);
    for (int y : data.y) ++count[y];
    double cum = 0;
    for (int j = 0; j < nt; ++j) {
      cum += count[j] / data.y.size();
      x[j] = std::log(cum / (1 - cum));
    }
    x[nt + nb] = x[nt + nb + 1] = 1;
  }
  VectorXd g, g_new;
  double f = obj(x, &g);
  if (!std::isfinite(f)) throw Error("ordinal model: the likelihood is not finite at the start");
  // BFGS on the inverse Hessian, backtracking (Armijo) line search; SDs are free in sign (the
  // objective is even in each SD), reported as absolute values.
  MatrixXd Hinv = MatrixXd::Identity(p, p);
  bool scaled = false;
  int it = 0;
  for (; it < options.max_iterations && g.lpNorm<Eigen::Infinity>() > options.gradient_tol; ++it) {
    VectorXd dir = -Hinv * g;
    if (dir.dot(g) >= 0) {  // not a descent direction: restart from steepest descent
      Hinv.setIdentity();
      dir = -g;
    }
    const double max_step = dir.lpNorm<Eigen::Infinity>();
    double step = max_step > 2 ? 2 / max_step : 1;  // no more than 2 on the logit scale at once
    double f_new = inf;
    VectorXd x_new;
    for (int k = 0; k < 60; ++k, step /= 2) {
      x_new = x + step * dir;
      f_new = obj(x_new, &g_new);
      if (std::isfinite(f_new) && f_new <= f + 1e-4 * step * g.dot(dir)) break;
      f_new = inf;
    }
    if (!std::isfinite(f_new)) break;  // no decrease: leave it to the Newton steps below
    const VectorXd s = x_new - x, yv = g_new - g;
    const double sy = s.dot(yv);
    if (sy > 1e-12 * s.norm() * yv.norm()) {
      if (!scaled) {
        Hinv *= sy / yv.squaredNorm();
        scaled = true;
      }
      const double rho = 1 / sy;
      const MatrixXd I = MatrixXd::Identity(p, p);
      Hinv = (I - rho * s * yv.transpose()) * Hinv * (I - rho * yv * s.transpose()) +
             rho * s * s.transpose();
    }
    x = x_new;
    f = f_new;
    g = g_new;
  }
  // Newton steps on a finite-difference Hessian of the analytic gradient: the last digits.
  MatrixXd Hess;
  for (int k = 0; k < 8; ++k) {
    Hess = numeric_hessian(obj, x);
    if (!Hess.allFinite()) break;
    Eigen::LDLT<MatrixXd> ldlt(Hess);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) break;
    const VectorXd step = ldlt.solve(g);
    double t = 1, f_new = inf;
    VectorXd x_new;
    for (int h = 0; h < 30; ++h, t /= 2) {
      x_new = x - t * step;
      f_new = obj(x_new, &g_new);
      if (std::isfinite(f_new) &&
          (f_new <= f || g_new.lpNorm<Eigen::Infinity>() < g.lpNorm<Eigen::Infinity>()))
        break;
      f_new = inf;
    }
    if (!std::isfinite(f_new)) break;
    const bool small = step.lpNorm<Eigen::Infinity>() < 1e-10;
    x = x_new;
    f = f_new;
    g = g_new;
    if (small || g.lpNorm<Eigen::Infinity>() < 1e-10) break;
  }
  f = obj(x, &g);  // leaves the modes at the estimate
  const double max_grad = g.lpNorm<Eigen::Infinity>();
  if (!(max_grad < std::max(options.gradient_tol, 1e-4)))
    throw Error("ordinal model: the fit did not converge (max |gradient| " +
                std::to_string(max_grad) + " after " + std::to_string(it) + " iterations)");
  for (int j = 0; j < nt + nb; ++j)
    if (std::abs(x[j]) > 30)
      throw Error(
          "ordinal model: an estimate is not finite (a threshold or effect beyond 30 on the logit "
          "scale: a level or a "
          "rating value at one end with no overlap?)");

  ClmmFit fit;
  fit.n = data.y.size();
  fit.thresholds.assign(x.data(), x.data() + nt);
  fit.effects.assign(x.data() + nt, x.data() + nt + nb);
  fit.sd_stimulus = std::abs(x[nt + nb]);
  fit.sd_participant = std::abs(x[nt + nb + 1]);
  fit.stimulus_at_boundary = fit.sd_stimulus < 1e-3;
  fit.participant_at_boundary = fit.sd_participant < 1e-3;
  fit.log_likelihood = -f;
  fit.max_gradient = max_grad;
  fit.iterations = it;
  // Standard errors: the Hessian over the parameters not at the boundary (clmm: paratBoundary2).
  Hess = numeric_hessian(obj, x);
  obj(x, &g);
  std::vector<int> keep;
  for (int j = 0; j < p; ++j)
    if (!((j == nt + nb && fit.stimulus_at_boundary) ||
          (j == nt + nb + 1 && fit.participant_at_boundary)))
      keep.push_back(j);
  const Eigen::Index m = static_cast<Eigen::Index>(keep.size());
  MatrixXd Hk(m, m);
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = 0; b < m; ++b) Hk(a, b) = Hess(keep[a], keep[b]);
  Eigen::LLT<MatrixXd> llt(Hk);
  if (!Hk.allFinite() || llt.info() != Eigen::Success)
    throw Error(
        "ordinal model: the Hessian at the estimate is not positive definite, so there are no "
        "standard errors");
  const MatrixXd V = llt.solve(MatrixXd::Identity(m, m));
  const int nf = nt + nb;
  fit.vcov.resize(static_cast<std::size_t>(nf) * nf);
  for (int a = 0; a < nf; ++a)
    for (int b = 0; b < nf; ++b) fit.vcov[static_cast<std::size_t>(a) * nf + b] = V(a, b);
  for (int j = 0; j < nf; ++j)
    (j < nt ? fit.threshold_se : fit.effect_se).push_back(std::sqrt(V(j, j)));
  fit.evaluations = obj.evaluations();
  return fit;
}

OrdinalAnalysis analyze_ordinal(const RatingTable& table, const std::vector<std::string>& levels,
                                double conf_level, int scale_min, int scale_max) {
  OrdinalAnalysis a;
  a.levels = levels;
  a.conf_level = conf_level;
  std::map<std::string, int> level_index;
  for (std::size_t i = 0; i < levels.size(); ++i) level_index[levels[i]] = static_cast<int>(i);
  std::set<double> values;
  std::map<std::string, int> participants, stimuli;
  std::vector<const Rating*> rows;
  for (const auto& r : table.rows) {
    if (!level_index.count(r.group)) continue;
    rows.push_back(&r);
    values.insert(r.value);
    participants.emplace(r.participant, 0);
    stimuli.emplace(r.stimulus, 0);
  }
  if (rows.empty()) throw Error("ordinal model: no ratings");
  if (values.size() < 2)
    throw Error("ordinal model: every rating is " +
                std::to_string(static_cast<long>(*values.begin())) +
                ", so there is no threshold between rating values to estimate");
  if (levels.size() < 2)
    throw Error("ordinal model: needs at least 2 levels, got " + std::to_string(levels.size()));
  if (participants.size() < 3)
    throw Error(
        "ordinal model: needs at least 3 participants (a random effect needs 3 levels, as in R's "
        "clmm); got " +
        std::to_string(participants.size()));
  if (stimuli.size() < 3)
    throw Error(
        "ordinal model: needs at least 3 stimuli (a random effect needs 3 levels, as in R's clmm); "
        "got " +
        std::to_string(stimuli.size()));
  a.rating_values.assign(values.begin(), values.end());
  std::string unused;
  for (int v = scale_min; v <= scale_max; ++v)
    if (!values.count(v)) unused += (unused.empty() ? "" : ", ") + std::to_string(v);
  if (!unused.empty())
    a.notes.push_back("Ordinal model: rating value(s) " + unused + " of the " +
                      std::to_string(scale_min) + "\u2013" + std::to_string(scale_max) +
                      " scale were never given, so the model has thresholds only between the " +
                      std::to_string(values.size()) + " values used (as R's ordered(rating)).");
  int next = 0;
  for (auto& [id, idx] : participants) idx = next++;
  next = 0;
  for (auto& [id, idx] : stimuli) idx = next++;
  std::map<double, int> cat;
  for (double v : values) cat.emplace(v, static_cast<int>(cat.size()));
  OrdinalData d;
  d.n_categories = static_cast<int>(values.size());
  d.n_levels = static_cast<int>(levels.size());
  d.n_participants = static_cast<int>(participants.size());
  d.n_stimuli = static_cast<int>(stimuli.size());
  std::vector<std::set<int>> used(levels.size());
  for (const Rating* r : rows) {
    d.y.push_back(cat[r->value]);
    d.level.push_back(level_index[r->group]);
    d.participant.push_back(participants[r->participant]);
    d.stimulus.push_back(stimuli[r->stimulus]);
    used[level_index[r->group]].insert(cat[r->value]);
  }
  for (std::size_t l = 0; l < levels.size(); ++l) {
    if (used[l].empty()) throw Error("ordinal model: level '" + levels[l] + "' has no ratings");
    if (used[l].size() == 1 && (*used[l].begin() == 0 || *used[l].begin() == d.n_categories - 1))
      throw Error("ordinal model: every rating of level '" + levels[l] + "' is the " +
                  (*used[l].begin() == 0 ? std::string("lowest") : std::string("highest")) +
                  " value, so its effect has no finite estimate");
  }
  ClmmOptions full;
  a.fit = fit_clmm(d, full);
  ClmmOptions null = full;
  null.fixed_effects = false;
  a.null_fit = fit_clmm(d, null);
  a.lr = 2 * (a.fit.log_likelihood - a.null_fit.log_likelihood);
  a.lr_df = static_cast<double>(levels.size() - 1);
  a.lr_p = a.lr >= 0 ? boost::math::cdf(boost::math::complement(
                           boost::math::chi_squared_distribution<double>(a.lr_df), a.lr))
                     : 1.0;
  const int nt = static_cast<int>(a.fit.thresholds.size()),
            nf = nt + static_cast<int>(a.fit.effects.size());
  const boost::math::normal_distribution<double> normal;
  const double zc = boost::math::quantile(boost::math::complement(normal, (1 - conf_level) / 2));
  auto beta = [&](std::size_t l) { return l ? a.fit.effects[l - 1] : 0.0; };
  auto cov = [&](std::size_t l, std::size_t m) {
    if (!l || !m) return 0.0;
    return a.fit.vcov[static_cast<std::size_t>(nt + l - 1) * nf + (nt + m - 1)];
  };
  for (std::size_t b = 0; b < levels.size(); ++b)
    for (std::size_t l = b + 1; l < levels.size(); ++l) {
      OrdinalContrast c;
      c.a = l;
      c.b = b;
      c.estimate = beta(l) - beta(b);
      c.se = std::sqrt(cov(l, l) + cov(b, b) - 2 * cov(l, b));
      c.z = c.estimate / c.se;
      c.p = 2 * boost::math::cdf(boost::math::complement(normal, std::abs(c.z)));
      c.lower = c.estimate - zc * c.se;
      c.upper = c.estimate + zc * c.se;
      c.odds_ratio = std::exp(c.estimate);
      c.or_lower = std::exp(c.lower);
      c.or_upper = std::exp(c.upper);
      a.contrasts.push_back(c);
    }
  // Tukey's order: (1,0), (2,0), ..., (2,1), ...: sort by b, then a.
  std::stable_sort(a.contrasts.begin(), a.contrasts.end(),
                   [](const OrdinalContrast& x, const OrdinalContrast& y) {
                     return x.b != y.b ? x.b < y.b : x.a < y.a;
                   });
  return a;
}

}  // namespace natlab::analysis
