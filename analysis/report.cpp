#include "analysis/report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "analysis/figure.hpp"
#include "analysis/format.hpp"
#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The report lists up to this many significant pairs in words and this many rows of Tukey's
// table; tukey.csv and results.json always have every pair.
constexpr std::size_t max_listed_pairs = 10;
constexpr std::size_t max_table_pairs = 50;

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json describe_json(const Descriptives& d) {
  return {{"n", d.n},         {"mean", num(d.mean)},     {"sd", num(d.sd)},
          {"se", num(d.se)},  {"median", num(d.median)}, {"min", num(d.min)},
          {"max", num(d.max)}};
}

json test_json(const RankTest& t) {
  return {
      {"statistic", num(t.statistic)}, {"df", t.df}, {"p", num(t.p)}, {"p_text", format_p(t.p)}};
}

std::string pair_name(const StudyResults& r, const TukeyPair& p) {
  return r.levels[p.a] + "\u2013" + r.levels[p.b];
}

// Under a temporary name, renamed when whole: a failed run leaves the previous file or none.
void write_text(const fs::path& path, const std::string& text, std::vector<std::string>& written) {
  output::write_text_atomically(path.string(), text);
  written.push_back(path.string());
}

// CSV cells: full precision for numbers, quotes where needed.
std::string cell(double x) {
  if (std::isnan(x)) return "NA";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}
