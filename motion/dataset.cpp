#include "motion/dataset.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>

#include "core/error.hpp"
#include "core/npz.hpp"
#include "motion/clip_codes.hpp"

namespace natlab {
namespace {

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

const npy::Array& member(const npz::Archive& a, const std::string& name, const std::string& path,
                         int version) {
  auto it = a.arrays.find(name);
  if (it == a.arrays.end())
    throw Error(path + ": dataset " + (version > 1 ? "(format version 2) " : "") +
                "lacks member '" + name + ".npy'");
  return it->second;
}

void expect_shape(const npy::Array& a, std::vector<std::int64_t> shape, const std::string& path,
                  const std::string& name) {
  if (a.shape != shape) {
    auto join = [](const std::vector<std::int64_t>& v) {
      std::string out;
      for (auto s : v) {
        if (!out.empty()) out += ',';
        out += std::to_string(s);
      }
      return out;
    };
    std::string got = join(a.shape), want = join(shape);
    throw Error(path + ": member '" + name + "' has shape (" + got + "), expected (" + want + ")");
  }
}

}  // namespace

RootState Dataset::origin(int i) const {
  const float* o = &origins[static_cast<std::size_t>(i) * 3];
  return {o[0], o[1], o[2]};
}

std::vector<int> Dataset::indices(bool test) const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i)
    if ((is_test[static_cast<std::size_t>(i)] != 0) == test) out.push_back(i);
  return out;
}

