// Dataset format version 2 (integer codes of quantised clips): written for --quantize datasets,
// read back bit for bit, converted from and to version 1 without a changed value, corrupt codes
// refused with the file and member named, and the shipped default dataset compact and still
// the one the shipped model was trained on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/npz.hpp"
#include "motion/clip_codes.hpp"
#include "motion/dataset_builder.hpp"
#include "test_support.hpp"

using namespace natlab;
namespace fs = std::filesystem;

namespace {

Dataset quantised_fixtures() {
  DatasetBuildOptions options;
  options.quantize = true;
  return build_dataset({test::fixture("bvh/bandai-namco")}, options);
}

// Bytes, not values: -0.0 == 0.0, but the fingerprint (and so a model's check) sees the bytes.
template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expect_same_dataset(const Dataset& back, const Dataset& ds) {
  EXPECT_TRUE(same_bytes(back.clips, ds.clips));
  EXPECT_TRUE(same_bytes(back.labels, ds.labels));
  EXPECT_TRUE(same_bytes(back.is_test, ds.is_test));
  EXPECT_TRUE(same_bytes(back.origins, ds.origins));
  EXPECT_TRUE(same_bytes(back.mean, ds.mean));
  EXPECT_TRUE(same_bytes(back.std, ds.std));
  EXPECT_EQ(back.sources, ds.sources);
  EXPECT_EQ(back.build, ds.build);
  EXPECT_EQ(back.fingerprint(), ds.fingerprint());
}

std::size_t negative_zeros(const std::vector<float>& v) {
  std::size_t n = 0;
  for (float x : v) n += x == 0 && std::signbit(x);
  return n;
}

// A version-2 file of the quantised fixtures, changed by `edit` before it is written again.
template <class Edit>
std::string tampered(const test::TempDir& dir, const std::string& name, Edit edit) {
  const std::string path = dir / name;
  save_dataset(path, quantised_fixtures(), false, 2);
  npz::Archive a = npz::load(path);
  edit(a);
  npz::save(path, a, false);
  return path;
}

std::vector<std::int32_t> codes_of(const npy::Array& a) {
  std::vector<std::int32_t> v(static_cast<std::size_t>(a.size()));
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = a.dtype == npy::DType::i16 ? a.as<std::int16_t>()[i] : a.as<std::int32_t>()[i];
  return v;
}

nlohmann::json meta_of(const npz::Archive& a) {
  return nlohmann::json::parse(a.text_members.at("meta.json"));
}

}  // namespace

TEST(DatasetCodes, QuantisedDatasetIsWrittenAsVersion2AndReadsBackBitForBit) {
  test::TempDir dir;
  const Dataset ds = quantised_fixtures();
  ASSERT_GT(negative_zeros(ds.clips), 0u) << "the fixtures should exercise -0.0";
  EXPECT_EQ(save_dataset(dir / "v2.npz", ds), 2);
  const npz::Archive a = npz::load(dir / "v2.npz");
  EXPECT_EQ(meta_of(a)["version"], 2);
  EXPECT_EQ(meta_of(a)["clip_codes"]["position_step"], std::ldexp(1.0, -12));
  EXPECT_EQ(meta_of(a)["clip_codes"]["velocity_step"], std::ldexp(1.0, -20));
  EXPECT_EQ(a.arrays.count("clips"), 0u);
  const auto& positions = a.arrays.at("position_codes");
  EXPECT_EQ(positions.dtype, npy::DType::i16);
  EXPECT_EQ(positions.shape, (std::vector<std::int64_t>{ds.size(), 63, 240}));
  EXPECT_EQ(a.arrays.at("velocity_codes").shape, (std::vector<std::int64_t>{ds.size(), 3, 240}));
  EXPECT_EQ(a.arrays.at("negative_zeros").size(),
            static_cast<std::int64_t>(negative_zeros(ds.clips)));

  const Dataset back = load_dataset(dir / "v2.npz");
  EXPECT_EQ(back.file_version, 2);
  expect_same_dataset(back, ds);

  EXPECT_EQ(save_dataset(dir / "v1.npz", ds, true, 1), 1);
  EXPECT_LT(fs::file_size(dir / "v2.npz"), fs::file_size(dir / "v1.npz") / 2);
}

