#include "stimuli/stimulus_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/paths.hpp"
#include "motion/clip_features.hpp"
#include "motion/dataset.hpp"
#include "motion/motion_io.hpp"
#include "motion/naturalness_cues.hpp"
#include "motion/representation.hpp"
#include "motion/stimulus_steps.hpp"
#include "stimuli/stimulus_manifest.hpp"

namespace natlab {

namespace {

namespace fs = std::filesystem;

std::string number(double v, int digits = 3) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string fixed(double v, int decimals = 2) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

analysis::FeatureRows feature_rows(const std::vector<const Motion*>& motions) {
  analysis::FeatureRows rows;
  rows.reserve(motions.size());
  for (const Motion* m : motions) rows.push_back(measure_clip_features(*m).values);
  return rows;
}

// "In Gen, the left forearm changes length more than in Orig (AUC 0.98; median 0.012 vs
// 0.0003)".
std::string sentence(const ClipFeatureInfo& f, const analysis::FeatureSeparation& s,
                     const std::string& a, const std::string& b) {
  const std::string unit = f.unit.empty() ? "" : " " + f.unit;
  const std::string medians = "median " + number(s.median_a) + unit + " vs " + number(s.median_b) +
                              unit + "; AUC " + fixed(s.folded);
  if (s.direction == 0) return f.label + ": no difference between " + a + " and " + b;
  return "In " + a + ", " + (s.direction > 0 ? f.higher : f.lower) + " than in " + b + " (" +
         medians + ")";
}

nlohmann::json pair_json(const std::string& a, const std::string& b,
                         const analysis::TwoSampleResult& r, int top) {
  const auto& info = clip_feature_info();
  nlohmann::json features = nlohmann::json::array();
  for (std::size_t c = 0; c < r.features.size(); ++c) {
    const auto& s = r.features[c];
    features.push_back({{"name", info[c].name},
                        {"label", info[c].label},
                        {"unit", info[c].unit},
                        {"auc", s.auc},
                        {"folded_auc", s.folded},
                        {"direction", s.direction > 0   ? "higher in " + a
                                      : s.direction < 0 ? "lower in " + a
                                                        : "no difference"},
                        {"median_" + a, s.median_a},
                        {"median_" + b, s.median_b},
                        {"effect_size_d", std::clamp(s.effect, -1e6, 1e6)},
                        {"coefficient", r.model.coefficients[c]}});
  }
  nlohmann::json top_features = nlohmann::json::array();
  for (std::size_t k = 0; k < r.ranking.size() && static_cast<int>(k) < top; ++k) {
    const std::size_t c = r.ranking[k];
    top_features.push_back({{"name", info[c].name},
                            {"folded_auc", r.features[c].folded},
                            {"sentence", sentence(info[c], r.features[c], a, b)}});
  }
  return {{"a", a},
          {"b", b},
          {"n_" + a, r.n_a},
          {"n_" + b, r.n_b},
          {"auc", r.auc},
          {"ci95", {r.ci_low, r.ci_high}},
          {"auc_over_repeats", {r.auc_min, r.auc_max}},
          {"folds", r.folds},
          {"repeats", r.repeats},
          {"lambda", r.lambda},
          {"top_features", top_features},
          {"features", features}};
}

// The dataset of the control: --dataset, else the manifest's path (as given, then beside the
// set), else the default dataset; the reason when there is none.
std::pair<std::string, std::string> control_dataset(const nlohmann::json& header,
                                                    const std::string& set_dir,
                                                    const StimulusCheckOptions& o) {
  if (!o.dataset.empty()) {
    if (!fs::is_regular_file(o.dataset)) throw Error("--dataset " + o.dataset + ": no such file");
    return {o.dataset, ""};
  }
  std::vector<std::string> tried;
  const std::string named = header.value("dataset", std::string());
  if (!named.empty()) tried.push_back(named);
  if (!named.empty() && fs::path(named).is_relative() && !set_dir.empty())
    tried.push_back((fs::path(set_dir) / named).string());
  tried.push_back(paths::default_dataset());
  for (const auto& p : tried)
    if (fs::is_regular_file(p)) return {p, ""};
  std::string list;
  for (const auto& p : tried) list += (list.empty() ? "" : ", ") + p;
  return {"", "no dataset found (tried " + list + ")"};
}

// Up to n clean clips (not padded, no frozen frames once decoded from the origin) of one split,
// in a seeded random order, decoded and put through the set's steps as its Orig were. No two
// overlap (a dataset's windows overlap by half), and a take gives a second clip only when every
// take has given one: clips of one take look alike, and a group of near-duplicates would let the
// cross-validation find them again in its own training part.
std::vector<Motion> clean_clips(const Dataset& ds, bool test, int n, const StimulusSteps& steps,
                                std::mt19937_64& rng) {
  std::vector<int> pool = ds.indices(test);
  for (std::size_t i = pool.size(); i > 1; --i)
    std::swap(pool[i - 1], pool[static_cast<std::size_t>(rng() % i)]);
  std::vector<Motion> out;
  std::vector<const ClipProvenance*> taken;
  std::map<int, int> per_take;
  std::vector<bool> used(pool.size(), false);
  for (int round = 1; static_cast<int>(out.size()) < n; ++round) {
    const std::size_t before = out.size();
    for (std::size_t k = 0; k < pool.size() && static_cast<int>(out.size()) < n; ++k) {
      const ClipProvenance& p = ds.provenance[static_cast<std::size_t>(pool[k])];
      if (used[k] || per_take[p.source] >= round) continue;
      used[k] = true;
      bool overlaps = p.padded;
      for (const ClipProvenance* t : taken)
        overlaps = overlaps || (t->source == p.source && t->start < p.end && p.start < t->end);
      if (overlaps) continue;
      Motion m = decode_motion(ds.clip(pool[k]), ds.window, ds.fps, RootState{});
      if (count_frozen_frames(m) != 0) continue;
      out.push_back(prepare_stimulus_motion(m, steps, "Orig").motion);
      taken.push_back(&p);
      ++per_take[p.source];
    }
    if (out.size() == before && std::find(used.begin(), used.end(), false) == used.end()) break;
  }
  return out;
}

std::vector<CheckedStimulus> load_stimuli(const StimulusManifest& set) {
  std::vector<CheckedStimulus> out;
  for (const auto& s : set.stimuli) {
    const std::string path = set.file_path(s);
    try {
      out.push_back({s.id, s.category, load_motion_npy(path, set.fps)});
    } catch (const std::exception& e) {
      const std::string what = e.what();
      // The loader's messages name the file already; a bare one gets it here.
      throw Error(what.find(path) == std::string::npos ? path + ": " + what : what);
    }
  }
  return out;
}

nlohmann::json options_json(const StimulusCheckOptions& o) {
  return {{"folds", o.test.folds},        {"repeats", o.test.repeats},     {"seed", o.test.seed},
          {"lambda", o.test.lambda},      {"bootstrap", o.test.bootstrap}, {"control", o.control},
          {"control_min", o.control_min}, {"control_max", o.control_max},  {"dataset", o.dataset}};
}

// The pairs of categories, from each stimulus's features (measured once, used by two pairs).
nlohmann::json compare_category_rows(const std::vector<CheckedStimulus>& stimuli,
                                     const analysis::FeatureRows& rows,
                                     const StimulusCheckOptions& options) {
  std::map<std::string, analysis::FeatureRows> by;
  for (std::size_t i = 0; i < stimuli.size(); ++i) by[stimuli[i].category].push_back(rows[i]);
  nlohmann::json pairs = nlohmann::json::array();
  for (auto [a, b] : {std::pair{"Gen", "Orig"}, {"Bln", "Orig"}, {"Gen", "Bln"}})
    if (by[a].size() >= 2 && by[b].size() >= 2)
      pairs.push_back(pair_json(
          a, b, analysis::classifier_two_sample_test(by[a], by[b], options.test), options.top));
  return pairs;
}

// Every stimulus's features, for a reader who wants to look further (numpy, R).
nlohmann::json stimulus_rows_json(const std::vector<CheckedStimulus>& stimuli,
                                  const analysis::FeatureRows& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < stimuli.size(); ++i)
    out.push_back(
        {{"id", stimuli[i].id}, {"category", stimuli[i].category}, {"features", rows[i]}});
  return out;
}

}  // namespace

