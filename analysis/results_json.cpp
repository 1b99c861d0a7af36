// results.json: every figure of an analysis, full precision, NA as null (schema in
// docs/analysis.md).
#include <cmath>

#include "analysis/figure.hpp"
#include "analysis/format.hpp"
#include "analysis/report.hpp"
#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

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
  j["stimulus_check"] =
      r.stimulus_check ? stimulus_check_summary(*r.stimulus_check) : json(nullptr);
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

FittedEffects read_fitted_effects(const std::string& path) {
  json j;
  try {
    j = json::parse(output::read_text_file(path, path));
  } catch (const json::exception& e) {
    throw Error(path + ": not JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != results_format)
    throw Error(path + ": not a natlab analysis (results.json of natlab analyze, format " +
                results_format + ")");
  const json version = j.value("version", json(nullptr));
  if (!version.is_number_integer() || version.get<long long>() != results_version)
    throw Error(path + ": results version " + version.dump() + ", but this natlab reads version " +
                std::to_string(results_version));
  for (const char* member : {"descriptives", "anova"})
    if (!j.contains(member)) throw Error(path + ": no \"" + std::string(member) + "\" member");
  FittedEffects f;
  try {
    for (const auto& d : j.at("descriptives"))
      if (d.contains("ratings") && d["ratings"].contains("mean") &&
          d["ratings"]["mean"].is_number())
        f.means[d.at("level").get<std::string>()] = d["ratings"]["mean"].get<double>();
    const auto& ms = j.at("anova").at("within").at("ms");
    if (ms.is_number()) f.sd_residual = std::sqrt(ms.get<double>());
    // The linear mixed model's variance components (as R's VarCorr: group, var1, var2, sd).
    const json* vc = nullptr;
    if (j.contains("linear_mixed_model") && j["linear_mixed_model"].is_object() &&
        j["linear_mixed_model"].contains("variance_components"))
      vc = &j["linear_mixed_model"]["variance_components"];
    if (vc && vc->is_array()) {
      auto text = [](const json& v, const char* key) {
        return v.contains(key) && v[key].is_string() ? v[key].get<std::string>() : std::string();
      };
      for (const auto& v : *vc) {
        if (!v.is_object() || !v.contains("sd") || !v["sd"].is_number() || !text(v, "var2").empty())
          continue;
        const std::string group = text(v, "group"), var1 = text(v, "var1");
        const double sd = v["sd"].get<double>();
        if (group == "participant" && var1 == "(Intercept)") f.sd_participant = sd;
        if (group == "stimulus" && var1 == "(Intercept)") f.sd_stimulus = sd;
        if (group == "Residual") f.sd_residual = sd;
      }
      f.from_mixed_model = true;
    }
  } catch (const json::exception& e) {
    throw Error(path + ": " + e.what());
  }
  return f;
}

}  // namespace natlab::analysis
