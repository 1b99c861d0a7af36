#include "experiment/web_export.hpp"

#include <unistd.h>
#include <zip.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/paths.hpp"
#include "experiment/mp4_info.hpp"
#include "experiment/session_protocol.hpp"
#include "generator/protocol.hpp"
#include "stimuli/stimulus_manifest.hpp"

namespace natlab::experiment {
namespace fs = std::filesystem;
namespace {

// natlab's own files of the site, from experiment/web.
const char* const kSiteFiles[] = {"natlab-study.js", "plugin-natlab-rating.js",
                                  "natlab-schedule.js", "natlab.css"};

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// What the protocol's [stimuli] and [render] tables ask of the set and the screen, read by the
// reader `stimuli build` and `run` use (generator/protocol.hpp), so the whole file is checked.
struct SetNeeds {
  std::string name;
  int frames = 0, fps = 0;
  std::map<std::string, int> counts;
  std::string background, figure;  // "#rrggbb"
};

SetNeeds read_set_needs(const TomlFile& file) {
  const Protocol p = parse_protocol(file);
  const StimulusProtocol& st = p.stimuli;
  return {p.name,
          st.frames,
          st.fps,
          {{"Gen", st.gen}, {"Orig", st.orig}, {"Bln", st.bln}},
          colour_text(p.render.style.background),
          colour_text(p.render.style.figure)};
}

struct CheckedSet {
  StimulusManifest manifest;
  Mp4Info video;  // of the first video: size, frame rate, codec (all are alike)
};

// The stimulus set as `natlab run` checks it (experiment/stimulus_list.cpp), from the manifest
// alone: format, version, frame rate, counts per category, frames per stimulus; then every video
// exists, is an MP4 with the stimulus's frames at the set's frame rate, and all have one size and codec.
CheckedSet check_set(const std::string& dir, const SetNeeds& needs, const std::string& protocol) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error("--stimuli " + dir +
                ": no such folder (make a stimulus set with `natlab stimuli build " + protocol +
                " --out " + dir + "`)");
  CheckedSet set{read_stimulus_manifest(dir, protocol), {}};
  check_set_matches(set.manifest, {protocol, needs.frames, needs.fps, needs.counts, "export"});
  const StimulusManifest& m = set.manifest;

  std::string missing;
  int n_missing = 0;
  for (const auto& s : m.stimuli)
    if (!fs::is_regular_file(m.video_path(s), ec))
      missing += (n_missing++ < 5 ? (missing.empty() ? "" : ", ") + m.video_path(s) : "");
  if (n_missing)
    throw Error("the online study shows the set's rendered videos, but " +
                std::to_string(n_missing) + " of " + std::to_string(m.stimuli.size()) +
                " are missing (" + missing + (n_missing > 5 ? ", ..." : "") +
                "); make them with `natlab render " + dir + "`");
  for (std::size_t i = 0; i < m.stimuli.size(); ++i) {
    const auto& s = m.stimuli[i];
    const std::string bad = "stimulus '" + s.id + "': video " + m.video_path(s);
    Mp4Info info;
    try {
      info = probe_mp4(m.video_path(s));
    } catch (const Error& e) {
      throw Error(bad + " cannot be used: " + e.what() + " (make it again with `natlab render " +
                  dir + "`)");
    }
    if (info.frames != s.frames)
      throw Error(bad + " has " + std::to_string(info.frames) + " frames, but its motion has " +
                  std::to_string(s.frames) + " (make it again with `natlab render " + dir + "`)");
    if (std::abs(info.fps - m.fps) > 0.01 * m.fps)
      throw Error(bad + " is at " + number(info.fps) + " fps, but the set at " + number(m.fps));
    if (info.width <= 0 || info.height <= 0) throw Error(bad + " has no picture size");
    if (i == 0) {
      set.video = info;
    } else if (info.width != set.video.width || info.height != set.video.height ||
               info.codec != set.video.codec) {
      throw Error(bad + " is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                  " " + info.codec + ", but " + m.video_path(m.stimuli[0]) + " is " +
                  std::to_string(set.video.width) + "x" + std::to_string(set.video.height) + " " +
                  set.video.codec +
                  ": the set's videos must be alike (render them again with `natlab render " + dir +
                  "`)");
    }
  }
  if (set.video.codec.rfind("avc1.", 0) != 0 && set.video.codec.rfind("avc3.", 0) != 0)
    throw Error(m.video_path(m.stimuli[0]) + ": its codec is '" + set.video.codec +
                "', not H.264: browsers play H.264 MP4 (`natlab render` writes them)");
  return set;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw Error("cannot write " + path.string());
}

void copy_new(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::none, ec);
  if (ec) throw Error("cannot copy " + from.string() + " to " + to.string() + ": " + ec.message());
}

