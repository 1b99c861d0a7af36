#include "analysis/study.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.hpp"

namespace natlab::analysis {

const char* to_string(Unit u) {
  switch (u) {
    case Unit::rating: return "rating";
    case Unit::participant: return "participant";
    case Unit::stimulus: return "stimulus";
  }
  return "?";
}

Unit parse_unit(const std::string& s) {
  if (s == "rating") return Unit::rating;
  if (s == "participant") return Unit::participant;
  if (s == "stimulus") return Unit::stimulus;
  throw Error("unknown unit '" + s + "' (expected rating, participant or stimulus)");
}

namespace {

// Level order like R's factor(): sorted in the C locale.
std::vector<std::string> level_order(const RatingTable& t, const StudyConfig& c) {
  std::set<std::string> present;
  for (const auto& r : t.rows) present.insert(r.group);
  if (c.levels.empty()) return {present.begin(), present.end()};
  for (const auto& l : c.levels)
    if (!present.count(l))
      throw Error("level '" + l + "' of '" + c.by + "' does not occur in the data");
  for (const auto& l : present)
    if (std::find(c.levels.begin(), c.levels.end(), l) == c.levels.end())
      throw Error("level '" + l + "' of '" + c.by + "' is not in the given level list");
  return c.levels;
}

// Means of `value` per key within each level: map level -> key -> (sum, count).
using Cells = std::vector<std::map<std::string, std::pair<double, long>>>;

Cells cell_sums(const RatingTable& t, const std::map<std::string, std::size_t>& index,
                std::string Rating::*key) {
  Cells cells(index.size());
  for (const auto& r : t.rows) {
    auto& cell = cells[index.at(r.group)][r.*key];
    cell.first += r.value;
    ++cell.second;
  }
  return cells;
}

// The ordinal mixed model, or a note naming why the data cannot support it; the rest of the
// analysis stands either way.
void fit_ordinal_model(const RatingTable& table, const StudyConfig& config, StudyResults& res) {
  const std::string prefix = "ordinal model: ";
  if (res.levels.size() > max_ordinal_levels) {
    res.notes.push_back(
        "The ordinal mixed model (clmm) was not fitted: " + std::to_string(res.levels.size()) +
        " levels are more than the " + std::to_string(max_ordinal_levels) + " it is fitted for.");
    return;
  }
  try {
    res.ordinal =
        analyze_ordinal(table, res.levels, config.conf_level, config.scale_min, config.scale_max);
    res.notes.insert(res.notes.end(), res.ordinal->notes.begin(), res.ordinal->notes.end());
  } catch (const Error& e) {
    std::string why = e.what();
    if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    res.notes.push_back("The ordinal mixed model (clmm) was not fitted: " + why + ".");
  }
}

// The linear mixed model, or a note naming why the data cannot support it.
void fit_linear_model(const RatingTable& table, const StudyConfig& config, StudyResults& res) {
  const std::string what =
      config.random_slopes ? "The linear mixed model with random slopes" : "The linear mixed model";
  if (res.levels.size() > max_lmm_levels) {
    res.notes.push_back(what + " (lmer) was not fitted: " + std::to_string(res.levels.size()) +
                        " levels are more than the " + std::to_string(max_lmm_levels) +
                        " it is fitted for.");
    return;
  }
  if (config.random_slopes && res.levels.size() > max_lmm_slope_levels) {
    res.notes.push_back(what + " (lmer) was not fitted: " + std::to_string(res.levels.size()) +
                        " levels are more than the " + std::to_string(max_lmm_slope_levels) +
                        " that random slopes are fitted for (a " +
                        std::to_string(res.levels.size()) + " x " +
                        std::to_string(res.levels.size()) +
                        " covariance matrix per participant); without --random-slopes it is.");
    return;
  }
  try {
    LmmOptions o;
    o.random_slopes = config.random_slopes;
    o.by = config.by;
    res.lmm = fit_lmm(table, res.levels, o);
    if (res.lmm->singular) {
      std::string terms;
      for (const auto& t : res.lmm->singular_terms) terms += (terms.empty() ? "" : ", ") + t;
      res.notes.push_back("The linear mixed model's fit is singular (lme4's isSingular: theta " +
                          terms +
                          " below 1e-4): a variance is estimated at or near zero, or a correlation "
                          "at \u00B11; the model is more "
                          "complex than the data support.");
    }
    for (const auto& w : res.lmm->warnings) res.notes.push_back("Linear mixed model: " + w + ".");
  } catch (const Error& e) {
    res.notes.push_back(what + " (lmer) was not fitted: " + std::string(e.what()) + ".");
  }
}

std::vector<StimulusMean> stimulus_means(const RatingTable& t,
                                         const std::map<std::string, std::size_t>& index) {
  std::map<std::string, StimulusMean> by_name;
  for (const auto& r : t.rows) {
    auto [it, fresh] = by_name.try_emplace(r.stimulus);
    if (fresh) {
      it->second.stimulus = r.stimulus;
      it->second.level = index.at(r.group);
    }
    it->second.mean += r.value;
    ++it->second.n;
  }
  std::vector<StimulusMean> out;
  for (auto& [name, m] : by_name) {
    m.mean /= static_cast<double>(m.n);
    out.push_back(m);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const StimulusMean& a, const StimulusMean& b) { return a.level < b.level; });
  return out;
}

}  // namespace

