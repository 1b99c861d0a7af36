#include "motion/reference_skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "core/median.hpp"

namespace natlab {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

constexpr std::array<int, 4> kFootJoints{joint::LeftFoot, joint::LeftToeBase, joint::RightFoot,
                                         joint::RightToeBase};

std::vector<double> lowest_foot_heights(const Motion& m) {
  std::vector<double> h(static_cast<std::size_t>(m.frames));
  for (int f = 0; f < m.frames; ++f) {
    double low = 1e30;
    for (int j : kFootJoints) low = std::min(low, static_cast<double>(m.at(f, j)[1]));
    h[static_cast<std::size_t>(f)] = low;
  }
  return h;
}

}  // namespace

double ReferenceSkeleton::leg_length() const {
  return 0.5 * (bone_length[joint::LeftLeg] + bone_length[joint::LeftFoot] +
                bone_length[joint::RightLeg] + bone_length[joint::RightFoot]);
}

nlohmann::json ReferenceSkeleton::to_json() const {
  return {{"name", name},
          {"bone_lengths", std::vector<double>(bone_length.begin(), bone_length.end())},
          {"floor_height", floor_height}};
}

ReferenceSkeleton ReferenceSkeleton::from_json(const nlohmann::json& j) {
  ReferenceSkeleton r;
  try {
    r.name = j.at("name").get<std::string>();
    auto lengths = j.at("bone_lengths").get<std::vector<double>>();
    if (lengths.size() != r.bone_length.size())
      throw Error("reference skeleton: " + std::to_string(lengths.size()) +
                  " bone lengths, expected " + std::to_string(r.bone_length.size()));
    std::copy(lengths.begin(), lengths.end(), r.bone_length.begin());
    r.floor_height = j.at("floor_height").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("reference skeleton: ") + e.what());
  }
  for (int k = 1; k < joint::count; ++k)
    if (!(r.bone_length[static_cast<std::size_t>(k)] > 0) ||
        !std::isfinite(r.bone_length[static_cast<std::size_t>(k)]))
      throw Error("reference skeleton: bone length of " +
                  standard_skeleton().names[static_cast<std::size_t>(k)] +
                  " must be a positive number");
  return r;
}

const ReferenceSkeleton& standard_reference() {
  // Medians over the 524 takes of ../shared/data/bandai-namco (dataset 1 and 2), metres.
  static const ReferenceSkeleton ref{
      "bandai-namco-rig",
      {0.0,    0.0683, 0.3907, 0.4097, 0.1175, 0.0683, 0.3907, 0.4097, 0.1175, 0.1574, 0.0899,
       0.1638, 0.0646, 0.1392, 0.0535, 0.2432, 0.2227, 0.1392, 0.0535, 0.2432, 0.2227},
      0.0425};
  return ref;
}

ReferenceSkeleton measure_reference(const Motion& m) {
  if (m.joints != joint::count)
    throw Error("reference skeleton: the motion is not on the 21-joint standard skeleton");
  ReferenceSkeleton r;
  r.name = "measured";
  const auto& parents = standard_skeleton().parents;
  for (int j = 1; j < joint::count; ++j) {
    std::vector<double> l(static_cast<std::size_t>(m.frames));
    for (int f = 0; f < m.frames; ++f)
      l[static_cast<std::size_t>(f)] =
          (m.position(f, j) - m.position(f, parents[static_cast<std::size_t>(j)])).norm();
    r.bone_length[static_cast<std::size_t>(j)] = median(std::move(l));
  }
  r.floor_height = percentile(lowest_foot_heights(m), 0.05);
  return r;
}

Motion conform_to_reference(const Motion& m, const ReferenceSkeleton& ref, ConformReport* report) {
  if (m.joints != joint::count)
    throw Error("conform: the motion is not on the 21-joint standard skeleton");
  ConformReport rep;
  if (m.frames == 0) {
    if (report) *report = rep;
    return m;
  }
  const ReferenceSkeleton own = measure_reference(m);
  rep.root_scale = own.leg_length() > 1e-6 ? ref.leg_length() / own.leg_length() : 1.0;
  const auto& parents = standard_skeleton().parents;
  Motion out(m.fps, m.frames, m.joints);
  for (int f = 0; f < m.frames; ++f) {
    out.set(f, joint::Hips, m.position(f, joint::Hips) * rep.root_scale);
    for (int j = 1; j < joint::count; ++j) {  // parents come before children
      int p = parents[static_cast<std::size_t>(j)];
      Vec3 bone = m.position(f, j) - m.position(f, p);
      double len = bone.norm();
      Vec3 dir = len > 1e-9 ? bone * (1.0 / len) : Vec3{0, 1, 0};
      double target = ref.bone_length[static_cast<std::size_t>(j)];
      rep.max_bone_change = std::max(rep.max_bone_change, std::abs(target - len));
      out.set(f, j, out.position(f, p) + dir * target);
    }
  }
  rep.floor_shift = ref.floor_height - percentile(lowest_foot_heights(out), 0.05);
  for (int f = 0; f < out.frames; ++f)
    for (int j = 0; j < out.joints; ++j) out.at(f, j)[1] += static_cast<float>(rep.floor_shift);
  if (report) *report = rep;
  return out;
}

}  // namespace natlab
