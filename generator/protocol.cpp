#include "generator/protocol.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"

namespace natlab {

namespace {

long line_of(const toml::node& n) { return static_cast<long>(n.source().begin.line); }

// Reads one table: typed values with range checks; finish() rejects keys nobody asked for.
class Section {
 public:
  Section(const toml::table& t, std::string file, std::string prefix, std::map<std::string, long>* lines)
      : t_(t), file_(std::move(file)), prefix_(std::move(prefix)), lines_(lines) {}

  Error error(const toml::node& n, const std::string& key, const std::string& msg) const {
    return error_at(file_, line_of(n), full(key) + ": " + msg);
  }

  const toml::node* find(const std::string& key) {
    used_.insert(key);
    const toml::node* n = t_.get(key);
    if (n && lines_) (*lines_)[full(key)] = line_of(*n);
    return n;
  }

  void integer(const std::string& key, int& out, long lo, long hi) {
    const toml::node* n = find(key);
    if (!n) return;
    auto v = n->value_exact<std::int64_t>();
    if (!n->is_integer() || !v) throw error(*n, key, "expected an integer");
    if (*v < lo || *v > hi) throw error(*n, key, "must be " + std::to_string(lo) + ".." + std::to_string(hi) + ", not " + std::to_string(*v));
    out = static_cast<int>(*v);
  }

  void seed(const std::string& key, std::uint64_t& out) {
    const toml::node* n = find(key);
    if (!n) return;
    if (!n->is_integer()) throw error(*n, key, "expected an integer");
    auto v = *n->value_exact<std::int64_t>();
    if (v < 0) throw error(*n, key, "must not be negative");
    out = static_cast<std::uint64_t>(v);
  }