// A UUID (version-4 layout) derived from `text`, so the same export gives the same archive and
// JATOS recognises a re-import of the same study.
std::string uuid_of(const std::string& text) {
  std::uint64_t a = 1469598103934665603ULL, b = 0x9e3779b97f4a7c15ULL;
  for (unsigned char c : text) {
    a = (a ^ c) * 1099511628211ULL;
    b = (b ^ c) * 0x100000001b3ULL + (b >> 29);
  }
  a = (a & 0xffffffffffff0fffULL) | 0x4000ULL;
  b = (b & 0x3fffffffffffffffULL) | 0x8000000000000000ULL;
  char buf[40];
  std::snprintf(
      buf, sizeof buf, "%08llx-%04llx-%04llx-%04llx-%012llx",
      static_cast<unsigned long long>(a >> 32), static_cast<unsigned long long>((a >> 16) & 0xffff),
      static_cast<unsigned long long>(a & 0xffff), static_cast<unsigned long long>(b >> 48),
      static_cast<unsigned long long>(b & 0xffffffffffffULL));
  return buf;
}

// The JATOS study archive: STUDY.jas (the study's properties, format version 3) and the study's
// folder, as JATOS's "Import study" reads it.
void write_jzip(const std::string& path, const fs::path& site, const std::string& dir_name,
                const nlohmann::json& jas) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_EXCL, &err);
  if (!z) throw Error("cannot write " + path + " (libzip error " + std::to_string(err) + ")");
  auto fail = [&](const std::string& what) {
    std::string msg = std::string(zip_strerror(z));
    zip_discard(z);
    throw Error("cannot write " + path + ": " + what + ": " + msg);
  };
  const std::string jas_text = jas.dump(2) + "\n";
  zip_source_t* src = zip_source_buffer(z, jas_text.data(), jas_text.size(), 0);
  if (!src || zip_file_add(z, (dir_name + ".jas").c_str(), src, ZIP_FL_ENC_UTF_8) < 0) {
    if (src) zip_source_free(src);
    fail("the .jas file");
  }
  if (zip_dir_add(z, dir_name.c_str(), ZIP_FL_ENC_UTF_8) < 0) fail("the study folder");
  std::vector<fs::path> entries;
  for (const auto& e : fs::recursive_directory_iterator(site)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const auto& p : entries) {
    const std::string name = dir_name + "/" + fs::relative(p, site).generic_string();
    if (fs::is_directory(p)) {
      if (zip_dir_add(z, name.c_str(), ZIP_FL_ENC_UTF_8) < 0) fail(name);
      continue;
    }
    zip_source_t* f = zip_source_file(z, p.c_str(), 0, -1);
    zip_int64_t index = f ? zip_file_add(z, name.c_str(), f, ZIP_FL_ENC_UTF_8) : -1;
    if (index < 0) {
      if (f) zip_source_free(f);
      fail(name);
    }
    if (p.extension() == ".mp4")
      zip_set_file_compression(z, static_cast<zip_uint64_t>(index), ZIP_CM_STORE,
                               0);  // compressed already
  }
  if (zip_close(z) < 0) fail("closing");
}

struct TempFolder {
  fs::path path;
  bool keep = false;
  ~TempFolder() {
    std::error_code ec;
    if (!keep && !path.empty()) fs::remove_all(path, ec);
  }
};

// What an export is made of, each input read and checked once.
struct Study {
  std::string protocol_text;
  SessionProtocol session;
  CheckedSet set;
  nlohmann::json config;  // study-config.js
};

