// Power by simulation (power.hpp).
#include "analysis/power.hpp"

#include <algorithm>
#include <atomic>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/non_central_f.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "analysis/anova.hpp"
#include "analysis/figure.hpp"
#include "analysis/format.hpp"
#include "analysis/mixed_model.hpp"
#include "analysis/ordinal_model.hpp"
#include "analysis/studentized_range.hpp"
#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"

namespace natlab::analysis {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// One simulated study's ratings, as analysis inputs.
struct Study {
  Groups groups;      // ratings per level, for the ANOVA and Tukey
  OrdinalData data;   // the same ratings coded for the ordinal model
  RatingTable table;  // and as rows, for the linear mixed model (with_table)
};

Study simulate_study(const PowerDesign& d, const PowerEffects& e, int participants,
                     std::uint64_t seed, bool with_table) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Study s;
  const int k = static_cast<int>(d.levels.size());
  s.groups.resize(k);
  std::vector<double> a(participants);
  for (double& x : a) x = e.sd_participant * normal(rng);
  int n_stimuli = 0;
  for (int l = 0; l < k; ++l) n_stimuli += d.stimuli[l];
  std::vector<double> b(n_stimuli);
  for (double& x : b) x = e.sd_stimulus * normal(rng);
  OrdinalData& o = s.data;
  o.n_categories = d.scale_max - d.scale_min + 1;
  o.n_levels = k;
  o.n_participants = participants;
  o.n_stimuli = n_stimuli;
  for (int p = 0; p < participants; ++p) {
    int stim = 0;
    for (int l = 0; l < k; ++l)
      for (int j = 0; j < d.stimuli[l]; ++j, ++stim)
        for (int r = 0; r < d.repetitions; ++r) {
          double v = e.means[l] + a[p] + b[stim] + e.sd_residual * normal(rng);
          if (d.discrete)
            v = std::clamp(std::round(v), static_cast<double>(d.scale_min),
                           static_cast<double>(d.scale_max));
          s.groups[l].push_back(v);
          if (with_table) {
            Rating row;
            row.participant = "p" + std::to_string(p);
            row.stimulus = "s" + std::to_string(stim);
            row.group = d.levels[l];
            row.value = v;
            s.table.rows.push_back(std::move(row));
          }
          if (d.discrete) {
            o.y.push_back(static_cast<int>(v) - d.scale_min);
            o.level.push_back(l);
            o.participant.push_back(p);
            o.stimulus.push_back(stim);
          }
        }
  }
  return s;
}

// The ordinal model's likelihood-ratio test on a simulated study; the categories that nobody
// used are dropped first (as R's ordered(rating) would). Throws where the model cannot be fitted.
double clmm_lr_p(OrdinalData d) {
  std::vector<int> used(d.n_categories, 0), code(d.n_categories, -1);
  for (int y : d.y) used[y] = 1;
  int next = 0;
  for (int j = 0; j < d.n_categories; ++j)
    if (used[j]) code[j] = next++;
  for (int& y : d.y) y = code[y];
  d.n_categories = next;
  ClmmOptions full, null;
  null.fixed_effects = false;
  const ClmmFit m = fit_clmm(d, full), m0 = fit_clmm(d, null);
  const double lr = std::max(0.0, 2 * (m.log_likelihood - m0.log_likelihood));
  return boost::math::cdf(
      boost::math::complement(boost::math::chi_squared_distribution<double>(d.n_levels - 1), lr));
}

struct Tally {
  long anova = 0, any = 0, clmm = 0, clmm_failed = 0, lmm = 0, lmm_failed = 0;
  std::vector<long> pairs;
};

}  // namespace

void PowerDesign::validate() const {
  if (levels.size() < 2)
    throw Error("power: the design needs at least 2 levels (categories with stimuli), got " +
                std::to_string(levels.size()));
  if (stimuli.size() != levels.size()) throw Error("power: one stimulus count per level");
  for (std::size_t l = 0; l < levels.size(); ++l)
    if (stimuli[l] < 1) throw Error("power: level '" + levels[l] + "' has no stimuli");
  if (repetitions < 1)
    throw Error("power: repetitions must be at least 1, not " + std::to_string(repetitions));
  if (scale_max <= scale_min) throw Error("power: the rating scale needs at least 2 values");
}