std::string pcell(double p) { return std::isnan(p) ? "NA" : (p < 1e-16 ? "<1e-16" : cell(p)); }
std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
std::string csv(const std::vector<std::vector<std::string>>& rows) {
  std::string out;
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + quote(row[i]);
    out += "\n";
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}
// Escapes and turns *x* into <i>x</i>.
std::string html_inline(const std::string& s) {
  std::string e = html_escape(s), o;
  bool open = false;
  for (char c : e) {
    if (c == '*') {
      o += open ? "</i>" : "<i>";
      open = !open;
    } else {
      o += c;
    }
  }
  if (open) o += "</i>";
  return o;
}
std::string md_cell(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

const char* unit_phrase(Unit u) {
  switch (u) {
    case Unit::rating: return "single ratings";
    case Unit::participant: return "participant means";
    case Unit::stimulus: return "stimulus means";
  }
  return "";
}

// In report text, *x* is italic; a '*' with no letter or digit on either side, or in a run of
// two or more, is a literal asterisk (significance marks).
bool literal_star(const std::string& t, std::size_t i) {
  auto alnum = [&](std::size_t j) { return std::isalnum(static_cast<unsigned char>(t[j])) != 0; };
  const bool prev_star = i > 0 && t[i - 1] == '*', next_star = i + 1 < t.size() && t[i + 1] == '*';
  if (prev_star || next_star) return true;
  return !(i > 0 && alnum(i - 1)) && !(i + 1 < t.size() && alnum(i + 1));
}

json correlation_json(const Correlation& c) {
  return {{"n", c.n},   {"r", num(c.r)}, {"t", num(c.t)},
          {"df", c.df}, {"p", num(c.p)}, {"p_text", format_p(c.p)}};
}

json cues_json(const CueAnalysis& a) {
  json cues = json::array();
  for (const auto& c : a.cues) {
    json med = json::object();
    for (const auto& [cat, v] : c.medians) med[cat] = num(v);
    cues.push_back({{"name", c.name},
                    {"label", c.label},
                    {"pearson", correlation_json(c.pearson)},
                    {"spearman", correlation_json(c.spearman)},
                    {"medians", med}});
  }
  json stimuli = json::array();
  for (const auto& s : a.stimuli) {
    json cv = json::object();
    for (const auto& [k, v] : s.cues) cv[k] = num(v);
    stimuli.push_back({{"id", s.id},
                       {"category", s.category},
                       {"n_ratings", s.n_ratings},
                       {"mean_rating", s.mean_rating},
                       {"cues", cv}});
  }
  json spread = json::object();
  for (const auto& [cat, v] : a.spread_mm) spread[cat] = num(v);
  return {{"stimuli_dir", a.stimuli_dir},
          {"manifest", a.manifest_path},
          {"categories", a.categories},
          {"n_stimuli", a.stimuli.size()},
          {"unmatched_stimuli", a.unmatched},
          {"cues", cues},
          {"strongest", a.strongest ? json(a.cues[*a.strongest].name) : json(nullptr)},
          {"figure", a.strongest ? json("cues.svg") : json(nullptr)},
          {"spread_mm", spread},
          {"stimuli", stimuli}};
}

// The cue table's medians: 3 significant digits, whole numbers from 100 on.
std::string cue_value(double x) {
  if (std::isnan(x)) return "NA";
  return std::abs(x) >= 100 ? format_fixed(x, 0) : format_number(x, 3);
}

// The linear mixed model as results.json holds it; names as R prints them.
json lmm_json(const StudyResults& r) {
  const LinearMixedModel& m = *r.lmm;
  json theta = json::array();
  for (std::size_t i = 0; i < m.theta.size(); ++i)
    theta.push_back({{"name", m.theta_names[i]},
                     {"value", m.theta[i]},
                     {"lower", std::isfinite(m.lower[i]) ? json(m.lower[i]) : json(nullptr)}});
  json fixed = json::array();
  for (const auto& f : m.fixed)
    fixed.push_back({{"name", f.name},
                     {"estimate", f.estimate},
                     {"se", num(f.se)},
                     {"df", num(f.df)},
                     {"t", num(f.t)},
                     {"p", num(f.p)},
                     {"p_text", format_p(f.p)}});
  json vc = json::array();
  for (const auto& v : m.variances) {
    json e = {{"group", v.group},
              {"var1", v.var1.empty() ? json(nullptr) : json(v.var1)},
              {"var2", v.var2.empty() ? json(nullptr) : json(v.var2)}};
    if (v.var2.empty()) {
      e["variance"] = num(v.vcov);
      e["sd"] = num(v.sdcor);
    } else {
      e["covariance"] = num(v.vcov);
      e["correlation"] = num(v.sdcor);
    }
    vc.push_back(e);
  }
  json means = json::array();
  for (const auto& e : m.means)
    means.push_back({{"level", e.level},
                     {"emmean", e.emmean},
                     {"se", num(e.se)},
                     {"df", num(e.df)},
                     {"lower", num(e.lower)},
                     {"upper", num(e.upper)}});
  json contrasts = json::array();
  for (const auto& c : m.contrasts)
    contrasts.push_back({{"a", m.levels[c.a]},
                         {"b", m.levels[c.b]},
                         {"estimate", c.estimate},
                         {"se", num(c.se)},
                         {"df", num(c.df)},
                         {"t", num(c.t)},
                         {"p_tukey", num(c.p)},
                         {"p_text", format_p(c.p)}});
  const auto& a = m.anova;
  return {{"formula", m.formula},
          {"method", "REML"},
          {"n_ratings", m.n_obs},
          {"n_participants", m.n_participants},
          {"n_stimuli", m.n_stimuli},
          {"reml_criterion", m.reml},
          {"sigma", m.sigma},
          {"singular", m.singular},
          {"singular_terms", m.singular_terms},
          {"theta", theta},
          {"optimizer_evaluations", m.evaluations},
          {"fixed_effects", fixed},
          {"variance_components", vc},
          {"anova",
           {{"term", r.config.by},
            {"sum_sq", num(a.sum_sq)},
            {"mean_sq", num(a.mean_sq)},
            {"num_df", a.num_df},
            {"den_df", num(a.den_df)},
            {"f", num(a.f)},
            {"p", num(a.p)},
            {"p_text", format_p(a.p)},
            {"ddf", "Satterthwaite"}}},
          {"emmeans", means},
          {"contrasts", contrasts},
          {"contrasts_adjust", "tukey"},
          {"figure", item_figure_spec(r) ? json("items.svg") : json(nullptr)},
          {"warnings", m.warnings}};
}

// The ordinal mixed model (clmm) as results.json holds it; parameter names as R prints them.
json ordinal_json(const StudyResults& r) {
  const OrdinalAnalysis& o = *r.ordinal;
  const ClmmFit& m = o.fit;
  auto value_name = [](double v) { return format_number(v, 6); };
  json thresholds = json::array();
  for (std::size_t j = 0; j < m.thresholds.size(); ++j)
    thresholds.push_back(
        {{"name", value_name(o.rating_values[j]) + "|" + value_name(o.rating_values[j + 1])},
         {"estimate", m.thresholds[j]},
         {"se", num(m.threshold_se[j])}});
  json effects = json::array();
  for (std::size_t j = 0; j < m.effects.size(); ++j) {
    const double z = m.effects[j] / m.effect_se[j];
    const double p = std::erfc(std::abs(z) / std::sqrt(2.0));
    effects.push_back({{"name", r.config.by + o.levels[j + 1]},
                       {"level", o.levels[j + 1]},
                       {"estimate", m.effects[j]},
                       {"se", num(m.effect_se[j])},
                       {"z", num(z)},
                       {"p", num(p)},
                       {"p_text", format_p(p)}});
  }
  json contrasts = json::array();
  for (const auto& c : o.contrasts)
    contrasts.push_back({{"a", o.levels[c.a]},
                         {"b", o.levels[c.b]},
                         {"log_odds_ratio", c.estimate},
                         {"se", num(c.se)},
                         {"z", num(c.z)},
                         {"p", num(c.p)},
                         {"p_text", format_p(c.p)},
                         {"lower", num(c.lower)},
                         {"upper", num(c.upper)},
                         {"odds_ratio", num(c.odds_ratio)},
                         {"or_lower", num(c.or_lower)},
                         {"or_upper", num(c.or_upper)}});
  return {
      {"formula", "ordered(rating) ~ " + r.config.by + " + (1 | participant) + (1 | stimulus)"},
      {"link", "logit"},
      {"method", "Laplace"},
      {"n", m.n},
      {"rating_values", o.rating_values},
      {"thresholds", thresholds},
      {"effects", effects},
      {"random_effects",
       {{"participant_sd", m.sd_participant},
        {"stimulus_sd", m.sd_stimulus},
        {"participant_at_boundary", m.participant_at_boundary},
        {"stimulus_at_boundary", m.stimulus_at_boundary}}},
      {"log_likelihood", m.log_likelihood},
      {"null_log_likelihood", o.null_fit.log_likelihood},
      {"lr_test",
       {{"statistic", o.lr}, {"df", o.lr_df}, {"p", num(o.lr_p)}, {"p_text", format_p(o.lr_p)}}},
      {"conf_level", o.conf_level},
      {"contrasts", contrasts},
      {"max_gradient", m.max_gradient},
      {"iterations", m.iterations}};
}

}  // namespace

