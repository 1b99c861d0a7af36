// The stimulus set manifest's one reader (stimuli/stimulus_manifest.hpp), which the lab app and
// the online export share: a good manifest, and each kind of bad entry named by its index and
// field.
#include <fstream>

#include <nlohmann/json.hpp>

#include "stimuli/stimulus_manifest.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

nlohmann::json entry(const std::string& id, const std::string& category) {
  return {{"id", id},
          {"category", category},
          {"file", id + ".npy"},
          {"video", id + ".mp4"},
          {"frames", 240}};
}

nlohmann::json good_manifest() {
  return {{"format", kStimulusSetFormat},
          {"version", kStimulusSetVersion},
          {"fps", 60},
          {"seed", 7},
          {"stimuli",
           {entry("a1b2c3", "Gen"), entry("d4e5f6", "Orig"), entry("0a0b0c", "Bln"),
            entry("111111", "Orig")}}};
}

class StimulusManifestTest : public ::testing::Test {
 protected:
  // Writes `m` as DIR/manifest.json and returns what reading it throws.
  std::string error_of(const nlohmann::json& m) {
    std::ofstream(dir_ / "manifest.json") << m.dump(1);
    return test::thrown_message([&] { read_stimulus_manifest(dir_.path.string()); });
  }
  std::string path() const { return dir_ / "manifest.json"; }
  test::TempDir dir_;
};

TEST_F(StimulusManifestTest, ReadsEveryEntryAndTheHeader) {
  std::ofstream(dir_ / "manifest.json") << good_manifest().dump(1);
  const StimulusManifest m = read_stimulus_manifest(dir_.path.string());
  ASSERT_EQ(m.stimuli.size(), 4u);
  EXPECT_EQ(m.stimuli[1].id, "d4e5f6");
  EXPECT_EQ(m.stimuli[1].category, "Orig");
  EXPECT_EQ(m.file_path(m.stimuli[1]), dir_ / "d4e5f6.npy");
  EXPECT_EQ(m.video_path(m.stimuli[1]), dir_ / "d4e5f6.mp4");
  EXPECT_EQ(m.stimuli[1].frames, 240);
  EXPECT_EQ(m.fps, 60);
  EXPECT_EQ(m.header["seed"], 7);
  EXPECT_FALSE(m.header.contains("stimuli"));
  EXPECT_EQ(counts_text(m.counts()), "1 Gen, 2 Orig, 1 Bln");
}

TEST_F(StimulusManifestTest, BadEntriesNameTheirIndexAndField) {
  struct Case {
    std::string field;  // of stimuli[1]
    nlohmann::json value;
    std::string message;  // after "PATH: "
  };
  const std::vector<Case> cases = {
      {"category", "Fake", "stimuli[1].category: 'Fake' is not a category (Gen, Orig or Bln)"},
      {"id", 12, "stimuli[1].id: expected a string, not 12"},
      {"id", "a1b2c3", "stimuli[1].id: 'a1b2c3' appears twice (also stimuli[0])"},
      {"id", "a b", "stimuli[1].id: 'a b' is not letters, digits, - and _"},
      {"file", "../victim.npy",
       "stimuli[1].file: '../victim.npy' is not a file inside the set's "
       "folder"},
      {"video", "/etc/passwd",
       "stimuli[1].video: '/etc/passwd' is not a file inside the set's "
       "folder"},
      {"frames", "240", "stimuli[1].frames: expected a whole number of frames >= 1, not \"240\""},
      {"frames", 0, "stimuli[1].frames: expected a whole number of frames >= 1, not 0"},
  };
  for (const auto& c : cases) {
    nlohmann::json m = good_manifest();
    m["stimuli"][1][c.field] = c.value;
    EXPECT_EQ(error_of(m), path() + ": " + c.message) << c.field;
  }
  nlohmann::json m = good_manifest();
  m["stimuli"][2].erase("category");
  EXPECT_EQ(error_of(m), path() + ": stimuli[2].category: missing");
  m["stimuli"][2] = 3;
  EXPECT_EQ(error_of(m), path() + ": stimuli[2]: expected an object, not 3");
}

TEST_F(StimulusManifestTest, HeaderErrorsSayHowToRebuild) {
  nlohmann::json m = good_manifest();
  m["format"] = "natlab-motions";
  EXPECT_EQ(error_of(m),
            path() + ": not a natlab stimulus set manifest (format is not 'natlab-stimulus-set')");
  m = good_manifest();
  m["version"] = 2;
  EXPECT_EQ(error_of(m), path() +
                             ": stimulus set version 2, but this natlab reads version 1 "
                             "(build the set again with `natlab stimuli build`)");
  m = good_manifest();
  m["stimuli"] = nlohmann::json::object();
  EXPECT_EQ(error_of(m), path() +
                             ": stimuli: expected an array of stimuli (build the set again "
                             "with `natlab stimuli build`)");
  m["stimuli"] = nlohmann::json::array();
  EXPECT_EQ(error_of(m), path() + ": the set has no stimuli");
  std::ofstream(dir_ / "manifest.json") << "{\"format\": ";
  EXPECT_EQ(test::thrown_message([&] {
              read_stimulus_manifest(dir_.path.string());
            }).rfind(path() + ": not JSON: ", 0),
            0u);
  EXPECT_EQ(test::thrown_message([&] { read_stimulus_manifest(dir_ / "none", "p.toml"); }),
            dir_ / "none" +
                ": not a stimulus set (no manifest.json; make one with `natlab stimuli build "
                "p.toml --out " +
                dir_ / "none" + "`)");
}

TEST_F(StimulusManifestTest, SetThatIsNotTheProtocolsIsNamed) {
  std::ofstream(dir_ / "manifest.json") << good_manifest().dump(1);
  const StimulusManifest m = read_stimulus_manifest(dir_.path.string());
  SetExpectations want{"p.toml", 240, 60, {{"Gen", 1}, {"Orig", 2}, {"Bln", 1}}, "export"};
  EXPECT_THROW_MSG(check_set_matches(m, want), "(no error)");
  want.counts["Gen"] = 15;
  EXPECT_THROW_MSG(check_set_matches(m, want),
                   dir_.path.string() +
                       ": the set has 1 Gen, 2 Orig, 1 Bln stimuli, but p.toml asks for 15 Gen, 2 "
                       "Orig, 1 Bln ([stimuli.gen], [stimuli.orig], [stimuli.bln] count); build "
                       "the set from this protocol, or export it with the protocol it was built "
                       "from");
  want.frames = 120;
  EXPECT_THROW_MSG(check_set_matches(m, want),
                   "stimulus 'a1b2c3' has 240 frames, but p.toml asks for 120 ([stimuli] frames)");
}

}  // namespace
}  // namespace natlab