TEST(DatasetCodes, Version1ConvertsToVersion2AndBackWithTheSameClips) {
  test::TempDir dir;
  const Dataset ds = quantised_fixtures();
  ASSERT_EQ(save_dataset(dir / "v1.npz", ds, true, 1), 1);
  const Dataset v1 = load_dataset(dir / "v1.npz");
  EXPECT_EQ(v1.file_version, 1);
  ASSERT_EQ(save_dataset(dir / "v2.npz", v1, true, 2), 2);
  const Dataset v2 = load_dataset(dir / "v2.npz");
  expect_same_dataset(v2, v1);
  ASSERT_EQ(save_dataset(dir / "again-v1.npz", v2, true, 1), 1);
  expect_same_dataset(load_dataset(dir / "again-v1.npz"), ds);
  // The metadata survives too: only version and clip_codes differ.
  auto m1 = meta_of(npz::load(dir / "v1.npz")), m2 = meta_of(npz::load(dir / "v2.npz"));
  m2.erase("clip_codes");
  m2["version"] = 1;
  EXPECT_EQ(m1, m2);
}

TEST(DatasetCodes, ClipsOffTheGridStayVersion1AndRefuseVersion2) {
  test::TempDir dir;
  Dataset ds = build_dataset({test::fixture("bvh/bandai-namco")}, {});
  EXPECT_EQ(save_dataset(dir / "auto.npz", ds), 1);
  const std::string v2 = dir / "v2.npz";
  const std::string message = test::thrown_message([&] { save_dataset(v2, ds, true, 2); });
  EXPECT_TRUE(message.starts_with("cannot write " + v2 +
                                  " as dataset format version 2: its clips are not on the "
                                  "--quantize grid (value "))
      << message;
  EXPECT_NE(message.find(" (clip, frame, channel)); build it with --quantize, or write version 1"),
            std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(v2));
  // Marked quantised but changed since: version 1, which keeps every value.
  Dataset q = quantised_fixtures();
  q.clips[5] += 1e-5f;
  EXPECT_EQ(save_dataset(dir / "changed.npz", q), 1);
  EXPECT_TRUE(same_bytes(load_dataset(dir / "changed.npz").clips, q.clips));
  EXPECT_THROW_MSG(
      save_dataset(dir / "v3.npz", q, true, 3),
      "cannot write " + (dir / "v3.npz") +
          ": there is no dataset format version 3 (1: float32 clips, 2: integer codes)");
}

TEST(DatasetCodes, CorruptCodesShapeOrStepNameTheFileAndMember) {
  test::TempDir dir;
  std::string p = tampered(dir, "big.npz", [](npz::Archive& a) {
    auto& positions = a.arrays.at("position_codes");
    auto v = codes_of(positions);
    v[(1u * 63u + 5u) * 240u] = 1 << 25;  // clip 1, channel 5, frame 0
    positions = npy::make(npy::DType::i32, positions.shape, v.data());
  });
  EXPECT_THROW_MSG(load_dataset(p), p + ": member 'position_codes' (clip, channel, frame): decoded "
                                        "code 33554432 at [1, 5, 0] is beyond ±2^24");
  p = tampered(dir, "shape.npz", [](npz::Archive& a) {
    auto& velocities = a.arrays.at("velocity_codes");
    auto v = codes_of(velocities);
    v.resize(v.size() / 2);
    velocities = npy::make(npy::DType::i32, {velocities.shape[0], 3, 120}, v.data());
  });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": member 'velocity_codes' has shape (13,3,120), expected (13,3,240)");
  p = tampered(dir, "float.npz", [](npz::Archive& a) {
    auto& positions = a.arrays.at("position_codes");
    std::vector<float> v(static_cast<std::size_t>(positions.size()));
    positions = npy::make_f32(positions.shape, v);
  });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": member 'position_codes' must be an int16 or int32 array");
  p = tampered(dir, "step.npz", [](npz::Archive& a) {
    auto m = meta_of(a);
    m["clip_codes"]["position_step"] = 0.001;
    a.text_members["meta.json"] = m.dump();
  });
  EXPECT_THROW_MSG(load_dataset(p), p + ": meta.json: clip_codes.position_step must be a power of "
                                        "two from 2^-40 to 2^-5, got 0.001");
  p = tampered(dir, "nostep.npz", [](npz::Archive& a) {
    auto m = meta_of(a);
    m["clip_codes"].erase("velocity_step");
    a.text_members["meta.json"] = m.dump();
  });
  EXPECT_TRUE(test::thrown_message([&] {
                load_dataset(p);
              }).starts_with(p + ": meta.json: clip_codes.velocity_step: "));
  p = tampered(dir, "nozeros.npz", [](npz::Archive& a) { a.arrays.erase("negative_zeros"); });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": dataset (format version 2) lacks member 'negative_zeros.npy'");
}