json to_json(const StudyResults& r) {
  json j;
  j["format"] = results_format;
  j["version"] = results_version;
  j["natlab_version"] = build_info::version;
  j["config"] = {{"by", r.config.by},
                 {"unit", to_string(r.config.unit)},
                 {"levels", r.levels},
                 {"conf_level", r.config.conf_level}};
  json skipped = json::array();
  for (const auto& s : r.skipped) skipped.push_back({{"file", s.file}, {"reason", s.reason}});
  j["input"] = {{"files", r.files},
                {"skipped", skipped},
                {"n_ratings", r.n_ratings},
                {"n_missing", r.n_missing},
                {"n_out_of_scale", r.n_out_of_scale},
                {"bad_rows", r.bad_rows},
                {"n_participants", r.n_participants},
                {"n_stimuli", r.n_stimuli}};
  json desc = json::array();
  for (const auto& d : r.descriptives) {
    json e = describe_json(d.unit);
    e["level"] = d.unit.level;
    e["ratings"] = describe_json(d.ratings);
    json dist = json::array();
    for (const auto& [v, c] : d.counts) dist.push_back({{"rating", v}, {"count", c}});
    e["distribution"] = dist;
    desc.push_back(e);
  }
  j["descriptives"] = desc;
  const auto& a = r.anova;
  j["anova"] = {{"unit", to_string(r.config.unit)},
                {"between",
                 {{"ss", a.ss_between},
                  {"df", a.df_between},
                  {"ms", a.ms_between},
                  {"f", num(a.f)},
                  {"p", num(a.p)},
                  {"p_text", format_p(a.p)}}},
                {"within", {{"ss", a.ss_within}, {"df", a.df_within}, {"ms", a.ms_within}}},
                {"total", {{"ss", a.ss_total}, {"df", a.df_total}}},
                {"eta_squared", num(a.eta_squared)},
                {"omega_squared", num(a.omega_squared)}};
  json pairs = json::array();
  for (const auto& p : r.tukey.pairs)
    pairs.push_back({{"a", r.levels[p.a]},
                     {"b", r.levels[p.b]},
                     {"diff", p.diff},
                     {"lwr", num(p.lwr)},
                     {"upr", num(p.upr)},
                     {"p_adj", num(p.p_adj)},
                     {"p_text", format_p(p.p_adj)},
                     {"se", num(p.se)},
                     {"q", num(p.q)}});
  j["tukey"] = {
      {"conf_level", r.tukey.conf_level}, {"q_crit", num(r.tukey.q_crit)}, {"pairs", pairs}};
  if (r.repeated) {
    const auto& m = *r.repeated;
    j["repeated_measures"] = {
        {"n_participants", m.n_subjects},
        {"excluded_participants", r.excluded_participants},
        {"condition",
         {{"ss", m.ss_conditions},
          {"df", m.df_conditions},
          {"ms", m.ms_conditions},
          {"f", num(m.f)},
          {"p", num(m.p)},
          {"p_text", format_p(m.p)}}},
        {"subjects", {{"ss", m.ss_subjects}, {"df", m.df_subjects}}},
        {"error", {{"ss", m.ss_error}, {"df", m.df_error}, {"ms", m.ms_error}}},
        {"greenhouse_geisser",
         {{"epsilon", num(m.gg_epsilon)}, {"p", num(m.p_gg)}, {"p_text", format_p(m.p_gg)}}},
        {"huynh_feldt",
         {{"epsilon", num(m.hf_epsilon)}, {"p", num(m.p_hf)}, {"p_text", format_p(m.p_hf)}}},
        {"partial_eta_squared", num(m.partial_eta_squared)}};
  } else {
    j["repeated_measures"] = nullptr;
  }
  json kw = test_json(r.kruskal_wallis);
  kw["unit"] = to_string(r.config.unit);
  j["kruskal_wallis"] = kw;
  if (r.friedman) {
    json fr = test_json(*r.friedman);
    fr["n_participants"] = r.repeated ? r.repeated->n_subjects : 0;
    j["friedman"] = fr;
  } else {
    j["friedman"] = nullptr;
  }
  j["motion_cues"] = r.cues ? cues_json(*r.cues) : json(nullptr);
  j["linear_mixed_model"] = r.lmm ? lmm_json(r) : json(nullptr);
  {
    json sm = json::array();
    for (const auto& x : r.stimulus_means)
      sm.push_back({{"stimulus", x.stimulus},
                    {r.config.by, r.levels[x.level]},
                    {"n", x.n},
                    {"mean", x.mean}});
    j["stimulus_means"] = sm;
  }
  j["ordinal_model"] = r.ordinal ? ordinal_json(r) : json(nullptr);
  j["notes"] = r.notes;
  return j;
}

