// Every reader of motion data checks that what it loads is finite, in
// range and of the right shape and type, and says where the bad value is, with a natlab::Error
// (never another exception, which the tool reports as "unexpected error").
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <fstream>

#include "core/error.hpp"
#include "core/npy.hpp"
#include "core/npz.hpp"
#include "motion/dataset.hpp"
#include "motion/dataset_builder.hpp"
#include "motion/motion_io.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

// Two clips of 240 frames, one per split.
Dataset small_dataset() {
  Dataset ds;
  ds.clips.assign(2u * 240u * 66u, 0.25f);
  ds.labels = {0, 0};
  ds.label_names = {"walk"};
  ds.is_test = {0, 1};
  ds.origins.assign(6, 0.0f);
  ds.mean.assign(66, 0.25f);
  ds.std.assign(66, 1.0f);
  ds.sources = {"walk.bvh"};
  ds.provenance = {{0, 0, 240, false}, {0, 120, 360, false}};
  return ds;
}

// Saves `ds`, then lets `edit` change the archive before it is written again.
template <class Edit>
std::string tampered(const test::TempDir& dir, const std::string& name, Edit edit) {
  const std::string path = dir / name;
  save_dataset(path, small_dataset(), false);
  npz::Archive a = npz::load(path);
  edit(a);
  npz::save(path, a, false);
  return path;
}

void set_meta(npz::Archive& a, const std::function<void(nlohmann::json&)>& f) {
  auto meta = nlohmann::json::parse(a.text_members.at("meta.json"));
  f(meta);
  a.text_members["meta.json"] = meta.dump();
}

}  // namespace

TEST(CorruptInput, DatasetWithNanOrHugeValuesNamesMemberAndIndex) {
  test::TempDir dir;
  std::string p = tampered(dir, "nan.npz", [](npz::Archive& a) {
    auto v = npy::to_f32(a.arrays["clips"], "");
    v[(1u * 240u + 17u) * 66u + 5u] = NAN;
    a.arrays["clips"] = npy::make_f32({2, 240, 66}, v);
  });
  EXPECT_THROW_MSG(
      load_dataset(p),
      p + ": member 'clips' (clip, frame, channel): non-finite value nan at [1, 17, 5]");
  p = tampered(dir, "huge.npz", [](npz::Archive& a) {
    auto v = npy::to_f32(a.arrays["clips"], "");
    v[3] = 1e30f;
    a.arrays["clips"] = npy::make_f32({2, 240, 66}, v);
  });
  EXPECT_THROW_MSG(load_dataset(p), p + ": member 'clips' (clip, frame, channel): value 1e+30 at "
                                        "[0, 0, 3] is out of range (|value| > 1e+06)");
  p = tampered(dir, "mean.npz", [](npz::Archive& a) {
    std::vector<float> mean(66, 0.0f);
    mean[64] = INFINITY;
    a.arrays["mean"] = npy::make_f32({66}, mean);
  });
  EXPECT_THROW_MSG(load_dataset(p), p + ": member 'mean' (channel): non-finite value inf at [64]");
  p = tampered(dir, "std.npz", [](npz::Archive& a) {
    std::vector<float> sd(66, 1.0f);
    sd[2] = -1;
    a.arrays["std"] = npy::make_f32({66}, sd);
  });
  EXPECT_THROW_MSG(load_dataset(p), p + ": member 'std' (channel): negative value at [2]");
  p = tampered(dir, "origins.npz", [](npz::Archive& a) {
    a.arrays["origins"] = npy::make_f32({2, 3}, {0, 0, 0, 0, NAN, 0});
  });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": member 'origins' (clip, x/z/heading): non-finite value nan at [1, 1]");
}

TEST(CorruptInput, DatasetMetaOfTheWrongTypeIsAnErrorNamingTheKey) {
  test::TempDir dir;
  std::string p = tampered(dir, "array.npz",
                           [](npz::Archive& a) { a.text_members["meta.json"] = "[1, 2, 3]"; });
  EXPECT_THROW_MSG(load_dataset(p), p + ": meta.json: expected an object, found array");
  p = tampered(dir, "format.npz",
               [](npz::Archive& a) { set_meta(a, [](auto& m) { m["format"] = 5; }); });
  EXPECT_THROW_MSG(load_dataset(p), p + ": not a natlab dataset (format is not 'natlab-dataset')");
  p = tampered(dir, "version.npz",
               [](npz::Archive& a) { set_meta(a, [](auto& m) { m["version"] = "1"; }); });
  EXPECT_THROW_MSG(
      load_dataset(p),
      p + ": dataset format version \"1\" is not supported (this natlab reads versions 1 and 2)");
  p = tampered(dir, "window.npz",
               [](npz::Archive& a) { set_meta(a, [](auto& m) { m["window"] = "240"; }); });
  EXPECT_TRUE(
      test::thrown_message([&] { load_dataset(p); }).starts_with(p + ": meta.json: window: "));
  p = tampered(dir, "fps.npz",
               [](npz::Archive& a) { set_meta(a, [](auto& m) { m["fps"] = -60; }); });
  EXPECT_THROW_MSG(load_dataset(p), p + ": meta.json: fps must be a positive number, got -60");
  p = tampered(dir, "dims.npz", [](npz::Archive& a) {
    set_meta(a, [](auto& m) { m["dims"] = 3; });
    a.arrays["clips"] = npy::make_f32({2, 240, 3}, std::vector<float>(2 * 240 * 3));
  });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": meta.json: dims is 3, the joint-position representation has 66");
  p = tampered(dir, "rows.npz",
               [](npz::Archive& a) { set_meta(a, [](auto& m) { m["clips"]["rows"][1][0] = 7; }); });
  EXPECT_THROW_MSG(load_dataset(p),
                   p + ": meta.json: clips.rows[1] names no valid take and frame range");
  p = tampered(dir, "labels.npz", [](npz::Archive& a) {
    a.arrays["labels"] = npy::make_i32({2}, {0, 3});
  });
  EXPECT_THROW_MSG(load_dataset(p), p + ": label index 3 of clip 1 out of range (1 label names)");
}

