// natlab analyze: the statistics and report of a naturalness study; natlab stats: the studentized
// range distribution (R's ptukey/qtukey) on the command line.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "analysis/cues.hpp"
#include "analysis/format.hpp"
#include "analysis/ratings.hpp"
#include "analysis/report.hpp"
#include "analysis/studentized_range.hpp"
#include "analysis/study.hpp"
#include "app/cli_options.hpp"
#include "app/commands.hpp"
#include "app/written_files.hpp"
#include "core/error.hpp"
#include "stimuli/stimulus_check.hpp"

namespace natlab::cli {

namespace {

namespace an = natlab::analysis;

// The set's check (docs/stimulus-check.md): its check.json when that is current, else run now.
// A set whose motions are not here (an online study's copy) gets a note instead.
void attach_stimulus_check(an::StudyResults& r, const std::string& dir) {
  const StimulusCheckOptions options;
  try {
    if (auto current = read_current_check(dir, options)) {
      std::cout << "stimulus check from " << dir << "/check.json\n";
      r.stimulus_check = std::move(current);
      return;
    }
    std::cout << "checking whether the categories of " << dir << " can be told apart\n";
    r.stimulus_check = check_stimulus_set(dir, options, &std::cout);
  } catch (const Error& e) {
    r.notes.push_back(std::string("The check whether the categories can be told apart did not "
                                  "run: ") +
                      e.what());
  }
}

struct AnalyzeOptions {
  std::vector<std::string> inputs;
  std::string out;
  std::string by = "category";
  std::string unit = "rating";
  std::vector<std::string> levels;
  double conf_level = 0.95;
  std::string
      stimuli;  // the stimulus set folder (manifest.json); empty: the one the session files name
  std::vector<int> scale{1, 5};
  bool exclude_out_of_scale = false;
  std::string mixed =
      "all";  // the mixed models after the thesis's analysis: all, lmm, clmm or none
  bool random_slopes = false;  // lmm: (1 + by | participant)
};

int parse_k(const std::string& s) {
  double k = parse_number(s, "K", true);
  if (k != std::floor(k) || k < 2 || k > 1e6)
    throw Error("K '" + s + "' must be a whole number of means >= 2");
  return static_cast<int>(k);
}

std::string print_value(double v) {
  if (std::isinf(v)) return "Inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void run_analyze(const AnalyzeOptions& o) {
  an::ReadOptions ro;
  ro.by = o.by;
  if (o.scale.size() != 2 || o.scale[0] >= o.scale[1])
    throw Error("--scale must be MIN,MAX with MIN < MAX (e.g. 1,5), not " +
                std::to_string(o.scale.size()) + " number(s)");
  ro.scale_min = o.scale[0];
  ro.scale_max = o.scale[1];
  ro.exclude_out_of_scale = o.exclude_out_of_scale;
  const an::RatingTable table = an::read_ratings(o.inputs, ro);
  an::StudyConfig config;
  config.by = o.by;
  config.unit = an::parse_unit(o.unit);
  config.levels = o.levels;
  config.conf_level = o.conf_level;
  config.ordinal_model = o.mixed == "all" || o.mixed == "clmm";
  config.linear_model = o.mixed == "all" || o.mixed == "lmm";
  config.random_slopes = o.random_slopes;
  config.scale_min = o.scale[0];
  config.scale_max = o.scale[1];
  std::optional<an::CueManifest> manifest;
  std::vector<std::string> cue_notes;
  if (!o.stimuli.empty()) {
    manifest = an::read_cue_manifest(o.stimuli);
  } else if (auto dir = an::recorded_stimuli_dir(o.inputs, &cue_notes)) {
    manifest = an::read_cue_manifest(*dir);
    std::cout << "motion cues from " << manifest->path << " (named by the session files)\n";
  }
  an::StudyResults r = an::analyze_study(table, config, manifest ? &*manifest : nullptr);
  r.notes.insert(r.notes.end(), cue_notes.begin(), cue_notes.end());
  if (manifest) attach_stimulus_check(r, manifest->dir);
  const std::vector<std::string> written = an::write_report(r, o.out);

  const auto& a = r.anova;
  std::cout << r.n_ratings << " ratings, " << r.n_participants << " participants, "
            << r.levels.size() << " levels of " << o.by
            << (r.n_missing ? ", " + std::to_string(r.n_missing) + " n/a" : "") << "\n";
  for (const auto& d : r.descriptives)
    std::cout << "  " << d.unit.level << ": n = " << d.unit.n
              << ", M = " << an::format_fixed(d.unit.mean, 2)
              << ", SE = " << an::format_fixed(d.unit.se, 3) << "\n";
  std::cout << "ANOVA (" << an::to_string(config.unit) << "): F("
            << an::format_number(a.df_between, 6) << ", " << an::format_number(a.df_within, 6)
            << ") = " << an::format_fixed(a.f, 3) << ", p = " << an::format_p(a.p) << "\n";
  const std::size_t shown_pairs = 10;
  for (std::size_t i = 0; i < r.tukey.pairs.size() && i < shown_pairs; ++i) {
    const auto& p = r.tukey.pairs[i];
    std::cout << "  Tukey " << r.levels[p.a] << "-" << r.levels[p.b]
              << ": diff = " << an::format_fixed(p.diff, 3) << ", p adj = " << an::format_p(p.p_adj)
              << " " << an::stars(p.p_adj) << "\n";
  }
  if (r.tukey.pairs.size() > shown_pairs)
    std::cout << "  ... and " << r.tukey.pairs.size() - shown_pairs << " more pairs in tukey.csv\n";
  if (r.lmm) {
    const auto& m = *r.lmm;
    const auto& f = m.anova;
    std::cout << "linear mixed model (lmer, REML): F(" << an::format_number(f.num_df, 6) << ", "
              << an::format_fixed(f.den_df, 2) << ") = " << an::format_fixed(f.f, 3)
              << ", p = " << an::format_p(f.p) << " (Satterthwaite); SD";
    for (const auto& v : m.variances)
      if (v.var2.empty())
        std::cout << " "
                  << (v.group == "Residual"
                          ? std::string("residual")
                          : v.group + (v.var1 == "(Intercept)" ? "" : " " + v.var1))
                  << " " << an::format_fixed(v.sdcor, 3);
    std::cout << (m.singular ? "; singular fit" : "") << "\n";
    for (const auto& c : m.contrasts)
      std::cout << "  " << m.levels[c.a] << " - " << m.levels[c.b] << ": "
                << an::format_fixed(c.estimate, 3) << ", t(" << an::format_fixed(c.df, 1)
                << ") = " << an::format_fixed(c.t, 2) << ", p (Tukey) = " << an::format_p(c.p)
                << " " << an::stars(c.p) << "\n";
  }
  if (r.ordinal) {
    const auto& m = *r.ordinal;
    std::cout << "ordinal mixed model (clmm): LR chi2(" << an::format_number(m.lr_df, 6)
              << ") = " << an::format_fixed(m.lr, 3) << ", p = " << an::format_p(m.lr_p)
              << "; SD participant " << an::format_fixed(m.fit.sd_participant, 3) << ", stimulus "
              << an::format_fixed(m.fit.sd_stimulus, 3) << "\n";
    for (const auto& c : m.contrasts)
      std::cout << "  " << m.levels[c.a] << "-" << m.levels[c.b] << ": odds ratio "
                << an::format_fixed(c.odds_ratio, 3) << " [" << an::format_fixed(c.or_lower, 3)
                << ", " << an::format_fixed(c.or_upper, 3) << "], p = " << an::format_p(c.p)
                << "\n";
  }
  if (r.cues) {
    const auto& c = *r.cues;
    std::cout << "motion cues of " << c.stimuli.size() << " stimuli against their mean rating:\n";
    for (const auto& q : c.cues)
      std::cout << "  " << q.label << ": r = " << an::format_fixed(q.pearson.r, 3)
                << ", p = " << an::format_p(q.pearson.p)
                << ", rho = " << an::format_fixed(q.spearman.r, 3) << "\n";
  }
  for (const auto& n : r.notes) std::cout << "note: " << n << "\n";
  print_written(std::cout, written);
}

}  // namespace

void add_analysis_commands(CLI::App& app) {
  auto opts = std::make_shared<AnalyzeOptions>();
  CLI::App* analyze = app.add_subcommand("analyze",
                                         "Analyse a naturalness study: descriptives, one-way "
                                         "ANOVA, Tukey's HSD, repeated-measures ANOVA "
                                         "(Greenhouse-Geisser), Kruskal-Wallis and Friedman tests, "
                                         "then the mixed models (lme4's lmer with "
                                         "lmerTest and emmeans, ordinal's clmm); writes "
                                         "results.json, CSV tables, report.md, report.html and "
                                         "the figures (SVG, PNG).");
  analyze->footer(
      "Input: the study app's DATADIR/sub-ID/beh/sub-ID_task-naturalness_beh.tsv files, folders of "
      "them, or any\n"
      "TSV/CSV (.csv is comma-separated) with the columns participant, stimulus, category (or the "
      "--by column)\n"
      "and rating, in any order; extra columns are ignored. A rating of n/a (or NA) is no "
      "response: it is left\n"
      "out and counted. Folders are searched recursively; *_events.tsv and files without those "
      "columns are\n"
      "skipped there, with a note. A file given twice (or two files with the same contents), a "
      "duplicated column or\n"
      "a trial rated twice (same participant, session, stimulus and repetition) is an error; a row "
      "with too few fields\n"
      "(a write cut short by a crash) is left out and named.\n"
      "With --stimuli DIR (or a stimulus set named in the session files) the report adds \"Ratings "
      "and motion\n"
      "cues\": each cue of DIR/manifest.json against the stimuli's mean ratings.\n"
      "See docs/analysis.md for the results.json schema and the methods.");
  analyze->add_option("data", opts->inputs, "TSV/CSV files or folders of them")->required();
  analyze->add_option("--out,-o", opts->out, "output folder (created if needed)")->required();
  analyze->add_option("--by", opts->by, "grouping column")->capture_default_str();
  analyze
      ->add_option("--unit", opts->unit,
                   "unit of observation: rating (each rating), participant (a participant's mean "
                   "per level) or "
                   "stimulus (a stimulus's mean over participants)")
      ->check(CLI::IsMember({"rating", "participant", "stimulus"}))
      ->capture_default_str();
  analyze
      ->add_option("--levels", opts->levels,
                   "order of the levels in tables and figure, e.g. Orig,Gen,Bln (default: sorted)")
      ->delimiter(',');
  analyze->add_option("--conf-level", opts->conf_level, "confidence level of Tukey's intervals")
      ->check(CLI::Range(0.5, 0.9999))
      ->capture_default_str();
  analyze
      ->add_option("--scale", opts->scale,
                   "the rating scale MIN,MAX: ratings must be whole numbers in it")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  analyze->add_flag("--exclude-out-of-scale", opts->exclude_out_of_scale,
                    "leave out ratings that are not whole numbers on the scale (counted in the "
                    "report) instead of stopping");
  analyze->add_option("--stimuli", opts->stimuli,
                      "the stimulus set folder (with manifest.json) whose motion cues the report "
                      "relates to the ratings "
                      "(default: the one the session files name, when it exists here)");
  analyze
      ->add_option("--mixed", opts->mixed,
                   "mixed models after the thesis's analysis: all, lmm (linear mixed model), clmm "
                   "(ordinal mixed model) or none")
      ->check(CLI::IsMember({"all", "lmm", "clmm", "none"}))
      ->capture_default_str();
  analyze->add_flag("--random-slopes", opts->random_slopes,
                    "linear mixed model with by-participant random slopes for the levels, (1 + "
                    "category | participant), "
                    "instead of random intercepts only");
  analyze->callback([opts] { run_analyze(*opts); });

  CLI::App* stats =
      app.add_subcommand("stats", "Distributions used by the analysis, for use outside a study");
  stats->require_subcommand(1);
  struct TukeyArgs {
    std::string x, k, df;
    bool upper = false;
  };
  auto pt = std::make_shared<TukeyArgs>();
  CLI::App* ptukey = stats->add_subcommand("ptukey",
                                           "P(Q <= q) of the studentized range distribution for K "
                                           "means and DF degrees of freedom, as R's ptukey");
  ptukey->add_option("Q", pt->x, "quantile q >= 0")->required();
  ptukey->add_option("K", pt->k, "number of means (>= 2)")->required();
  ptukey->add_option("DF", pt->df, "degrees of freedom (>= 1, or inf)")->required();
  ptukey->add_flag("--upper", pt->upper,
                   "print the upper tail P(Q > q), accurate far out (not 1 - lower)");
  ptukey->callback([pt] {
    double q = parse_number(pt->x, "Q", true);
    if (!(q >= 0) && !std::isinf(q)) throw Error("Q '" + pt->x + "' must be >= 0");
    double v = an::ptukey(q, parse_k(pt->k), parse_number(pt->df, "DF", true), !pt->upper);
    std::cout << (v == 0 && q > 0 && pt->upper ? std::string("< 1e-300") : print_value(v)) << "\n";
  });
  auto qt = std::make_shared<TukeyArgs>();
  CLI::App* qtukey = stats->add_subcommand("qtukey",
                                           "Quantile of the studentized range distribution for K "
                                           "means and DF degrees of freedom, as R's qtukey");
  qtukey->add_option("P", qt->x, "probability in [0, 1]")->required();
  qtukey->add_option("K", qt->k, "number of means (>= 2)")->required();
  qtukey->add_option("DF", qt->df, "degrees of freedom (>= 1, or inf)")->required();
  qtukey->add_flag("--upper", qt->upper, "P is an upper-tail probability P(Q > q)");
  qtukey->callback([qt] {
    double v = an::qtukey(parse_number(qt->x, "P", true), parse_k(qt->k),
                          parse_number(qt->df, "DF", true), !qt->upper);
    std::cout << print_value(v) << "\n";
  });
}

}  // namespace natlab::cli