namespace {

// "Linear mixed model": lmerTest's F test in words, the variance components, the fixed effects,
// emmeans' Tukey-adjusted pairs, and the item figure.
template <class Heading, class Para, class Table, class Image>
void linear_section(const StudyResults& r, Heading& heading, Para& para, Table& table,
                    Image& image) {
  const LinearMixedModel& m = *r.lmm;
  const auto& a = m.anova;
  const std::string by = r.config.by;
  const bool slopes = m.variances.size() > 3;
  heading("Linear mixed model");
  std::string sds;
  for (const auto& v : m.variances)
    if (v.var2.empty())
      sds += (sds.empty() ? "" : ", ") +
             std::string(v.group == "Residual"
                             ? "residual"
                             : v.group + (slopes && v.group == "participant" ? " " + v.var1 : "")) +
             " " + format_fixed(v.sdcor, 2);
  para("A linear mixed model of the " + std::to_string(m.n_obs) +
       " single ratings with random intercepts for participants" +
       (slopes ? " (and by-participant random slopes for " + by + ")" : "") +
       " and stimuli, fitted by REML as R's lme4 does (lmer(" + m.formula + ")), " +
       (a.p < 0.05 ? "showed a significant" : "showed no significant") + " effect of " + by +
       ", *F*(" + format_number(a.num_df, 6) + ", " + format_fixed(a.den_df, 2) +
       ") = " + format_fixed(a.f, 2) + ", *p*" + apa_p(a.p).substr(1) +
       " (lmerTest's type III test with Satterthwaite's degrees of freedom). Standard deviations "
       "of the random effects: " +
       sds + "; REML criterion " + format_fixed(m.reml, 2) + ".");
  if (m.singular) {
    std::string terms;
    for (const auto& t : m.singular_terms) terms += (terms.empty() ? "" : ", ") + t;
    para("The fit is singular (lme4's isSingular, tolerance 1e-4: " + terms +
         "): a variance component is estimated at or near zero, or a correlation at \u00B11. The "
         "data do not support this "
         "random-effects structure; the fixed effects stand, but read the variance components with "
         "care" +
         std::string(slopes ? ", and consider the model without --random-slopes." : "."));
  }
  ReportTable vc{{"Group", "Term", "Variance", "*SD*"}, {}, "llrr"};
  if (slopes) {
    vc.header.push_back("Correlation");
    vc.align += 'r';
  }
  for (const auto& v : m.variances)
    if (v.var2.empty()) {
      std::vector<std::string> row{v.group, v.group == "Residual" ? "" : v.var1,
                                   format_fixed(v.vcov, 4), format_fixed(v.sdcor, 3)};
      if (slopes) {
        std::string c;
        for (const auto& w : m.variances)
          if (!w.var2.empty() && w.group == v.group && w.var2 == v.var1)
            c += (c.empty() ? "" : " ") + format_fixed(w.sdcor, 2);
        row.push_back(c);
      }
      vc.rows.push_back(row);
    }
  table(vc);
  if (slopes) para("Correlation: of the row's term with each term above it in the same group.");
  ReportTable fe{{"Fixed effect", "Estimate", "*SE*", "*df*", "*t*", "*p*"}, {}, "lrrrrr"};
  for (const auto& f : m.fixed)
    fe.rows.push_back({f.name, format_fixed(f.estimate, 3), format_fixed(f.se, 3),
                       format_fixed(f.df, 2), format_fixed(f.t, 2), format_p(f.p)});
  table(fe);
  para("Treatment contrasts: (Intercept) is the mean of " + m.levels.front() +
       ", each other row the difference of its level from " + m.levels.front() +
       " (R's default coding, the first level as the reference).");
  std::string sig;
  std::size_t n_sig = 0;
  for (const auto& c : m.contrasts)
    if (c.p < 0.05 && ++n_sig <= max_listed_pairs)
      sig += (sig.empty() ? "" : "; ") + m.levels[c.a] + " vs " + m.levels[c.b] + ", *p*" +
             apa_p(c.p).substr(1);
  if (n_sig > max_listed_pairs)
    sig += "; and " + std::to_string(n_sig - max_listed_pairs) + " more (results.json)";
  para("Pairwise comparisons of the estimated marginal means (as emmeans(m, pairwise ~ " + by +
       ", lmer.df = \"satterthwaite\")), Tukey-adjusted over the " +
       std::to_string(m.contrasts.size()) + " pairs. " +
       (sig.empty() ? "No pair differed significantly." : "Significant differences: " + sig + "."));
  ReportTable means{{by, "Estimated mean", "*SE*", "*df*", "95 % CI"}, {}, "lrrrr"};
  for (const auto& e : m.means)
    means.rows.push_back({e.level, format_fixed(e.emmean, 3), format_fixed(e.se, 3),
                          format_fixed(e.df, 2),
                          "[" + format_fixed(e.lower, 3) + ", " + format_fixed(e.upper, 3) + "]"});
  table(means);
  ReportTable pairs{
      {"Comparison", "Estimate", "*SE*", "*df*", "*t*", "*p* (Tukey)", ""}, {}, "lrrrrrl"};
  for (const auto& c : m.contrasts)
    if (pairs.rows.size() < max_table_pairs)
      pairs.rows.push_back({m.levels[c.a] + " \u2212 " + m.levels[c.b], format_fixed(c.estimate, 3),
                            format_fixed(c.se, 3), format_fixed(c.df, 2), format_fixed(c.t, 2),
                            format_p(c.p), stars(c.p)});
  table(pairs);
  if (m.contrasts.size() > max_table_pairs)
    para("The table shows the first " + std::to_string(max_table_pairs) + " of the " +
         std::to_string(m.contrasts.size()) + " pairs; results.json has all of them.");
  if (item_figure_spec(r)) {
    image("Mean rating per stimulus by " + by, "items.svg");
    para("Each point is one stimulus's mean rating, in the column of its " + by +
         " (sorted from lowest to highest); the line is the "
         "mean of the column. The spread within a column is what the stimulus variance of the "
         "mixed model measures, and why "
         "ratings of the same stimulus are not independent.");
  }
}

// "Ordinal mixed model": the clmm's likelihood-ratio test, each pair in words with its odds ratio
// and Wald interval, and the tables of coefficients and contrasts.
template <class Heading, class Para, class Table>
void ordinal_section(const StudyResults& r, Heading& heading, Para& para, Table& table) {
  const OrdinalAnalysis& o = *r.ordinal;
  const ClmmFit& m = o.fit;
  const std::string by = r.config.by, ci = format_number(100 * o.conf_level, 4) + " % CI";
  const bool category = by == "category";
  auto who = [&](std::size_t l) {
    return category ? o.levels[l] + " stimuli" : by + " " + o.levels[l];
  };
  auto boundary = [](bool at) { return at ? " (at the boundary, 0)" : ""; };
  heading("Ordinal mixed model");
  para("A cumulative link mixed model (logit link) of the " + std::to_string(m.n) +
       " single ratings as ordered categories, with random intercepts for participants and "
       "stimuli, fitted by the Laplace "
       "approximation (as R's ordinal::clmm(ordered(rating) ~ " +
       by + " + (1 | participant) + (1 | stimulus))). " +
       "The likelihood-ratio test against the model without " + by + " " +
       (o.lr_p < 0.05 ? "showed a significant" : "showed no significant") + " effect of " + by +
       ", \u03C7\u00B2(" + format_number(o.lr_df, 6) + ") = " + format_fixed(o.lr, 2) + ", *p*" +
       apa_p(o.lr_p).substr(1) + ". Random-effect SDs on the logit scale: participants " +
       format_fixed(m.sd_participant, 2) + boundary(m.participant_at_boundary) + ", stimuli " +
       format_fixed(m.sd_stimulus, 2) + boundary(m.stimulus_at_boundary) + "; log-likelihood " +
       format_fixed(m.log_likelihood, 2) + ".");
  std::string words;
  for (const auto& c : o.contrasts) {
    // Say it with the level that is rated higher as the subject's comparison: "A were less likely
    // than B".
    const bool higher = c.estimate > 0;
    const std::string ors = "odds ratio " + format_fixed(c.odds_ratio, 2) + ", " + ci + " [" +
                            format_fixed(c.or_lower, 2) + ", " + format_fixed(c.or_upper, 2) +
                            "], *p*" + apa_p(c.p).substr(1);
    if (c.p < 0.05)
      words += (words.empty() ? "" : " ") + who(c.a) + " were " + (higher ? "more" : "less") +
               " likely to be rated " + (category ? "natural" : "higher") + " than " + who(c.b) +
               " (" + ors + ").";
    else
      words += (words.empty() ? "" : " ") + who(c.a) + " and " + who(c.b) +
               " did not differ significantly (" + ors + ").";
  }
  para(words +
       " Odds ratios are those of a higher rating (above any threshold of the scale) for the first "
       "level against the "
       "second; intervals and *p* are Wald's on the log-odds scale (as confint() gives for a clmm "
       "fit), not adjusted for "
       "multiple comparisons.");
  ReportTable coef{{"Parameter", "Estimate", "*SE*", "*z*", "*p*"}, {}, "lrrrr"};
  for (std::size_t j = 0; j < m.thresholds.size(); ++j)
    coef.rows.push_back({"threshold " + format_number(o.rating_values[j], 6) + "|" +
                             format_number(o.rating_values[j + 1], 6),
                         format_fixed(m.thresholds[j], 3), format_fixed(m.threshold_se[j], 3), "",
                         ""});
  for (std::size_t j = 0; j < m.effects.size(); ++j) {
    const double z = m.effects[j] / m.effect_se[j], p = std::erfc(std::abs(z) / std::sqrt(2.0));
    coef.rows.push_back({o.levels[j + 1] + " vs " + o.levels[0], format_fixed(m.effects[j], 3),
                         format_fixed(m.effect_se[j], 3), format_fixed(z, 2), format_p(p)});
  }
  table(coef);
  ReportTable pairs{
      {"Comparison", "log OR", "*SE*", "Odds ratio", ci + " (Wald)", "*p*", ""}, {}, "lrrrrrl"};
  for (const auto& c : o.contrasts)
    pairs.rows.push_back(
        {o.levels[c.a] + "\u2013" + o.levels[c.b], format_fixed(c.estimate, 3),
         format_fixed(c.se, 3), format_fixed(c.odds_ratio, 3),
         "[" + format_fixed(c.or_lower, 3) + ", " + format_fixed(c.or_upper, 3) + "]",
         format_p(c.p), stars(c.p)});
  table(pairs);
}

}  // namespace