Study prepare_study(const WebExportOptions& o) {
  if (o.target != "static" && o.target != "jatos")
    throw Error("--target must be static or jatos, not '" + o.target + "'");
  output::check_input_file(o.protocol, "protocol " + o.protocol, "a protocol file");
  Study study;
  study.protocol_text = output::read_text_file(o.protocol, "protocol " + o.protocol);
  const TomlFile protocol(study.protocol_text, o.protocol);  // parsed once
  study.session = parse_session_protocol(protocol);          // the [session] table, strictly
  const SetNeeds needs = read_set_needs(protocol);
  study.set = check_set(o.stimuli, needs, o.protocol);
  const SessionProtocol& session = study.session;
  const CheckedSet& set = study.set;
  const int n = static_cast<int>(set.manifest.stimuli.size());
  if (session.repetitions > 1 && n < 2)
    throw Error("a stimulus shown more than once needs at least 2 stimuli to avoid repeats");

  nlohmann::json stimuli = nlohmann::json::array();
  for (const auto& s : set.manifest.stimuli)
    stimuli.push_back({{"id", s.id},
                       {"category", s.category},
                       {"video", "stimuli/" + s.id + ".mp4"},
                       {"frames", s.frames}});
  const RatingScale& sc = session.scale;
  const nlohmann::json& header = set.manifest.header;
  study.config = {
      {"format", "natlab-web-study"},
      {"version", 1},
      {"natlab_version", build_info::version},
      {"protocol", needs.name},
      {"protocol_file", fs::path(o.protocol).filename().string()},
      {"target", o.target},
      {"save_url", o.target == "jatos" ? "" : session.online.save_url},
      {"completion_url", session.online.completion_url},
      {"video_codec", set.video.codec},
      {"video",
       {{"width", set.video.width},
        {"height", set.video.height},
        {"fps", set.video.fps},
        {"frames", needs.frames}}},
      {"session",
       {{"repetitions", session.repetitions},
        {"plays_per_trial", session.plays_per_trial},
        {"practice_trials", session.practice_trials},
        {"break_every", session.break_every},
        {"inter_trial_interval_ms", session.inter_trial_interval_ms},
        {"fixation_ms", session.fixation_ms},
        {"confirm_response", session.confirm_response},
        {"seed", session.seed},
        {"instructions", session.instructions},
        {"scale",
         {{"points", sc.points},
          {"low_label", sc.low_label},
          {"high_label", sc.high_label},
          {"question", sc.question}}}}},
      {"render", {{"background", needs.background}, {"figure", needs.figure}}},
      {"stimulus_set",
       {{"seed", header.value("seed", nlohmann::json())},
        {"counts", header.value("counts", nlohmann::json())}}},
      {"stimuli", stimuli},
  };
  return study;
}

}  // namespace

std::string web_assets_dir() { return paths::home() + "/experiment/web"; }

nlohmann::json web_study_config(const WebExportOptions& o) { return prepare_study(o).config; }