  void number(const std::string& key, double& out, double lo, double hi, bool open_lo = false) {
    const toml::node* n = find(key);
    if (!n) return;
    if (!n->is_number()) throw error(*n, key, "expected a number");
    double v = n->is_integer() ? static_cast<double>(*n->value_exact<std::int64_t>()) : *n->value_exact<double>();
    if (!std::isfinite(v)) throw error(*n, key, "must be a finite number, not " + std::string(std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf"));
    if ((open_lo ? v <= lo : v < lo) || v > hi) {
      std::ostringstream os;
      os << "must be in " << (open_lo ? "(" : "[") << lo << ", " << hi << "], not " << v;
      throw error(*n, key, os.str());
    }
    out = v;
  }

  void boolean(const std::string& key, bool& out) {
    const toml::node* n = find(key);
    if (!n) return;
    if (!n->is_boolean()) throw error(*n, key, "expected true or false");
    out = *n->value_exact<bool>();
  }

  void string(const std::string& key, std::string& out) {
    const toml::node* n = find(key);
    if (!n) return;
    if (!n->is_string()) throw error(*n, key, "expected a string");
    out = *n->value_exact<std::string>();
  }

  void choice(const std::string& key, std::string& out, const std::vector<std::string>& allowed) {
    const toml::node* n = find(key);
    if (!n) return;
    string(key, out);
    for (const auto& a : allowed)
      if (a == out) return;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw error(*n, key, "must be one of " + list + ", not '" + out + "'");
  }

  void colour(const std::string& key, Rgb& out) {
    const toml::node* n = find(key);
    if (!n) return;
    std::string s;
    string(key, s);
    try {
      out = parse_colour(s);
    } catch (const Error& e) {
      throw error(*n, key, e.what());
    }
  }

  void strings(const std::string& key, std::vector<std::string>& out) {
    const toml::node* n = find(key);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a) throw error(*n, key, "expected an array of strings");
    out.clear();
    for (const auto& e : *a) {
      if (!e.is_string()) throw error(e, key, "expected an array of strings");
      out.push_back(*e.value_exact<std::string>());
    }
  }

  // A sub-table, or nullptr when absent. Throws when the key holds something else.
  const toml::table* table(const std::string& key) {
    const toml::node* n = find(key);
    if (!n) return nullptr;
    if (!n->is_table()) throw error(*n, key, "expected a table [" + full(key) + "]");
    return n->as_table();
  }

  void skip(const std::string& key) { used_.insert(key); }

  void finish() const {
    for (const auto& [k, v] : t_) {
      std::string key(k.str());
      if (!used_.count(key)) throw error_at(file_, line_of(v), full(key) + ": unknown key");
    }
  }

  std::string full(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const std::string& file() const { return file_; }
  std::map<std::string, long>* lines() const { return lines_; }

 private:
  const toml::table& t_;
  std::string file_, prefix_;
  std::map<std::string, long>* lines_;
  std::set<std::string> used_;
};

// stimuli.foot_lock: true/false, or a table with `enabled` (default true) and the options.
void read_foot_lock(Section& sec, StimulusProtocol& s) {
  const toml::node* n = sec.find("foot_lock");
  if (!n) return;
  if (n->is_boolean()) {
    s.foot_lock = *n->value_exact<bool>();
    return;
  }
  if (!n->is_table()) throw sec.error(*n, "foot_lock", "expected true, false or a table [stimuli.foot_lock]");
  Section fs(*n->as_table(), sec.file(), sec.full("foot_lock"), sec.lines());
  FootLockOptions& o = s.foot_lock_options;
  s.foot_lock = true;
  fs.boolean("enabled", s.foot_lock);
  fs.number("contact_height", o.contact_height, 0.0, 1.0);
  fs.number("contact_speed", o.contact_speed, 0.0, 100.0, true);
  fs.integer("speed_smoothing", o.speed_smoothing, 1, 61);
  fs.integer("min_gap_frames", o.min_gap_frames, 0, 1000);
  fs.integer("min_contact_frames", o.min_contact_frames, 1, 1000);
  fs.integer("blend_frames", o.blend_frames, 0, 1000);
  fs.boolean("root_correction", o.root_correction);
  fs.number("root_smoothing", o.root_smoothing, 0.0, 60.0);
  fs.finish();
}

void read_stimuli(Section& top, StimulusProtocol& s) {
  const toml::table* t = top.table("stimuli");
  if (!t) return;
  Section sec(*t, top.file(), "stimuli", top.lines());
  sec.string("dataset", s.dataset);
  sec.string("model", s.model);
  sec.integer("frames", s.frames, 8, 100000);
  sec.integer("fps", s.fps, 60, 60);
  sec.seed("seed", s.seed);
  if (const toml::table* g = sec.table("gen")) {
    Section gs(*g, top.file(), "stimuli.gen", top.lines());
    gs.integer("count", s.gen, 0, 10000);
    gs.choice("sampling", s.gen_sampling, {"prior", "aggregate"});
    gs.finish();
  }
  if (const toml::table* o = sec.table("orig")) {
    Section os(*o, top.file(), "stimuli.orig", top.lines());
    os.integer("count", s.orig, 0, 10000);
    os.strings("classes", s.orig_classes);
    os.finish();
  }
  if (const toml::table* b = sec.table("bln")) {
    Section bs(*b, top.file(), "stimuli.bln", top.lines());
    bs.integer("count", s.bln, 0, 10000);
    bs.number("weight", s.bln_weight, 0.0, 1.0);
    bs.finish();
  }
  read_foot_lock(sec, s);
  sec.finish();
}

void read_render(Section& top, RenderProtocol& r) {
  const toml::table* t = top.table("render");
  if (!t) return;
  Section sec(*t, top.file(), "render", top.lines());
  RenderStyle& s = r.style;
  sec.integer("width", s.width, 16, 8192);
  sec.integer("height", s.height, 16, 8192);
  for (const char* k : {"width", "height"})
    if (const toml::node* n = t->get(k); n && (k[0] == 'w' ? s.width : s.height) % 2)
      throw sec.error(*n, k, "must be even (yuv420p video)");
  sec.integer("samples", s.samples, 0, 16);
  sec.colour("background", s.background);
  sec.colour("figure", s.figure);
  sec.number("bone_width", s.bone_width_px, 0.0, 200.0, true);
  sec.boolean("head_marker", s.head_marker);
  sec.number("head_diameter", s.head_diameter_px, 0.0, 400.0);
  sec.boolean("floor_line", s.floor_line);
  sec.colour("floor_colour", s.floor_colour);
  sec.number("floor_width", s.floor_width_px, 0.0, 200.0, true);
  sec.boolean("shadow", s.shadow);
  sec.colour("shadow_colour", s.shadow_colour);
  sec.integer("crf", r.video.crf, 0, 51);
  sec.choice("preset", r.video.preset,
             {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"});
  if (const toml::table* c = sec.table("camera")) {
    Section cs(*c, top.file(), "render.camera", top.lines());
    CameraOptions& cam = r.camera;
    cs.number("azimuth", cam.azimuth_deg, -360.0, 360.0);
    cs.number("elevation", cam.elevation_deg, -89.0, 89.0);
    std::string projection = cam.projection == Projection::perspective ? "perspective" : "orthographic";
    cs.choice("projection", projection, {"perspective", "orthographic"});
    cam.projection = projection == "perspective" ? Projection::perspective : Projection::orthographic;
    cs.number("distance", cam.distance, 0.5, 100.0);
    cs.number("fov", cam.fov_deg, 1.0, 150.0);
    cs.number("ortho_height", cam.ortho_height, 0.0, 100.0, true);
    cs.number("target_height", cam.target_height, -10.0, 10.0);
    std::string follow = cam.follow == CameraFollow::root ? "root" : "fixed";
    cs.choice("follow", follow, {"root", "fixed"});
    cam.follow = follow == "root" ? CameraFollow::root : CameraFollow::fixed;
    cs.finish();
  }
  sec.finish();
}

}  // namespace

std::string Protocol::where(const std::string& key) const {
  auto it = lines.find(key);
  return it == lines.end() ? std::string() : path + ":" + std::to_string(it->second) + ": " + key + ": ";
}

std::string Protocol::resolve(const std::string& relative) const {
  if (relative.empty() || std::filesystem::path(relative).is_absolute() || path.empty()) return relative;
  return (std::filesystem::path(path).parent_path() / relative).lexically_normal().string();
}

Protocol parse_protocol(const std::string& text, const std::string& path) {
  toml::table doc;
  try {
    doc = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw error_at(path, static_cast<long>(e.source().begin.line), std::string(e.description()));
  }
  Protocol p;
  p.path = path;
  Section top(doc, path, "", &p.lines);
  int version = kProtocolVersion;
  top.integer("version", version, kProtocolVersion, kProtocolVersion);
  top.string("name", p.name);
  read_stimuli(top, p.stimuli);
  read_render(top, p.render);
  top.skip("session");  // the study app's part of the protocol, validated there
  top.finish();
  p.render.video.fps = p.stimuli.fps;
  return p;
}

Protocol load_protocol(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status)) throw Error("cannot open protocol " + path + ": it is a folder, not a file");
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw Error("cannot open protocol " + path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open protocol " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_protocol(ss.str(), path);
}

}  // namespace natlab