TEST(CorruptInput, NpyThatIsAFolderOrFifoOrMalformedIsAnError) {
  test::TempDir dir;
  const std::string folder = dir / "motion.npy";
  std::filesystem::create_directory(folder);
  EXPECT_THROW_MSG(npy::load(folder), "cannot open " + folder + ": it is a folder, not a file");
  EXPECT_THROW_MSG(load_motion_npy(folder),
                   "cannot open " + folder + ": it is a folder, not a file");
  const std::string fifo = dir / "fifo.npy";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW_MSG(npy::load(fifo), "cannot open " + fifo + ": not a regular file");
  EXPECT_THROW_MSG(npz::load(fifo), "cannot open " + fifo + ": not a regular file");
  EXPECT_THROW_MSG(npz::load(folder),
                   "cannot open " + folder + ": it is a folder, not an .npz archive");

  // A shape that is not a number, or whose product overflows, is a malformed file.
  auto with_shape = [&](const std::string& shape) {
    auto bytes = npy::encode(npy::make_f32({4}, {1, 2, 3, 4}));
    std::string text(bytes.begin(), bytes.end());
    text.replace(text.find("(4,)"), 4, shape);
    std::ofstream(dir / "s.npy", std::ios::binary) << text;
    return test::thrown_message([&] { npy::load(dir / "s.npy"); });
  };
  EXPECT_EQ(with_shape("(x,)"), dir / "s.npy" + ": malformed npy shape (x,)");
  EXPECT_EQ(with_shape("(-4,)"), dir / "s.npy" + ": malformed npy shape (-4,)");
  EXPECT_EQ(
      with_shape("(4294967296, 4294967297)"),
      dir / "s.npy" +
          ": .npy shape (4294967296, 4294967297) needs more data than the file holds (truncated?)");
}

TEST(CorruptInput, MotionFileWithNanOrHugeValuesNamesFrameAndJoint) {
  test::TempDir dir;
  Motion m(60, 4, 21);
  m.at(2, 7)[1] = NAN;
  save_motion_npy(dir / "nan.npy", m);
  EXPECT_THROW_MSG(
      load_motion_npy(dir / "nan.npy"),
      dir / "nan.npy" + ": motion (frame, joint, axis): non-finite value nan at [2, 7, 1]");
  m.at(2, 7)[1] = 0;
  m.at(3, 20)[2] = -3e7f;
  save_motion_npy(dir / "far.npy", m);
  EXPECT_THROW_MSG(load_motion_npy(dir / "far.npy"),
                   dir / "far.npy" +
                       ": motion (frame, joint, axis): value -3e+07 at [3, 20, 2] is out of range "
                       "(|value| > 1e+06)");
  EXPECT_THROW_MSG(
      load_motion_npy(dir / "far.npy", 0.0),
      dir / "far.npy" + ": the frame rate must be positive (at most 10000 fps), got 0");
  save_motion_npy(dir / "empty.npy", Motion(60, 0, 21));
  EXPECT_THROW_MSG(load_motion_npy(dir / "empty.npy"),
                   dir / "empty.npy" + ": a motion array needs at least one frame and one joint");
}

TEST(CorruptInput, DatasetInputThatIsAFifoSaysSo) {
  test::TempDir dir;
  const std::string fifo = dir / "take.bvh";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW_MSG(collect_bvh_files({fifo}),
                   fifo + ": is a fifo, not a BVH file or a folder of them");
  EXPECT_THROW_MSG(collect_bvh_files({dir / "none"}), dir / "none" + ": no such file or folder");
}

TEST(CorruptInput, DatasetBuildSettingsOutOfRangeAreErrorsBeforeImport) {
  DatasetBuildOptions o;
  o.test_fraction = std::nan("");
  EXPECT_THROW_MSG(build_dataset({"/nonexistent"}, o), "test fraction must be in [0, 1), got nan");
  o = DatasetBuildOptions{};
  o.window = {1'000'000'000, 120};
  EXPECT_THROW_MSG(build_dataset({"/nonexistent"}, o),
                   "window must be 8 to 100000 frames, got 1000000000");
  o.window = {240, 0};
  EXPECT_THROW_MSG(build_dataset({"/nonexistent"}, o), "hop must be 1 to 100000 frames, got 0");
}