std::vector<ReportBlock> report_document(const StudyResults& r) {
  using K = ReportBlock::Kind;
  std::vector<ReportBlock> doc;
  auto heading = [&](std::string t) { doc.push_back({K::heading, std::move(t), {}, {}}); };
  auto para = [&](std::string t) { doc.push_back({K::paragraph, std::move(t), {}, {}}); };
  auto table = [&](ReportTable t) { doc.push_back({K::table, {}, {}, std::move(t)}); };
  const auto& a = r.anova;
  const std::string by = r.config.by;

  heading("Naturalness ratings by " + by);
  para(std::to_string(r.n_ratings) + " ratings from " + std::to_string(r.n_participants) +
       " participant(s) and " + std::to_string(r.n_stimuli) + " stimuli in " +
       std::to_string(r.files.size()) + " file(s)" +
       (r.n_missing
            ? "; " + std::to_string(r.n_missing) + " trial(s) without a response (n/a) left out"
            : "") +
       ". Unit of analysis: " + unit_phrase(r.config.unit) + ".");

  heading("Descriptive statistics");
  {
    ReportTable t;
    t.header = {by, "*n*", "*M*", "*SD*", "*SE*", "*Mdn*"};
    t.align = "lrrrrr";
    std::vector<double> values;
    for (const auto& d : r.descriptives)
      for (const auto& [v, c] : d.counts)
        if (std::find(values.begin(), values.end(), v) == values.end()) values.push_back(v);
    std::sort(values.begin(), values.end());
    const bool show_dist = values.size() <= 11;
    if (show_dist)
      for (double v : values) {
        t.header.push_back(format_number(v, 6));
        t.align += 'r';
      }
    for (const auto& d : r.descriptives) {
      std::vector<std::string> row{d.unit.level,
                                   std::to_string(d.unit.n),
                                   format_fixed(d.unit.mean, 2),
                                   format_fixed(d.unit.sd, 2),
                                   format_fixed(d.unit.se, 2),
                                   format_fixed(d.unit.median, 2)};
      if (show_dist)
        for (double v : values) {
          long c = 0;
          for (const auto& [x, n] : d.counts)
            if (x == v) c = n;
          row.push_back(std::to_string(c));
        }
      t.rows.push_back(row);
    }
    table(t);
    if (show_dist) para("Columns after *Mdn*: how many ratings of each value each level received.");
  }

  heading("One-way ANOVA");
  para("A one-way ANOVA on " + std::string(unit_phrase(r.config.unit)) + " " +
       (a.p < 0.05 ? "showed a significant" : "showed no significant") + " effect of " + by +
       ", *F*(" + format_number(a.df_between, 6) + ", " + format_number(a.df_within, 6) +
       ") = " + format_fixed(a.f, 2) + ", *" + apa_p(a.p).substr(0, 1) + "*" +
       apa_p(a.p).substr(1) + ", \u03B7\u00B2 = " + apa_unit(a.eta_squared) +
       ", \u03C9\u00B2 = " + apa_unit(a.omega_squared) + ".");
  table({{"Source", "*SS*", "*df*", "*MS*", "*F*", "*p*"},
         {{by, format_fixed(a.ss_between, 3), format_number(a.df_between, 6),
           format_fixed(a.ms_between, 3), format_fixed(a.f, 3), format_p(a.p)},
          {"Residuals", format_fixed(a.ss_within, 3), format_number(a.df_within, 6),
           format_fixed(a.ms_within, 3), "", ""},
          {"Total", format_fixed(a.ss_total, 3), format_number(a.df_total, 6), "", "", ""}},
         "lrrrrr"});

  heading("Tukey's HSD");
  {
    bool unequal = false;
    for (const auto& d : r.descriptives)
      unequal = unequal || d.unit.n != r.descriptives.front().unit.n;
    std::string sig;
    std::size_t n_sig = 0;
    for (const auto& p : r.tukey.pairs)
      if (p.p_adj < 0.05 && ++n_sig <= max_listed_pairs)
        sig += (sig.empty() ? "" : "; ") + r.levels[p.a] + " vs " + r.levels[p.b] + ", *p*" +
               apa_p(p.p_adj).substr(1);
    if (n_sig > max_listed_pairs)
      sig += "; and " + std::to_string(n_sig - max_listed_pairs) + " more (tukey.csv)";
    para("Pairwise comparisons with Tukey's honestly significant difference" +
         std::string(unequal ? " (Tukey\u2013Kramer form for unequal group sizes)" : "") + ", " +
         format_number(100 * r.tukey.conf_level, 4) + " % family-wise confidence intervals. " +
         (sig.empty() ? "No pair differed significantly."
                      : "Significant differences: " + sig + "."));
    ReportTable t{{"Comparison", "Difference", format_number(100 * r.tukey.conf_level, 4) + " % CI",
                   "*p* adj", ""},
                  {},
                  "lrrrl"};
    for (const auto& p : r.tukey.pairs)
      if (t.rows.size() < max_table_pairs)
        t.rows.push_back({pair_name(r, p), format_fixed(p.diff, 3),
                          "[" + format_fixed(p.lwr, 3) + ", " + format_fixed(p.upr, 3) + "]",
                          format_p(p.p_adj), stars(p.p_adj)});
    table(t);
    if (r.tukey.pairs.size() > max_table_pairs)
      para("The table shows the first " + std::to_string(max_table_pairs) + " of the " +
           std::to_string(r.tukey.pairs.size()) +
           " pairs; tukey.csv and results.json have all of them.");
  }

  heading("Repeated-measures view");
  if (r.repeated) {
    const auto& m = *r.repeated;
    para("Repeated-measures ANOVA on the " + format_number(m.n_subjects, 6) +
         " participants' mean rating per " + by + ": *F*(" + format_number(m.df_conditions, 6) +
         ", " + format_number(m.df_error, 6) + ") = " + format_fixed(m.f, 2) + ", *p*" +
         apa_p(m.p).substr(1) + ", partial \u03B7\u00B2 = " + apa_unit(m.partial_eta_squared) +
         "; with the Greenhouse\u2013Geisser correction (\u03B5 = " + apa_unit(m.gg_epsilon) +
         ") *p*" + apa_p(m.p_gg).substr(1) + ".");
    table({{"Source", "*SS*", "*df*", "*MS*", "*F*", "*p*", "*p* (G\u2013G)", "*p* (H\u2013F)"},
           {{by, format_fixed(m.ss_conditions, 3), format_number(m.df_conditions, 6),
             format_fixed(m.ms_conditions, 3), format_fixed(m.f, 3), format_p(m.p),
             format_p(m.p_gg), format_p(m.p_hf)},
            {"Participants", format_fixed(m.ss_subjects, 3), format_number(m.df_subjects, 6), "",
             "", "", "", ""},
            {"Error", format_fixed(m.ss_error, 3), format_number(m.df_error, 6),
             format_fixed(m.ms_error, 3), "", "", "", ""}},
           "lrrrrrrr"});
    para("Greenhouse\u2013Geisser \u03B5 = " + format_fixed(m.gg_epsilon, 4) +
         ", Huynh\u2013Feldt \u03B5 = " + format_fixed(m.hf_epsilon, 4) + ".");
  } else {
    para("Not computed: fewer than 2 participants rated every level.");
  }

  heading("Non-parametric tests");
  {
    const auto& kw = r.kruskal_wallis;
    std::string text = "Kruskal\u2013Wallis test on " + std::string(unit_phrase(r.config.unit)) +
                       ": *H*(" + format_number(kw.df, 6) + ") = " + format_fixed(kw.statistic, 2) +
                       ", *p*" + apa_p(kw.p).substr(1) + ".";
    if (r.friedman)
      text += " Friedman test on participant means: \u03C7\u00B2(" +
              format_number(r.friedman->df, 6) + ") = " + format_fixed(r.friedman->statistic, 2) +
              ", *p*" + apa_p(r.friedman->p).substr(1) + ".";
    para(text);
  }

  heading("Figure");
  if (figure_fits(r)) {
    const FigureSpec f = figure_spec(r);
    doc.push_back({K::image, "Mean rating per " + by, "figure.svg", {}});
    para("Mean rating per " + by + " (" + unit_phrase(r.config.unit) +
         ") with standard-error bars; " +
         (f.brackets_left_out ? "the " + std::to_string(f.brackets_left_out) +
                                    " pairs that Tukey's HSD finds different are too many to "
                                    "mark (more than " +
                                    std::to_string(max_figure_brackets) + "): see the table above."
                              : std::string("brackets mark the pairs that Tukey's HSD finds "
                                            "different (* *p* < .05, ** *p* < .01, "
                                            "*** *p* < .001).")));
  } else {
    para("Not drawn: " + std::to_string(r.levels.size()) + " levels are more than the " +
         std::to_string(max_figure_levels) +
         " a figure can show; the means are in descriptives.csv.");
  }
  if (r.lmm) {
    auto image = [&](std::string alt, std::string src) {
      doc.push_back({K::image, std::move(alt), std::move(src), {}});
    };
    linear_section(r, heading, para, table, image);
  }
  if (r.ordinal) ordinal_section(r, heading, para, table);
  if (r.cues) {
    const CueAnalysis& c = *r.cues;
    heading("Ratings and motion cues");
    std::string text =
        "Each stimulus's mean rating (over all its ratings) against the motion cues that the "
        "stimulus set's manifest (" +
        c.manifest_path + ") records for it, across the " + std::to_string(c.stimuli.size()) +
        " rated stimuli: Pearson's *r* with a two-sided *p* (*t* distribution, *n* \u2212 2 *df*) "
        "and Spearman's \u03C1; "
        "then each cue's median per category.";
    if (c.strongest) {
      const CueRelation& s = c.cues[*c.strongest];
      text += " The strongest linear relation: " + s.label +
              ", *r* = " + format_fixed(s.pearson.r, 2) + ", *p*" + apa_p(s.pearson.p).substr(1) +
              ".";
    } else {
      text += " No cue varies across the stimuli, so no correlation is defined.";
    }
    para(text);
    ReportTable t;
    t.header = {"Cue", "*n*", "*r*", "*p*", "\u03C1"};
    t.align = "lrrrr";
    for (const auto& cat : c.categories) {
      t.header.push_back("*Mdn* " + cat);
      t.align += 'r';
    }
    for (const auto& q : c.cues) {
      std::vector<std::string> row{q.label, std::to_string(q.pearson.n),
                                   format_fixed(q.pearson.r, 3), format_p(q.pearson.p),
                                   format_fixed(q.spearman.r, 3)};
      for (const auto& [cat, v] : q.medians) row.push_back(cue_value(v));
      t.rows.push_back(row);
    }
    table(t);
    if (!c.spread_mm.empty()) {
      std::string sp;
      for (const auto& [cat, v] : c.spread_mm)
        sp += (sp.empty() ? "" : ", ") + cat + " " + format_fixed(v, 0) + " mm";
      para(
          "Spread of each category (mean distance between its stimuli's body-local joint "
          "positions): " +
          sp + ".");
    }
    if (c.strongest) {
      const CueRelation& s = c.cues[*c.strongest];
      doc.push_back({K::image, "Mean rating per stimulus against " + s.label, "cues.svg", {}});
      para("Mean rating of each stimulus against " + s.label +
           ", the cue with the largest |*r*|, by category; dashed: "
           "the least-squares line.");
    }
  }
  if (!r.notes.empty()) {
    heading("Notes");
    for (const auto& n : r.notes) para(n);
  }
  return doc;
}

