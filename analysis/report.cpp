// The report as a document (headings, paragraphs in a paper's words, tables, figures), built
// once from the results and rendered as Markdown and HTML (report_render.cpp).
#include <algorithm>
#include <cmath>

#include "analysis/figure.hpp"
#include "analysis/format.hpp"
#include "analysis/report.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The report lists up to this many significant pairs in words and this many rows of Tukey's
// table; tukey.csv and results.json always have every pair.
constexpr std::size_t max_listed_pairs = 10;
constexpr std::size_t max_table_pairs = 50;

std::string pair_name(const StudyResults& r, const TukeyPair& p) {
  return r.levels[p.a] + "\u2013" + r.levels[p.b];
}

const char* unit_phrase(Unit u) {
  switch (u) {
    case Unit::rating: return "single ratings";
    case Unit::participant: return "participant means";
    case Unit::stimulus: return "stimulus means";
  }
  return "";
}

// The cue table's medians: 3 significant digits, whole numbers from 100 on.
std::string cue_value(double x) {
  if (std::isnan(x)) return "NA";
  return std::abs(x) >= 100 ? format_fixed(x, 0) : format_number(x, 3);
}

}  // namespace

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
    // Say it with the level that is rated higher as the subject's comparison: "A were less likely than B".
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
  if (r.stimulus_check) append_check_section(*r.stimulus_check, doc);
  if (!r.notes.empty()) {
    heading("Notes");
    for (const auto& n : r.notes) para(n);
  }
  return doc;
}

}  // namespace natlab::analysis
