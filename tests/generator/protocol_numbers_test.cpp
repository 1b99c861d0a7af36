// Protocol numbers must be finite (TOML has nan and inf), a protocol that is
// a folder is an error, and a count that turns out impossible later names FILE:LINE: KEY.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.hpp"
#include "generator/protocol.hpp"
#include "generator/stimulus_set.hpp"
#include "motion/dataset_builder.hpp"
#include "test_support.hpp"

namespace natlab {

TEST(ProtocolNumbers, NanAndInfAreErrorsNamingLineAndKey) {
  EXPECT_THROW_MSG(parse_protocol("[stimuli.bln]\nweight = nan\n", "p.toml"),
                   "p.toml:2: stimuli.bln.weight: must be a finite number, not nan");
  EXPECT_THROW_MSG(parse_protocol("[render.camera]\nazimuth = -nan\n", "p.toml"),
                   "p.toml:2: render.camera.azimuth: must be a finite number, not nan");
  EXPECT_THROW_MSG(parse_protocol("[render]\nbone_width = inf\n", "p.toml"),
                   "p.toml:2: render.bone_width: must be a finite number, not inf");
  EXPECT_THROW_MSG(parse_protocol("[stimuli.foot_lock]\nroot_smoothing = -inf\n", "p.toml"),
                   "p.toml:2: stimuli.foot_lock.root_smoothing: must be a finite number, not -inf");
}

TEST(ProtocolNumbers, ProtocolThatIsAFolderIsAnError) {
  test::TempDir dir;
  EXPECT_THROW_MSG(load_protocol(dir.path.string()),
                   "cannot open protocol " + dir.path.string() + ": it is a folder, not a file");
}

TEST(ProtocolNumbers, TooManyOrigNamesTheProtocolLineAndKey) {
  Dataset ds = build_dataset({test::fixture("bvh/bandai-namco")}, {});
  Protocol p = parse_protocol(
      "name = \"x\"\n[stimuli.gen]\ncount = 0\n[stimuli.orig]\ncount = 500\n[stimuli.bln]\ncount = "
      "0\n",
      "study.toml");
  EXPECT_EQ(p.where("stimuli.orig.count"), "study.toml:5: stimuli.orig.count: ");
  EXPECT_EQ(p.where("stimuli.bln.weight"), "");
  const std::string e = test::thrown_message([&] {
    build_stimulus_set(p, {&ds, "d", nullptr, ""}, 1);
  });
  EXPECT_TRUE(
      e.starts_with("study.toml:5: stimuli.orig.count: asked for 500 Orig clips but the dataset's "
                    "test split has only "))
      << e;
  p = parse_protocol("[stimuli.gen]\ncount = 0\n[stimuli.orig]\nclasses = [\"flying\"]\n",
                     "study.toml");
  EXPECT_TRUE(
      test::thrown_message([&] {
        build_stimulus_set(p, {&ds, "d", nullptr, ""}, 1);
      })
          .starts_with(
              "study.toml:4: stimuli.orig.classes: the dataset has no class 'flying' (it has "));
}

}  // namespace natlab