StudyResults analyze_study(const RatingTable& table, const StudyConfig& config,
                           const CueManifest* cues) {
  StudyResults res;
  res.config = config;
  res.files = table.files;
  res.skipped = table.skipped;
  res.n_ratings = static_cast<long>(table.rows.size());
  res.n_missing = table.missing;
  res.n_out_of_scale = table.out_of_scale;
  res.bad_rows = table.bad_rows;
  res.levels = level_order(table, config);
  if (res.levels.size() < 2)
    throw Error("need at least 2 levels of '" + config.by + "', found " +
                std::to_string(res.levels.size()));
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < res.levels.size(); ++i) index[res.levels[i]] = i;
  {
    std::set<std::string> p, s;
    for (const auto& r : table.rows) {
      p.insert(r.participant);
      s.insert(r.stimulus);
    }
    res.n_participants = p.size();
    res.n_stimuli = s.size();
  }

  Groups raw(res.levels.size());
  for (const auto& r : table.rows) raw[index[r.group]].push_back(r.value);
  Groups units;
  if (config.unit == Unit::rating) {
    units = raw;
  } else {
    const Cells cells = cell_sums(
        table, index, config.unit == Unit::participant ? &Rating::participant : &Rating::stimulus);
    for (const auto& level : cells) {
      units.emplace_back();
      for (const auto& [key, sc] : level) units.back().push_back(sc.first / sc.second);
    }
  }
  for (std::size_t i = 0; i < res.levels.size(); ++i) {
    LevelSummary s;
    s.unit = describe(res.levels[i], units[i]);
    s.ratings = describe(res.levels[i], raw[i]);
    for (const auto& [v, c] : distribution(raw[i])) s.counts.emplace_back(v, c);
    res.descriptives.push_back(std::move(s));
  }
  {
    std::size_t n_units = 0;
    for (const auto& g : units) n_units += g.size();
    if (n_units <= res.levels.size())
      throw Error(std::to_string(n_units) + " " + to_string(config.unit) + " value(s) for " +
                  std::to_string(res.levels.size()) + " levels of '" + config.by +
                  "': the ANOVA needs more values than levels (with --unit " +
                  to_string(config.unit) + ", each level needs at least one and some level two)");
  }
  res.anova = one_way_anova(units);
  // With no variation inside any level F is infinite and every Tukey interval has width 0:
  // nothing can be tested, whatever the means.
  if (!(res.anova.ss_within > 0))
    throw Error("the " + std::string(to_string(config.unit)) +
                " values do not vary within any level of '" + config.by +
                "' (each level's values are all equal): the ANOVA's F and Tukey's test are not "
                "defined for these data");
  res.tukey = tukey_hsd(units, res.anova, config.conf_level);
  res.kruskal_wallis = kruskal_wallis(units);

  // Participant x level means for the within-subject view.
  const Cells by_participant = cell_sums(table, index, &Rating::participant);
  std::set<std::string> everyone;
  for (const auto& level : by_participant)
    for (const auto& [p, sc] : level) everyone.insert(p);
  SubjectTable y;
  for (const auto& p : everyone) {
    std::vector<double> row;
    for (const auto& level : by_participant) {
      auto it = level.find(p);
      if (it == level.end()) break;
      row.push_back(it->second.first / it->second.second);
    }
    if (row.size() == res.levels.size()) {
      y.push_back(std::move(row));
    } else {
      res.excluded_participants.push_back(p);
    }
  }
  if (!res.excluded_participants.empty())
    res.notes.push_back(std::to_string(res.excluded_participants.size()) +
                        " participant(s) without ratings in every level are left out of the "
                        "repeated-measures ANOVA and the Friedman test");
  if (y.size() >= 2) {
    res.repeated = repeated_measures_anova(y);
    res.friedman = friedman(y);
  } else {
    res.notes.push_back(
        "fewer than 2 participants rated every level: no repeated-measures ANOVA or Friedman test");
  }
  if (cues) {
    res.cues = relate_cues(table, *cues,
                           config.by == "category" ? res.levels : std::vector<std::string>{});
    if (!res.cues->unmatched.empty())
      res.notes.push_back(std::to_string(res.cues->unmatched.size()) +
                          " rated stimulus/stimuli not in " + cues->path +
                          " are left out of the section on ratings and motion cues");
  } else {
    res.notes.push_back(
        "no stimulus set given (--stimuli DIR) or found through the session files: the section on "
        "ratings and motion cues is omitted");
  }
  res.stimulus_means = stimulus_means(table, index);
  if (config.linear_model) fit_linear_model(table, config, res);
  if (config.ordinal_model) fit_ordinal_model(table, config, res);
  if (res.n_out_of_scale > 0)
    res.notes.push_back(std::to_string(res.n_out_of_scale) +
                        " rating(s) off the scale were left out (--exclude-out-of-scale)");
  for (const auto& b : res.bad_rows) res.notes.push_back(b);
  if (res.n_missing > 0)
    res.notes.push_back(std::to_string(res.n_missing) +
                        " rating(s) were n/a (no response) and are left out");
  for (const auto& s : res.skipped) res.notes.push_back("skipped " + s.file + ": " + s.reason);
  return res;
}

}  // namespace natlab::analysis
