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

// stimuli.conform: a table with `enabled`, `method` (ik, rescale) and `categories`.
void read_conform(TomlSection& sec, StimulusProtocol& s) {
  auto cs = sec.table("conform");
  if (!cs) return;
  ConformOptions& c = s.conform;
  cs->boolean("enabled", c.enabled);
  std::string method = conform_method_name(c.method);
  cs->choice("method", method, {"ik", "rescale"});
  c.method = parse_conform_method(method);
  cs->strings("categories", c.categories);
  for (const auto& category : c.categories)
    if (category != "Gen" && category != "Orig" && category != "Bln")
      throw cs->error("categories",
                      "'" + category + "' is not a category (expected Gen, Orig, Bln)");
  cs->finish();
}

// stimuli.floor: a table with `enabled` and `height` (metres).
void read_floor(TomlSection& sec, StimulusProtocol& s) {
  auto fs = sec.table("floor");
  if (!fs) return;
  fs->boolean("enabled", s.floor.enabled);
  fs->number("height", s.floor.height, -1.0, 1.0);
  fs->finish();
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
    gs->choice("sampling", s.gen_sampling, {"prior", "aggregate", "mixture"});
    gs->strings("classes", s.gen_classes);
    gs->choice("match", s.gen_match, {"none", "orig"});
    for (const char* key : {"classes", "match"})
      if (s.gen_sampling != "mixture" &&
          (std::string(key) == "classes" ? !s.gen_classes.empty() : s.gen_match != "none"))
        throw gs->error(key, "needs sampling = \"mixture\" (the model's mixture prior), not \"" +
                                 s.gen_sampling + "\"");
    if (!s.gen_classes.empty() && s.gen_match != "none")
      throw gs->error("match", "give classes or match = \"orig\", not both");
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
  read_conform(*sec, s);
  read_floor(*sec, s);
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
  read_render_table(top, p.render);  // the renderer's table (stimuli/render_table.hpp)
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
