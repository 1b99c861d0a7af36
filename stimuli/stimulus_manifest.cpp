#include "stimuli/stimulus_manifest.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "core/error.hpp"

namespace natlab {
namespace {

namespace fs = std::filesystem;

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

bool safe_id(const std::string& id) {
  return !id.empty() && id.size() <= 64 &&
         id.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") ==
             std::string::npos;
}

// Typed access to one entry of "stimuli", each problem named "PATH: stimuli[I].FIELD: what".
struct Entry {
  const nlohmann::json& json;
  std::string where;  // "PATH: stimuli[I]."

  Error error(const std::string& field, const std::string& what) const {
    return Error(where + field + ": " + what);
  }
  const nlohmann::json& member(const std::string& field) const {
    if (!json.contains(field)) throw error(field, "missing");
    return json[field];
  }
  std::string text(const std::string& field) const {
    const nlohmann::json& v = member(field);
    if (!v.is_string()) throw error(field, "expected a string, not " + v.dump());
    return v.get<std::string>();
  }
  // A file name inside the set's folder (never followed out of it).
  std::string file(const std::string& field, const std::string& dir) const {
    std::string name = text(field);
    if (!output::is_inside(dir, name))
      throw error(field, "'" + name + "' is not a file inside the set's folder");
    return name;
  }
  int count(const std::string& field) const {
    const nlohmann::json& v = member(field);
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 10000000)
      throw error(field, "expected a whole number of frames >= 1, not " + v.dump());
    return v.get<int>();
  }
};

}  // namespace

std::string counts_text(const std::map<std::string, int>& counts) {
  std::string s;
  for (const char* c : kCategories) {
    auto it = counts.find(c);
    s += (s.empty() ? "" : ", ") + std::to_string(it == counts.end() ? 0 : it->second) + " " + c;
  }
  return s;
}

std::string StimulusManifest::file_path(const ManifestStimulus& s) const {
  return (fs::path(dir) / s.file).string();
}

std::string StimulusManifest::video_path(const ManifestStimulus& s) const {
  return (fs::path(dir) / s.video).string();
}

std::map<std::string, int> StimulusManifest::counts() const {
  std::map<std::string, int> n;
  for (const auto& s : stimuli) ++n[s.category];
  return n;
}

StimulusManifest read_stimulus_manifest(const std::string& dir, const std::string& protocol) {
  StimulusManifest m;
  m.dir = dir;
  m.path = (fs::path(dir) / "manifest.json").string();
  const std::string build = "natlab stimuli build" + (protocol.empty() ? "" : " " + protocol);
  std::error_code ec;
  if (!fs::exists(m.path, ec))
    throw Error(dir + ": not a stimulus set (no manifest.json; make one with `" + build +
                (protocol.empty() ? "" : " --out " + dir) + "`)");
  m.text = output::read_text_file(m.path, m.path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(m.text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(m.path + ": not JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != kStimulusSetFormat)
    throw Error(m.path + ": not a natlab stimulus set manifest (format is not '" +
                kStimulusSetFormat + "')");
  const std::string rebuild = " (build the set again with `" + build + "`)";
  if (!j.contains("version") || !j["version"].is_number_integer())
    throw Error(m.path + ": the manifest has no version; natlab reads stimulus set version " +
                std::to_string(kStimulusSetVersion) + rebuild);
  if (const auto v = j["version"].get<long long>(); v != kStimulusSetVersion)
    throw Error(m.path + ": stimulus set version " + std::to_string(v) +
                ", but this natlab reads version " + std::to_string(kStimulusSetVersion) + rebuild);
  if (!j.contains("fps") || !j["fps"].is_number() || !(j["fps"].get<double>() > 0))
    throw Error(m.path + ": the manifest does not say the set's frame rate (fps)" + rebuild);
  m.fps = j["fps"].get<double>();
  if (!j.contains("stimuli") || !j["stimuli"].is_array())
    throw Error(m.path + ": stimuli: expected an array of stimuli" + rebuild);

  std::map<std::string, std::size_t> first_of;  // id → its entry
  const nlohmann::json& list = j["stimuli"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Entry e{list[i], m.path + ": stimuli[" + std::to_string(i) + "]."};
    if (!list[i].is_object())
      throw Error(m.path + ": stimuli[" + std::to_string(i) + "]: expected an object, not " +
                  list[i].dump());
    ManifestStimulus s;
    s.id = e.text("id");
    if (!safe_id(s.id)) throw e.error("id", "'" + s.id + "' is not letters, digits, - and _");
    if (auto [at, added] = first_of.emplace(s.id, i); !added)
      throw e.error(
          "id", "'" + s.id + "' appears twice (also stimuli[" + std::to_string(at->second) + "])");
    s.category = e.text("category");
    if (!is_category(s.category))
      throw e.error("category", "'" + s.category + "' is not a category (Gen, Orig or Bln)");
    s.file = e.file("file", dir);
    s.video = e.file("video", dir);
    s.frames = e.count("frames");
    m.stimuli.push_back(std::move(s));
  }
  if (m.stimuli.empty()) throw Error(m.path + ": the set has no stimuli");
  m.header = j;
  m.header.erase("stimuli");
  return m;
}

void check_set_matches(const StimulusManifest& set, const SetExpectations& expect) {
  const std::string protocol = expect.protocol_path.empty() ? "the protocol" : expect.protocol_path;
  if (std::abs(set.fps - expect.fps) > 1e-9)
    throw Error(set.path + ": the set is at " + number(set.fps) + " fps, but " + protocol +
                " asks for " + std::to_string(expect.fps) + " ([stimuli] fps)");
  for (const auto& s : set.stimuli)
    if (s.frames != expect.frames)
      throw Error("stimulus '" + s.id + "' has " + std::to_string(s.frames) + " frame" +
                  (s.frames == 1 ? "" : "s") + ", but " + protocol + " asks for " +
                  std::to_string(expect.frames) + " ([stimuli] frames)");
  const std::map<std::string, int> have = set.counts();
  bool same = true;
  for (const char* c : kCategories) {
    auto want = expect.counts.find(c);
    auto got = have.find(c);
    same = same && (want == expect.counts.end() ? 0 : want->second) ==
                       (got == have.end() ? 0 : got->second);
  }
  if (!same)
    throw Error(set.dir + ": the set has " + counts_text(have) + " stimuli, but " + protocol +
                " asks for " + counts_text(expect.counts) +
                " ([stimuli.gen], [stimuli.orig], [stimuli.bln] count); build the set from this "
                "protocol, or " +
                expect.command + " it with the protocol it was built from");
}

}  // namespace natlab
