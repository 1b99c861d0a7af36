// natlab power: the power of a planned study by simulation (analysis/power.hpp), the design from
// a protocol file. Runs no model, so it lives in natlab itself (no libtorch, no SDL).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "analysis/format.hpp"
#include "analysis/power.hpp"
#include "analysis/report.hpp"
#include "app/cli_options.hpp"
#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/written_files.hpp"
#include "core/error.hpp"
#include "core/toml_section.hpp"
#include "experiment/session_protocol.hpp"
#include "generator/protocol.hpp"

namespace natlab::cli {
namespace {

namespace an = natlab::analysis;

struct PowerCommandOptions {
  std::string protocol;
  std::vector<std::string> effect;  // LEVEL=DIFF
  double mean = std::nan("");       // reference mean; default the scale's middle
  double sd_participant = 0, sd_stimulus = 0, sd_residual = 1;
  bool sd_participant_set = false, sd_stimulus_set = false, sd_residual_set = false;
  std::string from;
  std::string participants = "5,10,20,40";
  long simulations = 1000;
  std::uint64_t seed = 1;
  double alpha = 0.05;
  std::vector<std::string> analyses{"anova", "tukey"};
  bool continuous = false;
  int threads = 0;
  std::string out;
};

// The fitted analysis's means per level, and SDs: from its linear mixed model's variance
// components where results.json has them, else the ANOVA's residual SD only.
void read_results(const std::string& path, const an::PowerDesign& design, an::PowerEffects& e,
                  std::vector<std::string>& notes, bool& have_sds) {
  an::FittedEffects fitted;
  try {
    fitted = an::read_fitted_effects(path);
  } catch (const Error& ex) {
    throw Error("--from: " + std::string(ex.what()));
  }
  e.means.clear();
  for (const auto& l : design.levels) {
    auto it = fitted.means.find(l);
    if (it == fitted.means.end())
      throw Error("--from: " + path + ": has no mean rating for level '" + l + "' of the protocol");
    e.means.push_back(it->second);
  }
  e.sd_participant = fitted.sd_participant;
  e.sd_stimulus = fitted.sd_stimulus;
  e.sd_residual = fitted.sd_residual;
  have_sds = fitted.from_mixed_model;
  if (fitted.from_mixed_model)
    notes.push_back(
        "means per level and SDs of participants, stimuli and residual from the linear mixed model "
        "in " +
        path);
  else
    notes.push_back(
        "means per level and the residual SD (sqrt of the ANOVA's MS within) from " + path +
        "; it has no linear mixed model, so the participant and stimulus SDs are 0 unless given");
}

// The design from a protocol file: the stimulus counts of [stimuli.gen], [stimuli.orig] and
// [stimuli.bln], the [session] repetitions and scale. The whole file is checked by the readers
// `stimuli build` and `run` use, so a typo anywhere in it is "FILE:LINE: KEY: what" here too.
an::PowerDesign read_design(const std::string& path) {
  const TomlFile file = TomlFile::read(path, "protocol");
  const Protocol protocol = parse_protocol(file);
  const experiment::SessionProtocol session = experiment::parse_session_protocol(file);
  an::PowerDesign design;
  for (const auto& [level, count] : {std::pair{"Bln", protocol.stimuli.bln},
                                     {"Gen", protocol.stimuli.gen},
                                     {"Orig", protocol.stimuli.orig}})  // sorted, as natlab analyze
    if (count > 0) design.levels.push_back(level), design.stimuli.push_back(count);
  design.repetitions = session.repetitions;
  design.scale_min = 1;
  design.scale_max = session.scale.points;
  return design;
}

std::string fixed(double v, int d) {
  return std::isfinite(v) ? an::format_fixed(v, d) : std::string("-");
}

void run_power(const PowerCommandOptions& o) {
  an::PowerDesign design = read_design(o.protocol);
  design.discrete = !o.continuous;

  an::PowerEffects e;
  std::vector<std::string> notes;
  bool have_sds = false;
  if (!o.from.empty()) {
    if (!o.effect.empty()) throw Error("give either --effect or --from, not both");
    read_results(o.from, design, e, notes, have_sds);
  } else {
    if (o.effect.empty())
      throw Error(
          "no effect to plan for: give --effect LEVEL=DIFF,... (e.g. --effect Gen=-1.0,Orig=0.2) "
          "or --from results.json");
    const double ref = std::isnan(o.mean) ? (design.scale_min + design.scale_max) / 2.0 : o.mean;
    e.means.assign(design.levels.size(), ref);
    for (const auto& item : o.effect) {
      const auto eq = item.find('=');
      if (eq == std::string::npos)
        throw Error("--effect: '" + item + "' is not LEVEL=DIFF (e.g. Gen=-1.0)");
      const std::string level = item.substr(0, eq);
      const auto it = std::find(design.levels.begin(), design.levels.end(), level);
      if (it == design.levels.end()) {
        std::string known;
        for (const auto& l : design.levels) known += (known.empty() ? "" : ", ") + l;
        throw Error("--effect: no level '" + level +
                    "' in the protocol's design (levels: " + known + ")");
      }
      e.means[static_cast<std::size_t>(it - design.levels.begin())] =
          ref + parse_number(item.substr(eq + 1), "--effect " + level);
    }
  }
  if (o.sd_participant_set) e.sd_participant = o.sd_participant;
  if (o.sd_stimulus_set) e.sd_stimulus = o.sd_stimulus;
  if (o.sd_residual_set) e.sd_residual = o.sd_residual;

  an::PowerOptions po;
  po.participants.clear();
  std::stringstream list(o.participants);
  for (std::string item; std::getline(list, item, ',');) {
    if (item.empty()) continue;
    const double v = parse_number(item, "--participants");
    if (v != std::floor(v) || v < 2 || v > 1e6)
      throw Error("--participants: '" + item + "' is not a whole number of participants >= 2");
    po.participants.push_back(static_cast<int>(v));
  }
  if (po.participants.empty())
    throw Error("--participants: the list is empty (give e.g. --participants 5,10,20,40)");
  po.simulations = o.simulations;
  po.seed = o.seed;
  po.alpha = o.alpha;
  po.anova = po.tukey = po.clmm = po.lmm = false;
  for (const auto& a : o.analyses) {
    if (a == "anova")
      po.anova = true;
    else if (a == "tukey")
      po.tukey = true;
    else if (a == "clmm")
      po.clmm = true;
    else if (a == "lmm")
      po.lmm = true;
    else
      throw Error("--analyses: unknown analysis '" + a + "' (anova, tukey, clmm, lmm)");
  }
  po.threads = o.threads > 0 ? o.threads
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  design.validate();
  e.validate(design);
  po.validate();

  std::string levels_text, means_text;
  for (std::size_t l = 0; l < design.levels.size(); ++l) {
    levels_text += (l ? ", " : "") + design.levels[l] + " " + std::to_string(design.stimuli[l]);
    means_text += (l ? ", " : "") + design.levels[l] + " " + an::format_fixed(e.means[l], 2);
  }
  std::cout << "design of " << o.protocol << ": stimuli " << levels_text << ", "
            << design.repetitions << " repetitions, ratings " << design.scale_min << "\u2013"
            << design.scale_max << (design.discrete ? " (whole numbers)" : " (continuous)") << "\n";
  std::cout << "assumed: mean rating " << means_text << "; SD participant "
            << an::format_fixed(e.sd_participant, 2) << ", stimulus "
            << an::format_fixed(e.sd_stimulus, 2) << ", residual "
            << an::format_fixed(e.sd_residual, 2) << "; alpha " << an::format_number(po.alpha, 3)
            << ", " << po.simulations << " simulations per point, seed " << po.seed << "\n";
  for (const auto& n : notes) std::cout << "note: " << n << "\n";

  const long total = po.simulations * static_cast<long>(po.participants.size());
  std::cout.flush();  // the header before the bar on stderr
  ProgressBar bar("power", total);
  po.progress = [&bar](long done, long) { bar.update(done); };
  an::PowerResult r = an::simulate_power(design, e, po);
  bar.finish();
  r.notes.insert(r.notes.begin(), notes.begin(), notes.end());

  std::ostringstream head;
  char buf[64];
  head << "participants  ratings";
  if (po.anova)
    head << "   ANOVA"
         << (design.discrete || e.sd_participant > 0 || e.sd_stimulus > 0 ? "" : " (exact)");
  for (const auto& [a, b] : r.pairs) {
    std::snprintf(buf, sizeof buf, "  %9s", (design.levels[a] + "-" + design.levels[b]).c_str());
    if (po.tukey) head << buf;
  }
  if (po.clmm) head << "    clmm";
  if (po.lmm) head << "     LMM";
  std::cout << "power (share of simulated studies significant at alpha"
            << (po.tukey ? "; Tukey pairs by p adj" : "") << "):\n"
            << head.str() << "\n";
  for (const auto& p : r.points) {
    std::snprintf(buf, sizeof buf, "%12d  %7ld", p.participants, p.n_ratings);
    std::cout << buf;
    if (po.anova) {
      std::cout << "   " << fixed(p.anova, 3);
      if (std::isfinite(p.anova_exact)) std::cout << " (" << fixed(p.anova_exact, 3) << ")";
    }
    if (po.tukey)
      for (double t : p.tukey) {
        std::snprintf(buf, sizeof buf, "  %9s", fixed(t, 3).c_str());
        std::cout << buf;
      }
    if (po.clmm) std::cout << "   " << fixed(p.clmm, 3);
    if (po.lmm) std::cout << "   " << fixed(p.lmm, 3);
    std::cout << "\n";
  }
  const double worst = an::power_mc_se(0.5, po.simulations);
  std::cout << "Monte Carlo standard error of each share: at most " << an::format_fixed(worst, 3)
            << " (at 0.5)\n";
  for (std::size_t i = notes.size(); i < r.notes.size(); ++i)
    std::cout << "note: " << r.notes[i] << "\n";
  if (!o.out.empty()) {
    print_written(std::cout, an::write_power_report(r, o.out));
  } else {
    std::cout << "(--out DIR writes power.json, power.csv and the figure power.svg/png)\n";
  }
}

}  // namespace

void add_power_command(CLI::App& app) {
  auto o = std::make_shared<PowerCommandOptions>();
  CLI::App* power = app.add_subcommand("power",
                                       "Power of a planned study by simulation: the protocol's "
                                       "design (stimuli per category, repetitions, rating scale) "
                                       "simulated many times with the assumed effects, each "
                                       "simulated study analysed as natlab analyze does; prints "
                                       "power against the number of participants, and with --out "
                                       "writes power.json, power.csv and a figure.");
  power->footer(
      "A simulated rating is mean[category] + a[participant] + b[stimulus] + noise (normal, SDs "
      "--sd-participant,\n"
      "--sd-stimulus, --sd-residual), rounded to the nearest whole number on the protocol's scale "
      "(unless --continuous).\n"
      "Analyses: anova (one-way ANOVA on single ratings, the thesis's), tukey (Tukey's HSD per "
      "pair), clmm (the ordinal\n"
      "mixed model's likelihood-ratio test; slow: two fits per study), lmm (the linear mixed "
      "model's F test, Satterthwaite\n"
      "df). With --continuous and only residual noise the\n"
      "ANOVA's exact (noncentral F) power is printed beside the simulated one.\n"
      "Example: natlab power protocols/naturalness.toml --effect Gen=-1.0,Orig=0.2 "
      "--sd-participant 0.5 \\\n"
      "           --sd-stimulus 0.4 --participants 5,10,20,40 --out power/\n"
      "See docs/analysis.md, \"Planning a study: power\".");
  power
      ->add_option("protocol", o->protocol,
                   "the protocol file (its [stimuli] counts and [session] repetitions and scale)")
      ->required();
  power
      ->add_option("--effect", o->effect,
                   "mean rating of a category minus the reference mean, LEVEL=DIFF, "
                   "comma-separated (e.g. Gen=-1.0,Orig=0.2); "
                   "categories not named: 0")
      ->delimiter(',');
  power->add_option("--mean", o->mean,
                    "the reference mean rating (default: the middle of the scale)");
  power->add_option("--from", o->from,
                    "results.json of natlab analyze: its mean rating per category and SDs (from "
                    "its linear mixed model when "
                    "present, else the ANOVA's residual SD) as the assumed effects");
  power
      ->add_option("--sd-participant", o->sd_participant,
                   "SD of the participants' offsets (default 0)")
      ->each([o](const std::string&) { o->sd_participant_set = true; });
  power->add_option("--sd-stimulus", o->sd_stimulus, "SD of the stimuli's offsets (default 0)")
      ->each([o](const std::string&) { o->sd_stimulus_set = true; });
  power->add_option("--sd-residual", o->sd_residual, "SD of each rating's noise (default 1)")
      ->each([o](const std::string&) { o->sd_residual_set = true; });
  power
      ->add_option("--participants", o->participants,
                   "numbers of participants to simulate, comma-separated")
      ->capture_default_str();
  power->add_option("--simulations", o->simulations, "simulated studies per number of participants")
      ->capture_default_str();
  add_seed_option(power, o->seed, "seed of the simulations (same seed, same result)")
      ->capture_default_str();
  power->add_option("--alpha", o->alpha, "significance level")->capture_default_str();
  power
      ->add_option("--analyses", o->analyses,
                   "analyses to run on each simulated study: anova, tukey, clmm, lmm")
      ->delimiter(',')
      ->capture_default_str();
  power->add_flag("--continuous", o->continuous,
                  "keep the simulated ratings continuous (no rounding to the scale)");
  power->add_option("--threads", o->threads, "threads (default: all cores)");
  power->add_option(
      "--out,-o", o->out,
      "folder for power.json, power.csv, power.svg and power.png (created if needed)");
  power->callback([o] { run_power(*o); });
}

}  // namespace natlab::cli