TEST(DatasetCodes, NegativeZeroIndicesMustPointAtZeros) {
  test::TempDir dir;
  const Dataset ds = quantised_fixtures();
  std::int64_t nonzero = 0;
  while (ds.clips[static_cast<std::size_t>(nonzero)] == 0) ++nonzero;
  auto with_indices = [&](const std::string& name, std::vector<std::int64_t> v) {
    return tampered(dir, name, [&](npz::Archive& a) {
      a.arrays["negative_zeros"] =
          npy::make(npy::DType::i64, {static_cast<std::int64_t>(v.size())}, v.data());
    });
  };
  std::string p = with_indices("range.npz", {0, 99999999});
  EXPECT_THROW_MSG(load_dataset(p), p + ": member 'negative_zeros' holds 99999999 at [1], not an "
                                        "index of the 205920 clip values");
  p = with_indices("nonzero.npz", {nonzero});
  char value[32];
  std::snprintf(value, sizeof value, "%.9g", static_cast<double>(ds.clips[nonzero]));
  EXPECT_THROW_MSG(load_dataset(p), p + ": member 'negative_zeros' marks " +
                                        npy::index_string({ds.size(), 240, 66}, nonzero) +
                                        " (clip, frame, channel), which holds " + value +
                                        ", not 0");
  p = tampered(dir, "i32.npz", [](npz::Archive& a) {
    std::vector<std::int32_t> v = {0};
    a.arrays["negative_zeros"] = npy::make_i32({1}, v);
  });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": member 'negative_zeros' must be a one-dimensional int64 array");
}

// The fingerprint a model records is that of the dataset it was trained on; the shipped model's
// is in the JSON meta string of its TorchScript archive (a zip; data.pkl holds the string as
// is), read here without libtorch.
TEST(DatasetCodes, ShippedDefaultDatasetIsCompactAndTheShippedModelsDataset) {
  const std::string root = std::string(NATLAB_TEST_DATA) + "/../..";
  const std::string path = root + "/data/bandai-namco.npz";
  EXPECT_LT(fs::file_size(path), 20'000'000u) << "the default dataset is compact";
  const Dataset ds = load_dataset(path);
  EXPECT_EQ(ds.file_version, 2);
  const npz::Archive model = npz::load(root + "/models/default.pt");
  std::string recorded;
  for (const auto& [name, text] : model.text_members)
    if (name.ends_with("/data.pkl")) {
      const std::string key = "\"dataset_fingerprint\":\"";
      const auto at = text.find(key);
      if (at != std::string::npos) recorded = text.substr(at + key.size(), 16);
    }
  ASSERT_EQ(recorded.size(), 16u) << "no dataset_fingerprint in models/default.pt";
  EXPECT_EQ(ds.fingerprint(), recorded);
}

// The numpy reader of docs/dataset-format.md decodes a version-2 file to the version-1 clips,
// bytes and all (skipped where there is no python3 with numpy).
TEST(DatasetCodes, NumpyReaderOfTheFormatDocGivesTheSameClips) {
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (test::run_shell(python + " -c 'import numpy'").exit_code != 0)
    GTEST_SKIP() << "no python3 with numpy";
  std::ifstream doc(std::string(NATLAB_TEST_DATA) + "/../../docs/dataset-format.md");
  std::stringstream text;
  text << doc.rdbuf();
  const std::string all = text.str();
  const auto def = all.find("def clips_from_codes(");
  ASSERT_NE(def, std::string::npos) << "docs/dataset-format.md lost its numpy reader";
  const auto begin = all.rfind("```python\n", def), end = all.find("```", def);
  ASSERT_NE(begin, std::string::npos);
  test::TempDir dir;
  const Dataset ds = quantised_fixtures();
  save_dataset(dir / "v1.npz", ds, true, 1);
  save_dataset(dir / "v2.npz", ds, true, 2);
  std::ofstream(dir / "read.py") << all.substr(begin + 10, end - begin - 10) << R"(
import json, sys
v1, v2 = np.load(sys.argv[1]), np.load(sys.argv[2])
a, b = v1["clips"], clips_from_codes(v2, json.loads(v2["meta.json"]))
assert a.dtype == b.dtype and a.shape == b.shape, (a.dtype, a.shape, b.dtype, b.shape)
assert a.tobytes() == b.tobytes(), "the clips differ"
print("same clips")
)";
  const auto r = test::run_shell(python + " " + (dir / "read.py") + " " + (dir / "v1.npz") + " " +
                                 (dir / "v2.npz"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("same clips"), std::string::npos) << r.output;
}
