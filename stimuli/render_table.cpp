#include "stimuli/render_table.hpp"

#include <string>
#include <utility>

#include "core/error.hpp"

namespace natlab {

// Types are checked here; ranges are the renderer's, camera's and encoder's own validate().
void read_render_table(TomlSection& top, RenderProtocol& r) {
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

}  // namespace natlab