void PowerEffects::validate(const PowerDesign& design) const {
  if (means.size() != design.levels.size()) throw Error("power: one mean per level");
  for (double m : means)
    if (!std::isfinite(m)) throw Error("power: a level's mean is not a finite number");
  auto check_sd = [](double v, const char* what) {
    if (!(v >= 0) || !std::isfinite(v))
      throw Error(std::string("power: ") + what + " must be a finite number >= 0");
  };
  check_sd(sd_participant, "the participant SD");
  check_sd(sd_stimulus, "the stimulus SD");
  check_sd(sd_residual, "the residual SD");
  if (sd_residual == 0 && !design.discrete) throw Error("power: the residual SD must be > 0");
}

void PowerOptions::validate() const {
  if (participants.empty()) throw Error("power: the list of participant numbers is empty");
  for (int n : participants)
    if (n < 2)
      throw Error("power: a study needs at least 2 participants, not " + std::to_string(n));
  if (simulations < 1)
    throw Error("power: the number of simulations must be at least 1, not " +
                std::to_string(simulations));
  if (!(alpha > 0 && alpha < 1)) throw Error("power: alpha must be between 0 and 1");
  if (!anova && !tukey && !clmm && !lmm) throw Error("power: no analysis chosen");
  if (threads < 1) throw Error("power: threads must be at least 1");
}

double anova_power(const std::vector<long>& n, const std::vector<double>& means, double sd,
                   double alpha) {
  long total = 0;
  double mean = 0;
  for (std::size_t i = 0; i < n.size(); ++i) total += n[i], mean += n[i] * means[i];
  mean /= static_cast<double>(total);
  double lambda = 0;
  for (std::size_t i = 0; i < n.size(); ++i) lambda += n[i] * (means[i] - mean) * (means[i] - mean);
  lambda /= sd * sd;
  const double df1 = static_cast<double>(n.size() - 1),
               df2 = static_cast<double>(total) - static_cast<double>(n.size());
  const double crit = boost::math::quantile(
      boost::math::complement(boost::math::fisher_f_distribution<double>(df1, df2), alpha));
  if (lambda == 0) return alpha;
  return boost::math::cdf(boost::math::complement(
      boost::math::non_central_f_distribution<double>(df1, df2, lambda), crit));
}

double power_mc_se(double p, long n) { return std::sqrt(p * (1 - p) / static_cast<double>(n)); }