std::string render_markdown(const std::vector<ReportBlock>& doc) {
  std::ostringstream o;
  bool first = true;
  for (const auto& b : doc) {
    switch (b.kind) {
      case ReportBlock::Kind::heading: o << (first ? "# " : "\n## ") << b.text << "\n\n"; break;
      case ReportBlock::Kind::paragraph: {
        std::string t;  // a lone "**" or "***" would turn bold: escape asterisks that stand alone
        for (std::size_t i = 0; i < b.text.size(); ++i) {
          bool run = b.text[i] == '*' && literal_star(b.text, i);
          t += run ? std::string("\\*") : std::string(1, b.text[i]);
        }
        o << t << "\n\n";
        break;
      }
      case ReportBlock::Kind::table: {
        const auto& t = b.table;
        o << "|";
        for (const auto& h : t.header) o << " " << md_cell(h) << " |";
        o << "\n|";
        for (std::size_t i = 0; i < t.header.size(); ++i)
          o << (i < t.align.size() && t.align[i] == 'r' ? "---:|" : ":---|");
        o << "\n";
        for (const auto& row : t.rows) {
          o << "|";
          for (const auto& c : row) {
            std::string e;
            for (char ch : md_cell(c)) e += ch == '*' ? std::string("\\*") : std::string(1, ch);
            o << " " << e << " |";
          }
          o << "\n";
        }
        o << "\n";
        break;
      }
      case ReportBlock::Kind::image: o << "![" << b.text << "](" << b.src << ")\n\n"; break;
    }
    first = false;
  }
  return o.str();
}