WebExportResult export_web_study(const WebExportOptions& o) {
  WebExportResult r;
  if (o.out.empty()) throw Error("--out: no folder given");
  const fs::path site = fs::path(o.out).lexically_normal();
  std::error_code ec;
  if (fs::exists(fs::symlink_status(site, ec)))
    throw Error("--out " + o.out +
                " exists; natlab export writes a new folder (remove it, or choose another --out)");
  const std::string jzip = o.target == "jatos" ? site.string() + ".jzip" : "";
  if (!jzip.empty() && fs::exists(fs::symlink_status(jzip, ec)))
    throw Error(jzip +
                " exists; natlab export writes a new JATOS archive beside --out (remove it, or "
                "choose another --out)");
  const fs::path assets = o.assets.empty() ? fs::path(web_assets_dir()) : fs::path(o.assets);
  for (const char* f : kSiteFiles)
    if (!fs::is_regular_file(assets / f, ec))
      throw Error("cannot find natlab's web files (" + (assets / f).string() +
                  "); set NATLAB_HOME to the natlab source folder");
  const fs::path vendor = assets / "vendor" / kJsPsychFolder;
  if (!fs::is_regular_file(vendor / "jspsych.js", ec))
    throw Error("cannot find the vendored jsPsych (" + (vendor / "jspsych.js").string() + ")");

  const Study study = prepare_study(o);
  const nlohmann::json& config = study.config;
  const std::string& protocol_text = study.protocol_text;
  const SessionProtocol& session = study.session;
  const StimulusManifest& manifest = study.set.manifest;

  // Everything into OUT.tmp-PID beside OUT, renamed at the end.
  const fs::path parent = site.has_parent_path() ? site.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw Error("cannot create " + parent.string() + ": " + ec.message());
  TempFolder tmp{fs::path(output::temp_path(site.string()))};
  fs::remove_all(tmp.path, ec);
  if (!fs::create_directory(tmp.path, ec))
    throw Error("cannot create " + tmp.path.string() + ": " + ec.message());

  std::string index =
      output::read_text_file((assets / "index.html").string(), (assets / "index.html").string());
  replace_all(index, "{{TITLE}}", html_escape(config["protocol"].get<std::string>()));
  replace_all(index, "{{JSPSYCH}}", kJsPsychFolder);
  replace_all(index, "{{BACKGROUND}}", config["render"]["background"].get<std::string>());
  replace_all(index, "{{JATOS_SCRIPT}}",
              o.target == "jatos" ? "<script src=\"jatos.js\"></script>\n" : "");
  write_file(tmp.path / "index.html", index);
  for (const char* f : kSiteFiles) copy_new(assets / f, tmp.path / f);
  fs::create_directory(tmp.path / kJsPsychFolder);
  for (const auto& e : fs::directory_iterator(vendor))
    if (e.is_regular_file()) copy_new(e.path(), tmp.path / kJsPsychFolder / e.path().filename());
  // The </ of a protocol string could end the script element; JSON allows <\/.
  std::string config_text = config.dump(1);
  replace_all(config_text, "</", "<\\/");
  write_file(tmp.path / "study-config.js",
             "// The session design of " + fs::path(o.protocol).filename().string() +
                 " and its stimulus set, written by natlab " + build_info::version +
                 " export web.\n"
                 "window.NATLAB_STUDY = " +
                 config_text + ";\n");
  write_file(tmp.path / "protocol.toml", protocol_text);
  fs::create_directory(tmp.path / "stimuli");
  for (const auto& s : manifest.stimuli)
    copy_new(manifest.video_path(s), tmp.path / "stimuli" / (s.id + ".mp4"));

  for (const auto& e : fs::recursive_directory_iterator(tmp.path))
    if (e.is_regular_file()) r.bytes += e.file_size();

  std::string jzip_tmp;
  if (!jzip.empty()) {
    const std::string dir_name = "natlab_" + config["protocol"].get<std::string>();
    std::string safe_dir;
    for (char c : dir_name)
      safe_dir += std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' ? c : '_';
    const std::string seed = protocol_text + manifest.text;
    nlohmann::json jas = {
        {"version", "3"},
        {"data",
         {{"uuid", uuid_of("study" + seed)},
          {"title", config["protocol"].get<std::string>() + " (natlab)"},
          {"description",
           "natlab export web --target jatos: " + fs::path(o.protocol).filename().string() + ", " +
               std::to_string(config["stimuli"].size()) + " stimuli"},
          {"groupStudy", false},
          {"linearStudy", false},
          {"allowPreview", false},
          {"dirName", safe_dir},
          {"comments",
           "Written by natlab " + std::string(build_info::version) + " (docs/online-study.md)."},
          {"jsonData", nullptr},
          {"endRedirectUrl", session.online.completion_url},
          {"studyEntryMsg", nullptr},
          {"componentList",
           {{{"uuid", uuid_of("component" + seed)},
             {"title", "naturalness ratings"},
             {"htmlFilePath", "index.html"},
             {"reloadable", false},
             {"active", true},
             {"comments", ""},
             {"jsonData", nullptr}}}},
          {"batchList",
           {{{"uuid", uuid_of("batch" + seed)},
             {"title", "Default"},
             {"active", true},
             {"maxActiveMembers", nullptr},
             {"maxTotalMembers", nullptr},
             {"maxTotalWorkers", nullptr},
             {"allowedWorkerTypes",
              {"Jatos", "PersonalSingle", "PersonalMultiple", "GeneralSingle", "GeneralMultiple"}},
             {"comments", nullptr},
             {"jsonData", nullptr}}}}}}};
    jzip_tmp = output::temp_path(jzip, true);
    fs::remove(jzip_tmp, ec);
    try {
      write_jzip(jzip_tmp, tmp.path, safe_dir, jas);
    } catch (...) {
      fs::remove(jzip_tmp, ec);
      throw;
    }
  }

  // The archive first, then the folder: a failure removes both.
  if (!jzip_tmp.empty()) {
    fs::rename(jzip_tmp, jzip, ec);
    if (ec) {
      fs::remove(jzip_tmp, ec);
      throw Error("cannot write " + jzip + ": " + ec.message());
    }
  }
  fs::rename(tmp.path, site, ec);
  if (ec) {
    std::error_code ignore;
    if (!jzip.empty()) fs::remove(jzip, ignore);
    throw Error("cannot write " + site.string() + ": " + ec.message());
  }
  tmp.keep = true;

  r.site = site.string();
  r.jzip = jzip;
  r.stimuli = static_cast<int>(config["stimuli"].size());
  r.trials = r.stimuli * session.repetitions;
  r.practice = session.practice_trials;
  const double play_s = static_cast<double>(config["video"]["frames"].get<int>()) /
                        config["video"]["fps"].get<double>();
  const double trial_s = (session.inter_trial_interval_ms + session.fixation_ms) / 1000.0 +
                         session.plays_per_trial * play_s + 2.0;
  r.minutes = (r.trials + r.practice) * trial_s / 60.0;
  if (session.present == "live")
    r.notes.push_back(
        "the protocol draws stimuli live in the lab (present = \"live\"); online, its rendered "
        "videos are shown");
  if (o.target == "static" && session.online.save_url.empty())
    r.notes.push_back(
        "the protocol names no [session.online] save_url: each participant is offered their data "
        "file for download at the end");
  if (o.target == "jatos" && !session.online.save_url.empty())
    r.notes.push_back(
        "--target jatos saves through jatos.js; [session.online] save_url is not used");
  return r;
}

}  // namespace natlab::experiment