PowerResult simulate_power(const PowerDesign& design, const PowerEffects& effects,
                           const PowerOptions& options) {
  design.validate();
  effects.validate(design);
  options.validate();
  if (options.clmm && !design.discrete)
    throw Error("power: the ordinal model (clmm) needs whole-number ratings, not --continuous");
  PowerResult r{design, effects, options, {}, {}, {}};
  r.options.progress = nullptr;
  const std::size_t k = design.levels.size();
  for (std::size_t b = 0; b < k; ++b)
    for (std::size_t a = b + 1; a < k; ++a) r.pairs.emplace_back(a, b);
  const long total = options.simulations * static_cast<long>(options.participants.size());
  std::atomic<long> done{0};
  std::mutex progress_mutex;
  for (int participants : options.participants) {
    PowerPoint pt;
    pt.participants = participants;
    std::vector<long> n(k);
    for (std::size_t l = 0; l < k; ++l)
      n[l] = static_cast<long>(participants) * design.stimuli[l] * design.repetitions;
    for (long x : n) pt.n_ratings += x;
    const bool exact = !design.discrete && effects.sd_participant == 0 && effects.sd_stimulus == 0;
    pt.anova_exact =
        exact ? anova_power(n, effects.means, effects.sd_residual, options.alpha) : nan;
    const double df_within = static_cast<double>(pt.n_ratings - static_cast<long>(k));
    const double q_crit =
        options.tukey ? qtukey(1 - options.alpha, static_cast<int>(k), df_within) : 0;

    std::atomic<long> next{0};
    std::vector<Tally> tallies(options.threads);
    auto work = [&](Tally& t) {
      t.pairs.assign(r.pairs.size(), 0);
      for (long i; (i = next++) < options.simulations;) {
        const std::uint64_t seed =
            splitmix64(options.seed ^ splitmix64((static_cast<std::uint64_t>(participants) << 40) +
                                                 static_cast<std::uint64_t>(i)));
        const Study s = simulate_study(design, effects, participants, seed, options.lmm);
        bool any = false;
        try {
          const OneWayAnova a = one_way_anova(s.groups);
          if (a.p < options.alpha) ++t.anova;
          if (options.tukey && std::isfinite(a.ms_within) && a.ms_within > 0)
            for (std::size_t j = 0; j < r.pairs.size(); ++j) {
              const auto& ga = s.groups[r.pairs[j].first];
              const auto& gb = s.groups[r.pairs[j].second];
              double ma = 0, mb = 0;
              for (double v : ga) ma += v;
              for (double v : gb) mb += v;
              ma /= static_cast<double>(ga.size());
              mb /= static_cast<double>(gb.size());
              const double se = std::sqrt(a.ms_within / 2 * (1.0 / ga.size() + 1.0 / gb.size()));
              if (std::abs(ma - mb) / se > q_crit) ++t.pairs[j], any = true;
            }
        } catch (const Error&) {
          // No variation within any level (every rating equal): nothing is significant.
        }
        if (any) ++t.any;
        if (options.clmm) {
          try {
            if (clmm_lr_p(s.data) < options.alpha) ++t.clmm;
          } catch (const Error&) {
            ++t.clmm_failed;
          }
        }
        if (options.lmm) {
          try {
            if (fit_lmm(s.table, design.levels).anova.p < options.alpha) ++t.lmm;
          } catch (const Error&) {
            ++t.lmm_failed;
          }
        }
        const long d = ++done;
        if (options.progress) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          options.progress(d, total);
        }
      }
    };
    std::vector<std::thread> pool;
    for (int th = 1; th < options.threads; ++th) pool.emplace_back(work, std::ref(tallies[th]));
    work(tallies[0]);
    for (auto& th : pool) th.join();
    Tally sum;
    sum.pairs.assign(r.pairs.size(), 0);
    for (const auto& t : tallies) {
      sum.anova += t.anova, sum.any += t.any, sum.clmm += t.clmm, sum.clmm_failed += t.clmm_failed;
      sum.lmm += t.lmm, sum.lmm_failed += t.lmm_failed;
      for (std::size_t j = 0; j < t.pairs.size(); ++j) sum.pairs[j] += t.pairs[j];
    }
    const double N = static_cast<double>(options.simulations);
    pt.anova = options.anova ? sum.anova / N : nan;
    for (long c : sum.pairs) pt.tukey.push_back(options.tukey ? c / N : nan);
    pt.tukey_any = options.tukey ? sum.any / N : nan;
    pt.clmm = options.clmm ? sum.clmm / N : nan;
    pt.clmm_failed = sum.clmm_failed;
    pt.lmm = options.lmm ? sum.lmm / N : nan;
    pt.lmm_failed = sum.lmm_failed;
    if (sum.lmm_failed)
      r.notes.push_back("With " + std::to_string(participants) +
                        " participants the linear mixed model could not be fitted in " +
                        std::to_string(sum.lmm_failed) + " of " +
                        std::to_string(options.simulations) +
                        " simulated studies (counted as not significant).");
    if (sum.clmm_failed)
      r.notes.push_back("With " + std::to_string(participants) +
                        " participants the ordinal model could not be fitted in " +
                        std::to_string(sum.clmm_failed) + " of " +
                        std::to_string(options.simulations) +
                        " simulated studies (counted as not significant).");
    r.points.push_back(pt);
  }
  if (effects.sd_participant > 0 || effects.sd_stimulus > 0)
    r.notes.push_back(
        "The one-way ANOVA on single ratings treats the ratings as independent; with participant "
        "or stimulus "
        "variation its rate of significant results is not a valid power (nor its false-positive "
        "rate alpha): "
        "the ordinal or linear mixed model (--analyses clmm, lmm) is the analysis to plan for.");
  return r;
}

