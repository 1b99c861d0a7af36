#include "generator/protocol.hpp"

#include <filesystem>
#include <utility>

#include "core/error.hpp"

namespace natlab {

namespace {

// stimuli.foot_lock: true/false, or a table with `enabled` (default true) and the options.
void read_foot_lock(TomlSection& sec, StimulusProtocol& s) {
  switch (sec.kind("foot_lock")) {
    case TomlSection::Kind::absent: return;
    case TomlSection::Kind::boolean: sec.boolean("foot_lock", s.foot_lock); return;
    case TomlSection::Kind::other:
      throw sec.error("foot_lock", "expected true, false or a table [stimuli.foot_lock]");
    case TomlSection::Kind::table: break;
  }
  TomlSection fs = *sec.table("foot_lock");
  FootLockOptions& o = s.foot_lock_options;
  s.foot_lock = true;
  fs.boolean("enabled", s.foot_lock);
  fs.number("contact_height", o.contact_height);
  fs.number("contact_speed", o.contact_speed);
  fs.integer("speed_smoothing", o.speed_smoothing);
  fs.integer("min_gap_frames", o.min_gap_frames);
  fs.integer("min_contact_frames", o.min_contact_frames);
  fs.integer("blend_frames", o.blend_frames);
  fs.boolean("root_correction", o.root_correction);
  fs.number("root_smoothing", o.root_smoothing);
  fs.validate([&] { o.validate(); });
  fs.finish();
}

void read_stimuli(TomlSection& top, StimulusProtocol& s) {
  auto sec = top.table("stimuli");
  if (!sec) return;
  sec->string("dataset", s.dataset);
  sec->string("model", s.model);
  sec->integer("frames", s.frames, 8, 100000);
  sec->integer("fps", s.fps, 60, 60);
  sec->seed("seed", s.seed);
  if (auto gs = sec->table("gen")) {
    gs->integer("count", s.gen, 0, 10000);
    gs->choice("sampling", s.gen_sampling, {"prior", "aggregate"});
    gs->finish();
  }
  if (auto os = sec->table("orig")) {
    os->integer("count", s.orig, 0, 10000);
    os->strings("classes", s.orig_classes);
    os->finish();
  }
  if (auto bs = sec->table("bln")) {
    bs->integer("count", s.bln, 0, 10000);
    bs->number("weight", s.bln_weight, 0.0, 1.0);
    bs->finish();
  }
  read_foot_lock(*sec, s);
  sec->finish();
}

// Types are checked here; ranges are the renderer's, camera's and encoder's own validate().
void read_render(TomlSection& top, RenderProtocol& r) {
  auto sec = top.table("render");
  if (!sec) return;
  RenderStyle& s = r.style;
  sec->integer("width", s.width);
  sec->integer("height", s.height);
  sec->integer("samples", s.samples);
  for (auto [key, colour] : {std::pair{"background", &s.background},
                             {"figure", &s.figure},
                             {"floor_colour", &s.floor_colour},
                             {"shadow_colour", &s.shadow_colour}}) {
    std::string text;
    if (!sec->string(key, text)) continue;
    try {
      *colour = parse_colour(text);
    } catch (const Error& e) {
      throw sec->error(key, e.what());
    }
  }
  sec->number("bone_width", s.bone_width_px);
  sec->boolean("head_marker", s.head_marker);
  sec->number("head_diameter", s.head_diameter_px);
  sec->boolean("floor_line", s.floor_line);
  sec->number("floor_width", s.floor_width_px);
  sec->boolean("shadow", s.shadow);
  sec->integer("crf", r.video.crf);
  sec->string("preset", r.video.preset);
  sec->validate([&] {
    s.validate();
    r.video.validate();
  });
  if (auto cs = sec->table("camera")) {
    CameraOptions& cam = r.camera;
    cs->number("azimuth", cam.azimuth_deg);
    cs->number("elevation", cam.elevation_deg);
    std::string projection =
        cam.projection == Projection::perspective ? "perspective" : "orthographic";
    cs->choice("projection", projection, {"perspective", "orthographic"});
    cam.projection =
        projection == "perspective" ? Projection::perspective : Projection::orthographic;
    cs->number("distance", cam.distance);
    cs->number("fov", cam.fov_deg);
    cs->number("ortho_height", cam.ortho_height);
    cs->number("target_height", cam.target_height);
    std::string follow = cam.follow == CameraFollow::root ? "root" : "fixed";
    cs->choice("follow", follow, {"root", "fixed"});
    cam.follow = follow == "root" ? CameraFollow::root : CameraFollow::fixed;
    cs->validate([&] { cam.validate(); });
    cs->finish();
  }
  sec->finish();
}

}  // namespace

std::string Protocol::where(const std::string& key) const {
  auto it = lines.find(key);
  return it == lines.end() ? std::string()
                           : path + ":" + std::to_string(it->second) + ": " + key + ": ";
}

std::string Protocol::resolve(const std::string& relative) const {
  if (relative.empty() || std::filesystem::path(relative).is_absolute() || path.empty())
    return relative;
  return (std::filesystem::path(path).parent_path() / relative).lexically_normal().string();
}

Protocol parse_protocol(const TomlFile& file) {
  Protocol p;
  p.path = file.file();
  TomlSection top = file.root();
  int version = kProtocolVersion;
  top.integer("version", version, kProtocolVersion, kProtocolVersion);
  top.string("name", p.name);
  read_stimuli(top, p.stimuli);
  read_render(top, p.render);
  top.skip("session");  // the study app's part of the protocol (experiment/session_protocol)
  top.finish();
  p.render.video.fps = p.stimuli.fps;
  p.lines = file.lines();
  return p;
}

Protocol parse_protocol(const std::string& text, const std::string& path) {
  return parse_protocol(TomlFile(text, path));
}

Protocol load_protocol(const std::string& path) {
  return parse_protocol(TomlFile::read(path, "protocol"));
}

}  // namespace natlab
