// natlab power checks the whole protocol with the readers `stimuli build` and `run` use (the
// [stimuli] and [render] tables as well as [session]), in natlab itself: a mistake anywhere in
// the file is "FILE:LINE: KEY: what", and checking it loads neither libtorch nor the renderer.
#include <fstream>

#include "test_support.hpp"

namespace natlab {
namespace {

// DIR/NAME: a protocol's version and name (lines 1 and 2), then `tables`.
std::string protocol_with(const test::TempDir& dir, const std::string& name,
                          const std::string& tables) {
  const std::string path = dir / name;
  std::ofstream(path) << "version = 1\nname = \"typo\"\n" << tables;
  return path;
}

TEST(PowerProtocol, ATypoInTheStimuliOrRenderTableIsAnErrorWithItsLine) {
  test::TempDir dir;
  struct Case {
    std::string file, tables, message;
  };
  const std::vector<Case> cases = {
      {"stimuli.toml", "[stimuli]\nframes = 240\nfsp = 60\n",
       "stimuli.toml:5: stimuli.fsp: unknown key (did you mean 'fps'?)"},
      {"orig.toml", "[stimuli.orig]\ncount = 4\nclases = [\"walk\"]\n",
       "orig.toml:5: stimuli.orig.clases: unknown key (did you mean 'classes'?)"},
      {"render.toml", "[render]\nwidth = 640\nbone_widht = 6\n",
       "render.toml:5: render.bone_widht: unknown key (did you mean 'bone_width'?)"},
      {"camera.toml", "[render.camera]\nazimuth = 30\nfov = 200\n",
       "camera.toml:5: render.camera.fov: must be in [1, 150], not 200"},
      {"range.toml", "[render]\nbone_width = 200.5\n",
       "range.toml:4: render.bone_width: must be in (0, 200], not 200.5"},
      {"foot.toml", "[stimuli.foot_lock]\nblend_frame = 4\n",
       "foot.toml:4: stimuli.foot_lock.blend_frame: unknown key (did you mean 'blend_frames'?)"},
  };
  for (const auto& c : cases) {
    const std::string path = protocol_with(dir, c.file, c.tables);
    auto r = test::run_natlab("power " + path + " --effect Gen=-1 --simulations 5");
    EXPECT_EQ(r.exit_code, 1) << c.file << "\n" << r.output;
    EXPECT_NE(r.output.find("natlab: error: " + dir / c.message), std::string::npos)
        << c.file << "\n"
        << r.output;
  }
}

TEST(PowerProtocol, AWholeProtocolIsCheckedWithoutLibtorchOrTheRenderer) {
  test::TempDir dir;
  const std::string path =
      protocol_with(dir, "good.toml",
                    "[stimuli]\nframes = 240\n[stimuli.gen]\ncount = 4\n[stimuli.foot_lock]\n"
                    "enabled = true\n[render]\nbone_width = 6\nbackground = \"#101010\"\n"
                    "[render.camera]\nazimuth = 45\n[session]\nrepetitions = 2\n");
  auto r = test::run_shell("env LD_DEBUG=libs " + std::string(NATLAB_BINARY) + " power " + path +
                           " --effect Gen=-1 --simulations 5 --participants 4");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stimuli Bln 15, Gen 4, Orig 15, 2 repetitions"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("find library=libstdc++"), std::string::npos) << "LD_DEBUG had no effect";
  for (const char* library : {"libtorch", "libavcodec", "libEGL", "libSDL2"})
    EXPECT_EQ(r.output.find(std::string("find library=") + library), std::string::npos)
        << "natlab power loads " << library;
}

// --from reads results.json through analysis's one reader (beside its writer); what is wrong with
// the file is named, and the files power writes are listed as analyze lists its own.
TEST(PowerProtocol, FromResultsJsonNamesWhatIsWrongAndOutListsTheFiles) {
  test::TempDir dir;
  const std::string protocol = std::string(NATLAB_TEST_DATA) + "/../../protocols/naturalness.toml";
  struct Case {
    std::string file, text, message;
  };
  const std::vector<Case> cases = {
      {"other.json", R"({"format": "natlab-power-results", "version": 1})",
       "other.json: not a natlab analysis (results.json of natlab analyze, format "
       "natlab-analysis-results)"},
      {"v2.json", R"({"format": "natlab-analysis-results", "version": 2})",
       "v2.json: results version 2, but this natlab reads version 1"},
      {"text.json", "not json", "text.json: not JSON"},
      {"empty.json", R"({"format": "natlab-analysis-results", "version": 1})",
       "empty.json: no \"descriptives\" member"},
      {"gen.json",
       R"({"format": "natlab-analysis-results", "version": 1, "anova": {"within": {"ms": 1}},
           "descriptives": [{"level": "Gen", "ratings": {"mean": 2.5}}]})",
       "gen.json: has no mean rating for level 'Bln' of the protocol"},
  };
  for (const auto& c : cases) {
    std::ofstream(dir / c.file) << c.text;
    auto r = test::run_natlab("power " + protocol + " --from " + dir / c.file);
    EXPECT_EQ(r.exit_code, 1) << c.file << "\n" << r.output;
    EXPECT_NE(r.output.find("natlab: error: --from: " + dir / c.message), std::string::npos)
        << c.file << "\n"
        << r.output;
  }
  auto r = test::run_natlab("power " + protocol + " --from " + dir / "none.json");
  EXPECT_NE(r.output.find("natlab: error: --from: cannot open " + dir / "none.json"),
            std::string::npos)
      << r.output;
  // Three levels and the ANOVA's MS within (SDs 0, 0, sqrt 0.64), then the files power writes.
  std::ofstream(dir / "three.json") << R"({"format": "natlab-analysis-results", "version": 1,
      "anova": {"within": {"ms": 0.64}}, "descriptives": [
      {"level": "Gen", "ratings": {"mean": 2.5}}, {"level": "Orig", "ratings": {"mean": 3.5}},
      {"level": "Bln", "ratings": {"mean": 3.0}}]})";
  r = test::run_natlab("power " + protocol + " --from " + dir / "three.json" +
                       " --participants 3 --simulations 5 --out " + dir / "power");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("assumed: mean rating Bln 3.00, Gen 2.50, Orig 3.50; SD participant "
                          "0.00, stimulus 0.00, residual 0.80"),
            std::string::npos)
      << r.output;
  EXPECT_NE(
      r.output.find("wrote " + dir / "power/power.json" + ", power.csv, power.svg, power.png\n"),
      std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace natlab
