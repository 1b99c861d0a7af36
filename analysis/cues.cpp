#include "analysis/cues.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;

namespace {

struct KnownCue {
  const char* key;
  const char* label;
};
// The cues of `natlab stimuli build` (docs/protocol.md), in the order the report lists them.
constexpr KnownCue known_cues[] = {
    {"planted_foot_speed_m_per_s", "Planted-foot speed (m/s)"},
    {"high_frequency_share", "Velocity power above 8 Hz (share)"},
    {"root_jitter_m_per_s2", "Root jitter (m/s\u00B2)"},
    {"bone_length_cv", "Bone-length CV"},
    {"bone_length_cv_max", "Bone-length CV, largest"},
    {"frozen_frames", "Frozen frames"},
    {"mean_jerk_m_per_s3", "Mean jerk (m/s\u00B3)"},
    {"planted_fraction", "Planted fraction"},
    {"planted_foot_vertical_speed_m_per_s", "Planted-foot vertical speed (m/s)"},
    {"odd_even_acceleration_ratio", "Odd/even-frame acceleration ratio"},
};

int known_rank(const std::string& key) {
  for (std::size_t i = 0; i < std::size(known_cues); ++i)
    if (key == known_cues[i].key) return static_cast<int>(i);
  return static_cast<int>(std::size(known_cues));
}

double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool has_manifest(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "manifest.json", ec);
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

std::string cue_label(const std::string& key) {
  const int k = known_rank(key);
  return k < static_cast<int>(std::size(known_cues)) ? known_cues[k].label : key;
}

CueManifest read_cue_manifest(const std::string& dir) {
  std::error_code ec;
  fs::path path = fs::is_directory(dir, ec) ? fs::path(dir) / "manifest.json" : fs::path(dir);
  CueManifest m;
  m.path = path.string();
  m.dir = fs::is_directory(dir, ec) ? dir : path.parent_path().string();
  std::ifstream in(path);
  if (!in) throw Error("cannot open the stimulus set's manifest '" + m.path + "'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw Error(m.path + ": not a JSON file: " + e.what());
  }
  if (!j.is_object() || !j.contains("stimuli") || !j["stimuli"].is_array())
    throw Error(m.path + ": no \"stimuli\" array (is this a natlab stimulus set's manifest.json?)");
  std::size_t index = 0;
  for (const auto& s : j["stimuli"]) {
    if (!s.is_object() || !s.contains("id") || !s["id"].is_string())
      throw Error(m.path + ": stimuli[" + std::to_string(index) + "] has no string \"id\"");
    ManifestStimulus st;
    st.id = s["id"].get<std::string>();
    st.category = s.value("category", std::string());
    if (s.contains("cues") && s["cues"].is_object())
      for (const auto& [key, value] : s["cues"].items())
        if (value.is_number()) st.cues[key] = value.get<double>();
    m.stimuli.push_back(std::move(st));
    ++index;
  }
  if (j.contains("spread_mm") && j["spread_mm"].is_object())
    for (const auto& [category, value] : j["spread_mm"].items())
      if (value.is_number()) m.spread_mm[category] = value.get<double>();
  return m;
}

std::optional<std::string> recorded_stimuli_dir(const std::vector<std::string>& inputs,
                                                std::vector<std::string>* notes) {
  std::vector<std::string> found, missing;
  auto consider = [&](const fs::path& session, const fs::path& base) {
    nlohmann::json j;
    try {
      std::ifstream in(session);
      j = nlohmann::json::parse(in);
    } catch (const std::exception&) {
      return;
    }
    if (!j.is_object() || !j.contains("stimuli_dir") || !j["stimuli_dir"].is_string()) return;
    const std::string recorded = j["stimuli_dir"].get<std::string>();
    if (recorded.empty()) return;
    const fs::path p(recorded);
    std::string hit;
    if (has_manifest(p)) {
      hit = p.string();
    } else if (p.is_relative() && has_manifest(base / p)) {
      hit = (base / p).string();
    }
    auto& list = hit.empty() ? missing : found;
    const std::string& value = hit.empty() ? recorded : hit;
    if (std::find(list.begin(), list.end(), value) == list.end()) list.push_back(value);
  };
  for (const auto& arg : inputs) {
    std::error_code ec;
    const fs::path in(arg);
    std::vector<fs::path> sessions;
    fs::path base = in;
    if (fs::is_directory(in, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(
               in, fs::directory_options::follow_directory_symlink, ec))
        if (e.is_regular_file() && ends_with(e.path().filename().string(), "_session.json"))
          sessions.push_back(e.path());
    } else if (fs::is_regular_file(in, ec)) {
      base = in.parent_path().empty() ? fs::path(".") : in.parent_path();
      for (const auto& e : fs::directory_iterator(base, ec))
        if (e.is_regular_file() && ends_with(e.path().filename().string(), "_session.json"))
          sessions.push_back(e.path());
    }
    std::sort(sessions.begin(), sessions.end());
    for (const auto& s : sessions) consider(s, base);
  }
  if (notes) {
    if (found.empty() && !missing.empty())
      notes->push_back("the session files name the stimulus set '" + missing.front() +
                       "', which is not here (give --stimuli DIR)");
    if (found.size() > 1)
      notes->push_back("the session files name " + std::to_string(found.size()) +
                       " stimulus sets; the cues are those of '" + found.front() + "'");
  }
  if (found.empty()) return std::nullopt;
  return found.front();
}

CueAnalysis relate_cues(const RatingTable& table, const CueManifest& manifest,
                        const std::vector<std::string>& level_order) {
  CueAnalysis a;
  a.stimuli_dir = manifest.dir;
  a.manifest_path = manifest.path;
  std::map<std::string, const ManifestStimulus*> by_id;
  for (const auto& s : manifest.stimuli) by_id[s.id] = &s;
  std::map<std::string, std::pair<double, long>> sums;
  for (const auto& r : table.rows) {
    auto& s = sums[r.stimulus];
    s.first += r.value;
    ++s.second;
  }
  for (const auto& [id, sc] : sums) {
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      a.unmatched.push_back(id);
      continue;
    }
    a.stimuli.push_back({id, it->second->category, sc.second,
                         sc.first / static_cast<double>(sc.second), it->second->cues});
  }
  if (a.stimuli.empty())
    throw Error("none of the " + std::to_string(sums.size()) + " rated stimuli is listed in " +
                manifest.path);