std::string manifest_digest(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

nlohmann::json compare_motion_groups(const std::string& name_a, const std::vector<const Motion*>& a,
                                     const std::string& name_b, const std::vector<const Motion*>& b,
                                     const StimulusCheckOptions& options) {
  const auto r =
      analysis::classifier_two_sample_test(feature_rows(a), feature_rows(b), options.test);
  return pair_json(name_a, name_b, r, options.top);
}

nlohmann::json compare_categories(const std::vector<CheckedStimulus>& stimuli,
                                  const StimulusCheckOptions& options) {
  std::vector<const Motion*> motions;
  for (const auto& s : stimuli) motions.push_back(&s.motion);
  return compare_category_rows(stimuli, feature_rows(motions), options);
}

nlohmann::json control_check(const nlohmann::json& header, const std::string& set_dir, int n_orig,
                             const StimulusCheckOptions& o, std::ostream* log) {
  auto skipped = [&](const std::string& why) {
    if (log) *log << "control skipped: " << why << "\n";
    return nlohmann::json{{"status", "skipped"}, {"reason", why}};
  };
  if (!o.control) return skipped("not asked for (--no-control)");
  const auto [path, missing] = control_dataset(header, set_dir, o);
  if (path.empty()) return skipped(missing);
  const Dataset ds = load_dataset(path);
  const std::string want = header.value("dataset_fingerprint", std::string());
  if (!want.empty() && ds.fingerprint() != want)
    return skipped(path + " is not the set's dataset (fingerprint " + ds.fingerprint() +
                   ", the manifest's " + want + ")");
  const StimulusSteps steps = StimulusSteps::from_manifest(header);
  const int n = std::clamp(n_orig, o.control_min, o.control_max);
  std::mt19937_64 rng(o.test.seed ^ 0x9e3779b97f4a7c15ULL);
  const std::vector<Motion> train = clean_clips(ds, false, n, steps, rng);
  const std::vector<Motion> test = clean_clips(ds, true, n, steps, rng);
  if (train.size() < 2 || test.size() < 2)
    return skipped(path + " has too few clean clips (" + std::to_string(train.size()) +
                   " training, " + std::to_string(test.size()) + " test)");
  if (log)
    *log << "control: " << train.size() << " training-split against " << test.size()
         << " test-split clips of " << path << "\n";
  std::vector<const Motion*> pa, pb;
  for (const auto& m : train) pa.push_back(&m);
  for (const auto& m : test) pb.push_back(&m);
  nlohmann::json j = compare_motion_groups("train", pa, "test", pb, o);
  j["status"] = "done";
  j["dataset"] = path;
  j["steps"] = steps.to_json();
  return j;
}

nlohmann::json check_stimulus_set(const std::string& dir, const StimulusCheckOptions& o,
                                  std::ostream* log) {
  const StimulusManifest set = read_stimulus_manifest(dir);
  if (set.stimuli.empty()) throw Error(set.path + ": the set has no stimuli");
  const std::vector<CheckedStimulus> stimuli = load_stimuli(set);
  nlohmann::json counts = nlohmann::json::object();
  for (const auto& [c, k] : set.counts()) counts[c] = k;
  const int n_orig = set.counts().count("Orig") ? set.counts().at("Orig") : 0;
  std::vector<const Motion*> motions;
  for (const auto& s : stimuli) motions.push_back(&s.motion);
  const analysis::FeatureRows rows = feature_rows(motions);
  nlohmann::json names = nlohmann::json::array();
  for (const auto& f : clip_feature_info()) names.push_back(f.name);
  return {{"format", kStimulusCheckFormat},
          {"version", kStimulusCheckVersion},
          {"manifest", set.path},
          {"manifest_digest", manifest_digest(set.text)},
          {"counts", counts},
          {"features", static_cast<int>(clip_feature_info().size())},
          {"options", options_json(o)},
          {"pairs", compare_category_rows(stimuli, rows, o)},
          {"control", control_check(set.header, dir, std::max(n_orig, 2), o, log)},
          {"feature_names", names},
          {"stimuli", stimulus_rows_json(stimuli, rows)}};
}

std::optional<nlohmann::json> read_current_check(const std::string& dir,
                                                 const StimulusCheckOptions& options) {
  const fs::path file = fs::path(dir) / "check.json";
  const fs::path manifest = fs::path(dir) / "manifest.json";
  if (!fs::is_regular_file(file) || !fs::is_regular_file(manifest)) return std::nullopt;
  try {
    std::ifstream in(file);
    nlohmann::json j = nlohmann::json::parse(in);
    std::ifstream min(manifest, std::ios::binary);
    std::stringstream text;
    text << min.rdbuf();
    if (j.value("format", "") != kStimulusCheckFormat ||
        j.value("version", 0) != kStimulusCheckVersion ||
        j.value("manifest_digest", "") != manifest_digest(text.str()) ||
        j.value("options", nlohmann::json()) != options_json(options))
      return std::nullopt;
    return j;
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

std::string check_summary(const nlohmann::json& check) {
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %5s %5s  %6s  %-15s  %s\n", "pair", "n A", "n B", "AUC",
                "95 % interval", "top feature (its own AUC)");
  os << line;
  std::vector<nlohmann::json> rows(check.at("pairs").begin(), check.at("pairs").end());
  const nlohmann::json& control = check.at("control");
  if (control.value("status", "") == "done") rows.push_back(control);
  for (const auto& p : rows) {
    const std::string a = p.at("a"), b = p.at("b");
    const auto& top = p.at("top_features");
    const std::string name = a == "train" ? "control" : a + "-" + b;
    const std::string feature = top.empty()
                                    ? ""
                                    : top[0].at("name").get<std::string>() + " (" +
                                          fixed(top[0].at("folded_auc").get<double>()) + ")";
    std::snprintf(line, sizeof line, "%-12s %5d %5d  %6.3f  [%5.3f, %5.3f]  %s\n", name.c_str(),
                  p.at("n_" + a).get<int>(), p.at("n_" + b).get<int>(), p.at("auc").get<double>(),
                  p.at("ci95")[0].get<double>(), p.at("ci95")[1].get<double>(), feature.c_str());
    os << line;
  }
  if (control.value("status", "") != "done")
    os << "control: skipped, " << control.value("reason", std::string("no reason given")) << "\n";
  for (const auto& p : rows) {
    const std::string a = p.at("a"), b = p.at("b");
    os << "\n"
       << (a == "train" ? "control (training- vs test-split clips)" : a + " vs " + b)
       << ": what gives it away\n";
    for (const auto& t : p.at("top_features"))
      os << "  " << t.at("sentence").get<std::string>() << "\n";
  }
  return os.str();
}

}  // namespace natlab