std::string render_html(const std::vector<ReportBlock>& doc) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>natlab "
       "analysis</title>\n<style>\n"
       "body{font-family:'DejaVu Serif',Georgia,serif;max-width:52em;margin:2em auto;padding:0 "
       "1em;color:#000}\n"
       "table{border-collapse:collapse;margin:1em 0}th,td{padding:.25em .8em}\n"
       "thead th{border-top:2px solid #000;border-bottom:1px solid #000}tbody tr:last-child "
       "td{border-bottom:2px solid #000}\n"
       "td.r,th.r{text-align:right}td.l,th.l{text-align:left}img{max-width:100%}\n</style>\n</"
       "head>\n<body>\n";
  bool first = true;
  for (const auto& b : doc) {
    switch (b.kind) {
      case ReportBlock::Kind::heading:
        o << (first ? "<h1>" : "<h2>") << html_inline(b.text) << (first ? "</h1>\n" : "</h2>\n");
        break;
      case ReportBlock::Kind::paragraph: {
        // Keep runs of asterisks (significance marks) literal; single *x* pairs are italics.
        std::string t = b.text, marked;
        for (std::size_t i = 0; i < t.size(); ++i) {
          bool run = t[i] == '*' && literal_star(t, i);
          marked += run ? '\x01' : t[i];
        }
        std::string h = html_inline(marked);
        for (auto& c : h)
          if (c == '\x01') c = '*';
        o << "<p>" << h << "</p>\n";
        break;
      }
      case ReportBlock::Kind::table: {
        const auto& t = b.table;
        auto cls = [&](std::size_t i) {
          return i < t.align.size() && t.align[i] == 'r' ? "r" : "l";
        };
        o << "<table>\n<thead><tr>";
        for (std::size_t i = 0; i < t.header.size(); ++i)
          o << "<th class=\"" << cls(i) << "\">" << html_inline(t.header[i]) << "</th>";
        o << "</tr></thead>\n<tbody>\n";
        for (const auto& row : t.rows) {
          o << "<tr>";
          for (std::size_t i = 0; i < row.size(); ++i)
            o << "<td class=\"" << cls(i) << "\">" << html_escape(row[i]) << "</td>";
          o << "</tr>\n";
        }
        o << "</tbody>\n</table>\n";
        break;
      }
      case ReportBlock::Kind::image:
        o << "<figure><img src=\"" << html_escape(b.src) << "\" alt=\"" << html_escape(b.text)
          << "\"></figure>\n";
        break;
    }
    first = false;
  }
  o << "</body>\n</html>\n";
  return o.str();
}