  std::set<std::string> present;
  for (const auto& s : a.stimuli) present.insert(s.category);
  for (const auto& l : level_order)
    if (present.count(l)) a.categories.push_back(l);
  for (const auto& c : present)
    if (std::find(a.categories.begin(), a.categories.end(), c) == a.categories.end())
      a.categories.push_back(c);

  std::set<std::string> keys;
  for (const auto& s : a.stimuli)
    for (const auto& [k, v] : s.cues) keys.insert(k);
  std::vector<std::string> names(keys.begin(), keys.end());
  std::stable_sort(names.begin(), names.end(), [](const std::string& x, const std::string& y) {
    return known_rank(x) < known_rank(y);
  });
  for (const auto& name : names) {
    CueRelation c;
    c.name = name;
    c.label = cue_label(name);
    std::vector<double> x, y;
    std::map<std::string, std::vector<double>> per;
    for (const auto& s : a.stimuli) {
      auto it = s.cues.find(name);
      if (it == s.cues.end() || !std::isfinite(it->second)) continue;
      x.push_back(it->second);
      y.push_back(s.mean_rating);
      per[s.category].push_back(it->second);
    }
    c.pearson = pearson(x, y);
    c.spearman = spearman(x, y);
    for (const auto& cat : a.categories) c.medians.emplace_back(cat, median_of(per[cat]));
    a.cues.push_back(std::move(c));
  }
  for (std::size_t i = 0; i < a.cues.size(); ++i) {
    const double r = a.cues[i].pearson.r;
    if (!std::isfinite(r)) continue;
    if (!a.strongest || std::abs(r) > std::abs(a.cues[*a.strongest].pearson.r)) a.strongest = i;
  }
  for (const auto& cat : a.categories) {
    auto it = manifest.spread_mm.find(cat);
    if (it != manifest.spread_mm.end()) a.spread_mm.emplace_back(cat, it->second);
  }
  return a;
}

}  // namespace natlab::analysis