std::string Dataset::fingerprint() const {
  std::uint64_t h = 1469598103934665603ULL;
  h = fnv1a(clips.data(), clips.size() * sizeof(float), h);
  h = fnv1a(labels.data(), labels.size() * sizeof(std::int32_t), h);
  h = fnv1a(is_test.data(), is_test.size(), h);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void compute_normalisation(Dataset& ds) {
  std::vector<double> sum(static_cast<std::size_t>(ds.dims), 0.0),
      sq(static_cast<std::size_t>(ds.dims), 0.0);
  long count = 0;
  for (int i : ds.indices(false)) {
    const float* c = ds.clip(i);
    for (int t = 0; t < ds.window; ++t, ++count)
      for (int d = 0; d < ds.dims; ++d) {
        double v = c[t * ds.dims + d];
        sum[static_cast<std::size_t>(d)] += v;
        sq[static_cast<std::size_t>(d)] += v * v;
      }
  }
  ds.mean.assign(static_cast<std::size_t>(ds.dims), 0.0f);
  ds.std.assign(static_cast<std::size_t>(ds.dims), 1.0f);
  if (count == 0) return;
  for (std::size_t d = 0; d < sum.size(); ++d) {
    double m = sum[d] / static_cast<double>(count);
    double var = std::max(0.0, sq[d] / static_cast<double>(count) - m * m);
    ds.mean[d] = static_cast<float>(m);
    ds.std[d] = var > 1e-12 ? static_cast<float>(std::sqrt(var)) : 0.0f;  // 0: constant channel
  }
}

std::vector<float> mirrored_clip(const float* clip, int window) {
  using namespace joint;
  static const int partner[count] = {
      Hips,     RightUpLeg,   RightLeg,  RightFoot,    RightToeBase, LeftUpLeg,   LeftLeg,
      LeftFoot, LeftToeBase,  Spine,     Spine1,       Neck1,        Head,        RightShoulder,
      RightArm, RightForeArm, RightHand, LeftShoulder, LeftArm,      LeftForeArm, LeftHand};
  constexpr int D = kRepresentationDims;
  std::vector<float> out(static_cast<std::size_t>(window) * D);
  for (int t = 0; t < window; ++t) {
    const float* in = clip + static_cast<std::size_t>(t) * D;
    float* o = out.data() + static_cast<std::size_t>(t) * D;
    for (int j = 0; j < count; ++j) {
      const float* p = in + 3 * partner[j];
      o[3 * j] = -p[0];
      o[3 * j + 1] = p[1];
      o[3 * j + 2] = p[2];
    }
    o[63] = -in[63];
    o[64] = in[64];
    o[65] = -in[65];
  }
  return out;
}

std::vector<float> time_reversed_clip(const float* clip, int window, const RootState& origin,
                                      double fps) {
  Motion m = decode_motion(clip, window, fps, origin);
  Motion reversed(m.fps, m.frames, m.joints);
  for (int f = 0; f < m.frames; ++f)
    for (int j = 0; j < m.joints; ++j) reversed.set(f, j, m.position(m.frames - 1 - f, j));
  return encode_motion(reversed).frames;
}

int save_dataset(const std::string& path, const Dataset& ds, bool compress, int version) {
  if (version < 0 || version > kDatasetVersion)
    throw Error("cannot write " + path + ": there is no dataset format version " +
                std::to_string(version) + " (1: float32 clips, 2: integer codes)");
  const auto n = static_cast<std::int64_t>(ds.size());
  // Version 2 only where it is lossless: every clip value on the --quantize grid.
  const bool quantized =
      ds.build.is_object() && ds.build.value("quantized", nlohmann::json(false)) == true;
  std::optional<ClipCodes> codes;
  std::string off_grid;
  if (version == 2 || (version == 0 && quantized))
    codes = encode_clip_codes(ds.clips, ds.size(), ds.window, ds.dims, &off_grid);
  if (version == 2 && !codes)
    throw Error("cannot write " + path + " as dataset format version 2: its clips are not on the " +
                "--quantize grid (" + off_grid + " (clip, frame, channel)); build it with " +
                "--quantize, or write version 1");
  npz::Archive a;
  if (codes) {
    a.arrays[kPositionCodesMember] = std::move(codes->positions);
    a.arrays[kVelocityCodesMember] = std::move(codes->velocities);
    a.arrays[kNegativeZerosMember] = std::move(codes->negative_zeros);
  } else {
    a.arrays["clips"] = npy::make_f32({n, ds.window, ds.dims}, ds.clips);
  }
  a.arrays["labels"] = npy::make_i32({n}, ds.labels);
  a.arrays["split"] = npy::make(npy::DType::u8, {n}, ds.is_test.data());
  a.arrays["origins"] = npy::make_f32({n, 3}, ds.origins);
  a.arrays["mean"] = npy::make_f32({ds.dims}, ds.mean);
  a.arrays["std"] = npy::make_f32({ds.dims}, ds.std);

  nlohmann::json meta;
  meta["format"] = kDatasetFormat;
  meta["version"] = codes ? 2 : 1;
  if (codes)
    meta["clip_codes"] = {{"position_step", codes->position_step},
                          {"velocity_step", codes->velocity_step}};
  meta["fps"] = ds.fps;
  meta["window"] = ds.window;
  meta["dims"] = ds.dims;
  meta["representation"] = "joint-positions-v1";
  meta["skeleton"] = {{"names", ds.skeleton.names}, {"parents", ds.skeleton.parents}};
  meta["label_names"] = ds.label_names;
  meta["sources"] = ds.sources;
  nlohmann::json prov = nlohmann::json::array();
  for (const auto& p : ds.provenance) prov.push_back({p.source, p.start, p.end, p.padded ? 1 : 0});
  meta["clips"] = {{"columns", {"source", "start", "end", "padded"}}, {"rows", prov}};
  meta["fingerprint"] = ds.fingerprint();
  meta["build"] = ds.build;
  a.text_members["meta.json"] = meta.dump(1);
  npz::save(path, a, compress);
  return codes ? 2 : 1;
}

Dataset load_dataset(const std::string& path) {
  npz::Archive a = npz::load(path);
  auto meta_it = a.text_members.find("meta.json");
  if (meta_it == a.text_members.end())
    throw Error(path + ": not a natlab dataset (no meta.json member)");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(meta_it->second);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": meta.json: " + e.what());
  }
  if (!meta.is_object())
    throw Error(path + ": meta.json: expected an object, found " + std::string(meta.type_name()));
  if (!meta.contains("format") || meta["format"] != kDatasetFormat)
    throw Error(path + ": not a natlab dataset (format is not 'natlab-dataset')");
  const auto version_node = meta.value("version", nlohmann::json());
  if (!version_node.is_number_integer() || version_node.get<long long>() < 1 ||
      version_node.get<long long>() > kDatasetVersion)
    throw Error(path + ": dataset format version " + version_node.dump() +
                " is not supported (this natlab reads versions 1 and 2)");
  Dataset ds;
  ds.file_version = version_node.get<int>();
  ClipCodes codes;  // version 2: the steps from meta.json, the members below
  std::string key;  // the key being read, for messages
  try {
    key = "fps", ds.fps = meta.at("fps").get<double>();
    key = "window", ds.window = meta.at("window").get<int>();
    key = "dims", ds.dims = meta.at("dims").get<int>();
    key = "skeleton.names",
    ds.skeleton.names = meta.at("skeleton").at("names").get<std::vector<std::string>>();
    key = "skeleton.parents",
    ds.skeleton.parents = meta.at("skeleton").at("parents").get<std::vector<int>>();
    key = "label_names", ds.label_names = meta.at("label_names").get<std::vector<std::string>>();
    key = "sources", ds.sources = meta.at("sources").get<std::vector<std::string>>();
    key = "clips.rows";
    const auto& rows = meta.at("clips").at("rows");
    if (!rows.is_array()) throw Error(path + ": meta.json: clips.rows must be an array");
    for (const auto& row : rows)
      ds.provenance.push_back({row.at(0).get<int>(), row.at(1).get<int>(), row.at(2).get<int>(),
                               row.at(3).get<int>() != 0});
    key = "build", ds.build = meta.value("build", nlohmann::json::object());
    if (ds.file_version == 2) {
      key = "clip_codes.position_step",
      codes.position_step = meta.at("clip_codes").at("position_step").get<double>();
      key = "clip_codes.velocity_step",
      codes.velocity_step = meta.at("clip_codes").at("velocity_step").get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": meta.json: " + key + ": " + e.what());
  }
  if (!std::isfinite(ds.fps) || ds.fps <= 0 || ds.fps > 10000)
    throw Error(path + ": meta.json: fps must be a positive number, got " + meta["fps"].dump());
  if (ds.window <= 0 || ds.window > 1'000'000)
    throw Error(path + ": meta.json: window must be a positive frame count, got " +
                std::to_string(ds.window));
  if (ds.dims != kRepresentationDims)
    throw Error(path + ": meta.json: dims is " + std::to_string(ds.dims) +
                ", the joint-position representation has " + std::to_string(kRepresentationDims));
  if (ds.skeleton.names.size() != ds.skeleton.parents.size())
    throw Error(path + ": meta.json: skeleton has " + std::to_string(ds.skeleton.names.size()) +
                " names but " + std::to_string(ds.skeleton.parents.size()) + " parents");
  for (std::size_t j = 0; j < ds.skeleton.parents.size(); ++j)
    if (ds.skeleton.parents[j] < -1 || ds.skeleton.parents[j] >= static_cast<int>(j))
      throw Error(path + ": meta.json: skeleton.parents[" + std::to_string(j) +
                  "] = " + std::to_string(ds.skeleton.parents[j]) + " is not an earlier joint");
  const int version = ds.file_version;
  // Version 1 holds the clips as they are, version 2 as codes (motion/clip_codes.hpp).
  const auto& clips = member(a, version == 1 ? "clips" : kPositionCodesMember, path, version);
  if (clips.shape.size() != 3)
    throw Error(path + (version == 1 ? ": member 'clips' must be N × window × dims"
                                     : ": member 'position_codes' must be N × 63 × window"));
  std::int64_t n = clips.shape[0];
  if (version == 1) {
    expect_shape(clips, {n, ds.window, ds.dims}, path, "clips");
  } else {
    expect_shape(clips, {n, kFirstVelocityChannel, ds.window}, path, kPositionCodesMember);
    const auto& velocities = member(a, kVelocityCodesMember, path, version);
    expect_shape(velocities, {n, ds.dims - kFirstVelocityChannel, ds.window}, path,
                 kVelocityCodesMember);
    member(a, kNegativeZerosMember, path, version);
    // Moved, not copied: the codes are tens of MB.
    codes.positions = std::move(a.arrays.at(kPositionCodesMember));
    codes.velocities = std::move(a.arrays.at(kVelocityCodesMember));
    codes.negative_zeros = std::move(a.arrays.at(kNegativeZerosMember));
  }
  const auto& labels = member(a, "labels", path, version);
  expect_shape(labels, {n}, path, "labels");
  const auto& split = member(a, "split", path, version);
  expect_shape(split, {n}, path, "split");
  const auto& origins = member(a, "origins", path, version);
  expect_shape(origins, {n, 3}, path, "origins");
  expect_shape(member(a, "mean", path, version), {ds.dims}, path, "mean");
  expect_shape(member(a, "std", path, version), {ds.dims}, path, "std");
  if (n > INT32_MAX) throw Error(path + ": too many clips");
  ds.clips = version == 1 ? npy::to_f32(clips, path + ": clips")
                          : decode_clip_codes(codes, static_cast<int>(n), ds.window, ds.dims, path);
  ds.labels = npy::to_i32(labels, path + ": labels");
  for (auto v : npy::to_i32(split, path + ": split")) {
    if (v != 0 && v != 1)
      throw Error(path + ": member 'split' holds " + std::to_string(v) + " at [" +
                  std::to_string(ds.is_test.size()) + "]: 0 (training) or 1 (test) expected");
    ds.is_test.push_back(v != 0);
  }
  ds.origins = npy::to_f32(origins, path + ": origins");
  ds.mean = npy::to_f32(a.arrays.at("mean"), path + ": mean");
  ds.std = npy::to_f32(a.arrays.at("std"), path + ": std");
  // Joint positions are metres and velocities metres or radians per frame: 1e6 is far beyond
  // any motion, while a NaN or 1e30 here would turn the model and every stimulus into NaN.
  // Decoded codes are finite and within ±2^24 × 2^-5 already (clip_codes.hpp).
  if (version == 1)
    npy::check_finite(ds.clips, clips.shape, path + ": member 'clips' (clip, frame, channel)", 1e6);
  npy::check_finite(ds.origins, origins.shape, path + ": member 'origins' (clip, x/z/heading)",
                    1e6);
  npy::check_finite(ds.mean, {ds.dims}, path + ": member 'mean' (channel)", 1e6);
  npy::check_finite(ds.std, {ds.dims}, path + ": member 'std' (channel)", 1e6);
  for (std::size_t d = 0; d < ds.std.size(); ++d)
    if (ds.std[d] < 0)
      throw Error(path + ": member 'std' (channel): negative value at [" + std::to_string(d) + "]");
  if (static_cast<std::int64_t>(ds.provenance.size()) != n)
    throw Error(path + ": meta.json lists a different number of clips than 'clips' holds");
  for (std::size_t i = 0; i < ds.labels.size(); ++i)
    if (ds.labels[i] < 0 || ds.labels[i] >= static_cast<int>(ds.label_names.size()))
      throw Error(path + ": label index " + std::to_string(ds.labels[i]) + " of clip " +
                  std::to_string(i) + " out of range (" + std::to_string(ds.label_names.size()) +
                  " label names)");
  for (std::size_t i = 0; i < ds.provenance.size(); ++i) {
    const auto& p = ds.provenance[i];
    if (p.source < 0 || p.source >= static_cast<int>(ds.sources.size()) || p.start < 0 ||
        p.end < p.start)
      throw Error(path + ": meta.json: clips.rows[" + std::to_string(i) +
                  "] names no valid take and frame range");
  }
  return ds;
}

}  // namespace natlab