std::vector<std::string> report_file_names() {
  return {
      "results.json",      "descriptives.csv", "anova.csv",   "tukey.csv",  "repeated_measures.csv",
      "nonparametric.csv", "report.md",        "report.html", "figure.svg", "figure.png",
      "cues.csv",          "cues.svg",         "cues.png",    "items.svg",  "items.png"};
}

std::vector<std::string> write_report(const StudyResults& r, const fs::path& dir) {
  for (const auto& f : r.files)
    for (const auto& name : report_file_names())
      if (output::same_file(f, (dir / name).string()))
        throw Error("--out " + dir.string() + " would overwrite the input " + f + " (as " + name +
                    "): choose another output folder");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create '" + dir.string() + "': " + ec.message());
  std::vector<std::string> written;
  write_text(dir / "results.json", to_json(r).dump(2) + "\n", written);

  std::vector<std::vector<std::string>> d{
      {r.config.by, "n", "mean", "sd", "se", "median", "min", "max", "n_ratings", "rating_mean"}};
  for (const auto& x : r.descriptives)
    d.push_back({x.unit.level, std::to_string(x.unit.n), cell(x.unit.mean), cell(x.unit.sd),
                 cell(x.unit.se), cell(x.unit.median), cell(x.unit.min), cell(x.unit.max),
                 std::to_string(x.ratings.n), cell(x.ratings.mean)});
  write_text(dir / "descriptives.csv", csv(d), written);

  const auto& a = r.anova;
  write_text(dir / "anova.csv",
             csv({{"term", "df", "ss", "ms", "f", "p"},
                  {r.config.by, cell(a.df_between), cell(a.ss_between), cell(a.ms_between),
                   cell(a.f), pcell(a.p)},
                  {"Residuals", cell(a.df_within), cell(a.ss_within), cell(a.ms_within), "", ""}}),
             written);

  std::vector<std::vector<std::string>> t{{"a", "b", "diff", "lwr", "upr", "p_adj"}};
  for (const auto& p : r.tukey.pairs)
    t.push_back(
        {r.levels[p.a], r.levels[p.b], cell(p.diff), cell(p.lwr), cell(p.upr), pcell(p.p_adj)});
  write_text(dir / "tukey.csv", csv(t), written);

  std::vector<std::vector<std::string>> m{
      {"term", "df", "ss", "ms", "f", "p", "gg_epsilon", "p_gg", "hf_epsilon", "p_hf"}};
  if (r.repeated) {
    const auto& x = *r.repeated;
    m.push_back({r.config.by, cell(x.df_conditions), cell(x.ss_conditions), cell(x.ms_conditions),
                 cell(x.f), pcell(x.p), cell(x.gg_epsilon), pcell(x.p_gg), cell(x.hf_epsilon),
                 pcell(x.p_hf)});
    m.push_back(
        {"participant", cell(x.df_subjects), cell(x.ss_subjects), "", "", "", "", "", "", ""});
    m.push_back({"Residuals", cell(x.df_error), cell(x.ss_error), cell(x.ms_error), "", "", "", "",
                 "", ""});
  }
  write_text(dir / "repeated_measures.csv", csv(m), written);

  std::vector<std::vector<std::string>> np{{"test", "on", "statistic", "df", "p"}};
  np.push_back({"kruskal_wallis", to_string(r.config.unit), cell(r.kruskal_wallis.statistic),
                cell(r.kruskal_wallis.df), pcell(r.kruskal_wallis.p)});
  if (r.friedman)
    np.push_back({"friedman", "participant_means", cell(r.friedman->statistic),
                  cell(r.friedman->df), pcell(r.friedman->p)});
  write_text(dir / "nonparametric.csv", csv(np), written);

  const auto doc = report_document(r);
  write_text(dir / "report.md", render_markdown(doc), written);
  write_text(dir / "report.html", render_html(doc), written);
  if (figure_fits(r)) {
    const FigureSpec f = figure_spec(r);
    output::write_atomically((dir / "figure.svg").string(),
                             [&](const std::string& temp) { write_figure_svg(f, temp); }, true);
    written.push_back((dir / "figure.svg").string());
    output::write_atomically((dir / "figure.png").string(),
                             [&](const std::string& temp) { write_figure_png(f, temp); }, true);
    written.push_back((dir / "figure.png").string());
  }
  if (r.lmm)
    if (auto items = item_figure_spec(r)) {
      output::write_atomically(
          (dir / "items.svg").string(),
          [&](const std::string& temp) { write_item_figure_svg(*items, temp); }, true);
      written.push_back((dir / "items.svg").string());
      output::write_atomically(
          (dir / "items.png").string(),
          [&](const std::string& temp) { write_item_figure_png(*items, temp); }, true);
      written.push_back((dir / "items.png").string());
    }
  if (r.cues) {
    const CueAnalysis& c = *r.cues;
    std::vector<std::vector<std::string>> cc{{"cue", "n", "r", "p", "rho", "p_rho"}};
    for (const auto& cat : c.categories) cc.front().push_back("median_" + cat);
    for (const auto& q : c.cues) {
      std::vector<std::string> row{q.name,
                                   std::to_string(q.pearson.n),
                                   cell(q.pearson.r),
                                   pcell(q.pearson.p),
                                   cell(q.spearman.r),
                                   pcell(q.spearman.p)};
      for (const auto& [cat, v] : q.medians) row.push_back(cell(v));
      cc.push_back(row);
    }
    write_text(dir / "cues.csv", csv(cc), written);
    if (auto sc = cue_figure_spec(r)) {
      output::write_atomically((dir / "cues.svg").string(),
                               [&](const std::string& temp) { write_scatter_svg(*sc, temp); },
                               true);
      written.push_back((dir / "cues.svg").string());
      output::write_atomically((dir / "cues.png").string(),
                               [&](const std::string& temp) { write_scatter_png(*sc, temp); },
                               true);
      written.push_back((dir / "cues.png").string());
    }
  }
  return written;
}

}  // namespace natlab::analysis
