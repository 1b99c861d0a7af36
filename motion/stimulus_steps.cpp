#include "motion/stimulus_steps.hpp"

#include <algorithm>

#include "core/error.hpp"
#include "motion/reference_skeleton.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

bool ConformOptions::applies_to(const std::string& category) const {
  return enabled && std::find(categories.begin(), categories.end(), category) != categories.end();
}

nlohmann::json ConformOptions::to_json() const {
  return {{"enabled", enabled},
          {"method", conform_method_name(method)},
          {"categories", categories},
          {"reference", standard_reference().name}};
}

nlohmann::json FloorOptions::to_json() const {
  return {{"enabled", enabled}, {"height_m", height}};
}

StimulusSteps StimulusSteps::thesis() {
  StimulusSteps s;
  s.conform.enabled = false;
  s.floor.enabled = false;
  return s;
}

nlohmann::json StimulusSteps::to_json() const {
  nlohmann::json lock = {{"enabled", foot_lock}};
  if (foot_lock) lock["options"] = foot_lock_options.to_json();
  return {{"conform", conform.to_json()}, {"foot_lock", lock}, {"floor", floor.to_json()}};
}

namespace {

// The options a manifest records for the foot lock (FootLockOptions::to_json's keys).
FootLockOptions foot_lock_from_json(const nlohmann::json& j) {
  FootLockOptions o;
  o.contact_height = j.value("contact_height", o.contact_height);
  o.contact_speed = j.value("contact_speed", o.contact_speed);
  o.speed_smoothing = j.value("speed_smoothing", o.speed_smoothing);
  o.min_gap_frames = j.value("min_gap_frames", o.min_gap_frames);
  o.min_contact_frames = j.value("min_contact_frames", o.min_contact_frames);
  o.blend_frames = j.value("blend_frames", o.blend_frames);
  o.root_correction = j.value("root_correction", o.root_correction);
  o.root_smoothing = j.value("root_smoothing", o.root_smoothing);
  return o;
}

}  // namespace

StimulusSteps StimulusSteps::from_manifest(const nlohmann::json& header) {
  StimulusSteps s = thesis();
  try {
    const nlohmann::json& lock = header.contains("steps")
                                     ? header.at("steps").at("foot_lock")
                                     : header.value("foot_lock", nlohmann::json::object());
    s.foot_lock = lock.value("enabled", false);
    if (s.foot_lock) s.foot_lock_options = foot_lock_from_json(lock.at("options"));
    if (!header.contains("steps")) return s;
    const nlohmann::json& conform = header.at("steps").at("conform");
    s.conform.enabled = conform.at("enabled").get<bool>();
    s.conform.method = parse_conform_method(conform.at("method").get<std::string>());
    s.conform.categories = conform.at("categories").get<std::vector<std::string>>();
    const nlohmann::json& floor = header.at("steps").at("floor");
    s.floor.enabled = floor.at("enabled").get<bool>();
    s.floor.height = floor.at("height_m").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("manifest: steps: ") + e.what());
  }
  return s;
}

double lowest_foot_height(const Motion& m) {
  double lo = 1e30;
  for (int f = 0; f < m.frames; ++f)
    for (int j : {joint::LeftFoot, joint::LeftToeBase, joint::RightFoot, joint::RightToeBase})
      lo = std::min(lo, static_cast<double>(m.at(f, j)[1]));
  return m.frames ? lo : 0.0;
}

PreparedMotion prepare_stimulus_motion(const Motion& decoded, const StimulusSteps& steps,
                                       const std::string& category) {
  PreparedMotion p{decoded, nlohmann::json::object()};
  if (steps.conform.applies_to(category)) {
    BoneConformReport rep;
    p.motion = conform_bone_lengths(p.motion, standard_reference(), steps.conform.method, &rep);
    p.report["conform"] = rep.to_json();
  }
  if (steps.foot_lock) {
    FootLockResult locked = lock_feet(p.motion, steps.foot_lock_options);
    p.motion = std::move(locked.motion);
    p.report["foot_lock"] = locked.report.to_json();
  }
  if (steps.floor.enabled && p.motion.frames > 0) {
    const double shift = steps.floor.height - lowest_foot_height(p.motion);
    for (std::size_t i = 1; i < p.motion.xyz.size(); i += 3)
      p.motion.xyz[i] = static_cast<float>(p.motion.xyz[i] + shift);
    p.report["floor"] = {{"shift_m", shift}};
  }
  return p;
}

}  // namespace natlab