namespace natlab {

std::string describe_dataset(const Dataset& ds) {
  std::string out;
  char buf[256];
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    out += buf;
    out += '\n';
  };
  int n_test = static_cast<int>(ds.indices(true).size());
  long take_frames = 0;
  // Duration of the takes the clips came from: the union of their frame ranges per take.
  std::vector<int> take_end(ds.sources.size(), 0);
  for (const auto& p : ds.provenance)
    take_end[static_cast<std::size_t>(p.source)] =
        std::max(take_end[static_cast<std::size_t>(p.source)], p.end);
  for (int e : take_end) take_frames += e;
  if (ds.file_version > 0)
    line("natlab dataset, format %s v%d, fingerprint %s", kDatasetFormat, ds.file_version,
         ds.fingerprint().c_str());
  else
    line("natlab dataset, fingerprint %s", ds.fingerprint().c_str());
  line(
      "%d clips of %d frames × %d channels at %.0f fps (%.1f min of clips) from %zu takes (%.1f "
      "min)",
      ds.size(), ds.window, ds.dims, ds.fps, ds.size() * ds.window / ds.fps / 60.0,
      ds.sources.size(), take_frames / ds.fps / 60.0);
  line("split: %d train, %d test (%.1f %%)", ds.size() - n_test, n_test,
       ds.size() ? 100.0 * n_test / ds.size() : 0.0);
  line("");
  line("%-22s %7s %7s %7s", "class", "train", "test", "total");
  for (std::size_t c = 0; c < ds.label_names.size(); ++c) {
    int train = 0, test = 0;
    for (int i = 0; i < ds.size(); ++i)
      if (ds.labels[static_cast<std::size_t>(i)] == static_cast<int>(c))
        (ds.is_test[static_cast<std::size_t>(i)] ? test : train)++;
    line("%-22s %7d %7d %7d", ds.label_names[c].c_str(), train, test, train + test);
  }
  line("");
  line("channel statistics of the training part (local positions in m, velocities per frame):");
  line("%-14s %22s   %22s", "joint", "mean x / y / z", "std x / y / z");
  for (int j = 0; j < ds.dims / 3 && j < ds.skeleton.size(); ++j) {
    const float* m = &ds.mean[static_cast<std::size_t>(3 * j)];
    const float* s = &ds.std[static_cast<std::size_t>(3 * j)];
    line("%-14s %7.3f %7.3f %7.3f   %7.3f %7.3f %7.3f",
         ds.skeleton.names[static_cast<std::size_t>(j)].c_str(), m[0], m[1], m[2], s[0], s[1],
         s[2]);
  }
  if (ds.dims == kRepresentationDims) {
    line("%-14s %7.4f %7.4f %7.4f   %7.4f %7.4f %7.4f", "root vx/vz/ω", ds.mean[63], ds.mean[64],
         ds.mean[65], ds.std[63], ds.std[64], ds.std[65]);
  }
  return out;
}

}  // namespace natlab