namespace {

nlohmann::json num(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

std::string cell(double x) {
  if (!std::isfinite(x)) return "NA";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string pair_label(const PowerResult& r, std::size_t j) {
  return r.design.levels[r.pairs[j].first] + "\u2013" + r.design.levels[r.pairs[j].second];
}

LinePlotSpec power_figure(const PowerResult& r) {
  LinePlotSpec f;
  f.x_label = "Participants";
  f.y_label = "Power";
  f.title = "\u03B1 = " + format_number(r.options.alpha, 3) + ", " +
            std::to_string(r.options.simulations) + " simulated studies per point";
  f.reference_y = 0.8;
  auto add = [&](const std::string& label, auto value) {
    LineSeries s;
    s.label = label;
    for (const auto& p : r.points) {
      s.x.push_back(p.participants);
      s.y.push_back(value(p));
    }
    f.series.push_back(s);
  };
  if (r.options.anova) add("ANOVA", [](const PowerPoint& p) { return p.anova; });
  if (r.options.tukey)
    for (std::size_t j = 0; j < r.pairs.size(); ++j)
      add("Tukey " + pair_label(r, j), [j](const PowerPoint& p) { return p.tukey[j]; });
  if (r.options.clmm) add("clmm LR test", [](const PowerPoint& p) { return p.clmm; });
  if (r.options.lmm) add("LMM F test", [](const PowerPoint& p) { return p.lmm; });
  return f;
}

}  // namespace

nlohmann::json to_json(const PowerResult& r) {
  using nlohmann::json;
  json points = json::array();
  for (const auto& p : r.points) {
    json tk = json::array();
    for (std::size_t j = 0; j < r.pairs.size(); ++j)
      tk.push_back({{"a", r.design.levels[r.pairs[j].first]},
                    {"b", r.design.levels[r.pairs[j].second]},
                    {"power", num(p.tukey[j])},
                    {"mc_se", num(power_mc_se(p.tukey[j], r.options.simulations))}});
    points.push_back({{"participants", p.participants},
                      {"n_ratings", p.n_ratings},
                      {"anova",
                       {{"power", num(p.anova)},
                        {"mc_se", num(power_mc_se(p.anova, r.options.simulations))},
                        {"exact", num(p.anova_exact)}}},
                      {"tukey", tk},
                      {"tukey_any", num(p.tukey_any)},
                      {"clmm",
                       {{"power", num(p.clmm)},
                        {"mc_se", num(power_mc_se(p.clmm, r.options.simulations))},
                        {"failed", p.clmm_failed}}},
                      {"lmm",
                       {{"power", num(p.lmm)},
                        {"mc_se", num(power_mc_se(p.lmm, r.options.simulations))},
                        {"failed", p.lmm_failed}}}});
  }
  json analyses = json::array();
  if (r.options.anova) analyses.push_back("anova");
  if (r.options.tukey) analyses.push_back("tukey");
  if (r.options.clmm) analyses.push_back("clmm");
  if (r.options.lmm) analyses.push_back("lmm");
  return {{"format", power_format},
          {"version", power_version},
          {"natlab_version", build_info::version},
          {"design",
           {{"levels", r.design.levels},
            {"stimuli", r.design.stimuli},
            {"repetitions", r.design.repetitions},
            {"scale", {r.design.scale_min, r.design.scale_max}},
            {"discrete", r.design.discrete}}},
          {"effects",
           {{"means", r.effects.means},
            {"sd_participant", r.effects.sd_participant},
            {"sd_stimulus", r.effects.sd_stimulus},
            {"sd_residual", r.effects.sd_residual}}},
          {"options",
           {{"simulations", r.options.simulations},
            {"seed", r.options.seed},
            {"alpha", r.options.alpha},
            {"analyses", analyses}}},
          {"points", points},
          {"notes", r.notes}};
}

std::vector<std::string> write_power_report(const PowerResult& r, const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create '" + dir + "': " + ec.message());
  std::vector<std::string> written;
  const std::string json_path = (fs::path(dir) / "power.json").string();
  output::write_text_atomically(json_path, to_json(r).dump(2) + "\n");
  written.push_back(json_path);
  std::string csv = "participants,n_ratings,anova,anova_mc_se,anova_exact";
  for (std::size_t j = 0; j < r.pairs.size(); ++j)
    csv += ",tukey_" + r.design.levels[r.pairs[j].first] + "_" + r.design.levels[r.pairs[j].second];
  csv += ",tukey_any,clmm,clmm_failed,lmm,lmm_failed\n";
  for (const auto& p : r.points) {
    csv += std::to_string(p.participants) + "," + std::to_string(p.n_ratings) + "," +
           cell(p.anova) + "," + cell(power_mc_se(p.anova, r.options.simulations)) + "," +
           cell(p.anova_exact);
    for (double t : p.tukey) csv += "," + cell(t);
    csv += "," + cell(p.tukey_any) + "," + cell(p.clmm) + "," + std::to_string(p.clmm_failed) +
           "," + cell(p.lmm) + "," + std::to_string(p.lmm_failed) + "\n";
  }
  const std::string csv_path = (fs::path(dir) / "power.csv").string();
  output::write_text_atomically(csv_path, csv);
  written.push_back(csv_path);
  const LinePlotSpec f = power_figure(r);
  for (const char* ext : {"svg", "png"}) {
    const std::string path = (fs::path(dir) / (std::string("power.") + ext)).string();
    output::write_atomically(
        path,
        [&](const std::string& temp) {
          if (ext[0] == 's')
            write_line_plot_svg(f, temp);
          else
            write_line_plot_png(f, temp);
        },
        true);
    written.push_back(path);
  }
  return written;
}

}  // namespace natlab::analysis
