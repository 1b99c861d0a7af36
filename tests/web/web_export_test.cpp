// The online study: `natlab export web`, the lab app's schedule in JavaScript, and the
// exported study played end to end in headless chromium with jsPsych's simulation mode.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <cairo.h>
#include <nlohmann/json.hpp>

#include "experiment/mp4_info.hpp"
#include "experiment/schedule.hpp"
#include "experiment/session_protocol.hpp"
#include "experiment/web_export.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using natlab::test::run_natlab;
using natlab::test::run_shell;
using natlab::test::TempDir;

namespace {

std::string repo() { return NATLAB_SOURCE_ROOT; }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A PNG's pixels as r+g+b sums, read with cairo (what natlab's figures use); empty when unreadable.
struct Picture {
  int width = 0, height = 0;
  std::vector<int> ink;  // r + g + b per pixel
};
Picture read_picture(const std::string& path) {
  Picture p;
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(s);
    p.width = cairo_image_surface_get_width(s);
    p.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* d = cairo_image_surface_get_data(s);
    for (int y = 0; y < p.height; ++y)
      for (int x = 0; x < p.width; ++x) {
        const unsigned char* px = d + y * stride + 4 * x;  // ARGB32: native-endian 32-bit words
        p.ink.push_back(px[0] + px[1] + px[2] + px[3] -
                        255);  // opaque: alpha 255, so this is b + g + r
      }
  }
  cairo_surface_destroy(s);
  return p;
}

bool have(const std::string& program) {
  return run_shell("command -v " + program + " >/dev/null").exit_code == 0;
}

std::string chromium() {
  for (const char* c : {"chromium", "chromium-browser"})
    if (have(c)) return c;
  return "";
}

// Why a browser test cannot run here ("" when it can): it needs chromium and python3 (the
// site's server and the driver, tests/web/run_browser.py).
std::string browser_missing() {
  if (chromium().empty())
    return "chromium is absent: the exported study is not run in a browser (apt-get install "
           "chromium)";
  if (!have("python3")) return "python3 is absent: no server for the browser test";
  return "";
}

// tests/web/run_browser.py in chromium with ARGS (" --site S --data D --participants …").
natlab::test::CommandResult run_browser(const std::string& args) {
  return run_shell("python3 " + repo() + "/tests/web/run_browser.py --chromium " + chromium() +
                   args);
}

// Nothing of SITE left behind: neither the folder nor a temporary SITE.tmp-* beside it.
bool nothing_written(const fs::path& site) {
  if (fs::exists(site)) return false;
  for (const auto& e : fs::directory_iterator(site.parent_path()))
    if (e.path().filename().string().rfind(site.filename().string() + ".tmp-", 0) == 0)
      return false;
  return true;
}

// The natlab-rating trials of one participant's jsPsych data (JSON array).
std::vector<nlohmann::json> rating_rows(const std::string& file, const std::string& phase) {
  std::vector<nlohmann::json> rows;
  for (const auto& t : nlohmann::json::parse(slurp(file)))
    if (t.value("trial_type", "") == "natlab-rating" && t.value("phase", "") == phase)
      rows.push_back(t);
  return rows;
}

// A small protocol for a set of 2 Gen, 2 Orig, 2 Bln: 12 rated trials, 1 practice, a break every 5.
const char* kSmallProtocol = R"(name = "webtest"
[stimuli.gen]
count = 2
[stimuli.orig]
count = 2
[stimuli.bln]
count = 2
[session]
repetitions = 2
plays_per_trial = 2
practice_trials = 1
break_every = 5
inter_trial_interval_ms = 50
fixation_ms = 50
[session.online]
save_url = "/save"
completion_url = "https://app.prolific.com/submissions/complete?cc=TEST"
)";

class WebExport : public ::testing::Test {
 protected:
  // The shipped protocol's set (45 stimuli), rendered small and fast, and a 6-stimulus subset.
  // CTest runs every case in its own process, so the set (~20 s to build and render) is made once
  // into the build folder, keyed by the natlab executables and the model, and reused.
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const fs::path bin = fs::path(NATLAB_BINARY).parent_path();
    std::string key;
    for (const fs::path& f :
         {bin / "natlab", bin / "natlab-model", fs::path(repo()) / "models/default.pt",
          fs::path(repo()) / "data/bandai-namco.npz",
          fs::path(repo()) / "protocols/naturalness.toml"}) {
      std::error_code ec;
      key += std::to_string(fs::last_write_time(f, ec).time_since_epoch().count()) + "-" +
             std::to_string(fs::file_size(f, ec)) + ";";
    }
    const fs::path cache =
        bin / "tests" /
        ("web-fixture-" + std::to_string(std::hash<std::string>{}(key) % 1000000007));
    const std::string full = (cache / "full").string();
    // One test process makes it, the others wait (flock) and reuse it.
    const int lock = open((bin / "tests" / ".web-fixture.lock").c_str(), O_CREAT | O_RDWR, 0644);
    ASSERT_GE(lock, 0);
    flock(lock, LOCK_EX);
    if (!fs::exists(cache / "done")) {
      for (const auto& e : fs::directory_iterator(bin / "tests"))  // sets of earlier builds
        if (e.path().filename().string().rfind("web-fixture-", 0) == 0) fs::remove_all(e.path());
      fs::create_directories(cache);
      std::ofstream(cache / "small-render.toml")
          << "[render]\nwidth = 160\nheight = 90\npreset = \"ultrafast\"\n";
      auto r = run_natlab("stimuli build " + repo() + "/protocols/naturalness.toml --out " + full);
      if (r.exit_code == 0)
        r = run_natlab("render " + full + " --protocol " + (cache / "small-render.toml").string());
      if (r.exit_code == 0) std::ofstream(cache / "done") << "ok\n";
      EXPECT_EQ(r.exit_code, 0) << r.output;
    }
    close(lock);
    ASSERT_TRUE(fs::exists(cache / "done"));
    full_ = full;
    nlohmann::json m = nlohmann::json::parse(slurp(full + "/manifest.json"));
    nlohmann::json small = m;
    small["stimuli"] = nlohmann::json::array();
    std::map<std::string, int> n;
    const std::string six = *dir_ / "six";
    fs::create_directory(six);
    for (const auto& s : m["stimuli"]) {
      if (n[s["category"].get<std::string>()]++ >= 2) continue;
      small["stimuli"].push_back(s);
      for (const char* ext : {".npy", ".mp4"})
        fs::copy_file(full + "/" + s["id"].get<std::string>() + ext,
                      six + "/" + s["id"].get<std::string>() + ext);
    }
    small["counts"] = {{"Gen", 2}, {"Orig", 2}, {"Bln", 2}};
    std::ofstream(six + "/manifest.json") << small.dump(1);
    std::ofstream(*dir_ / "small.toml") << kSmallProtocol;
    // The shipped design exactly, saving to the test server.
    std::ofstream(*dir_ / "shipped.toml") << slurp(repo() + "/protocols/naturalness.toml")
                                          << "\n[session.online]\nsave_url = \"/save\"\n";
  }
  static void TearDownTestSuite() { delete dir_; }

  static std::string full() { return full_; }
  static std::string six() { return *dir_ / "six"; }
  static std::string small_protocol() { return *dir_ / "small.toml"; }

  static TempDir* dir_;
  static std::string full_;
  TempDir out_;
};
TempDir* WebExport::dir_ = nullptr;
std::string WebExport::full_;

}  // namespace

TEST(WebSchedule, JavaScriptGivesTheLabAppsOrder) {
  if (!have("node"))
    GTEST_SKIP()
        << "node is absent: the JavaScript schedule is not checked (apt-get install nodejs)";
  struct Case {
    int stimuli, repetitions, practice, break_every;
    std::uint64_t seed;
    std::string participant;
    int session;
  };
  // The shipped protocol's design (45 stimuli × 3 = 135 trials, breaks every 45), other seeds,
  // Prolific-style IDs, non-ASCII IDs, later sessions and small designs.
  std::vector<Case> cases = {{45, 3, 3, 45, 2017, "01", 1},
                             {45, 3, 3, 45, 2017, "02", 1},
                             {45, 3, 3, 45, 2017, "5f1a2b3c4d5e6f7a8b9c0d1e", 1},
                             {45, 3, 3, 45, 18446744073709551615ULL, "p07", 2},
                             {45, 3, 3, 45, 0, "Zoë", 3},
                             {6, 2, 1, 5, 2017, "p01", 1},
                             {2, 5, 4, 3, 9, "x", 1},
                             {7, 1, 10, 0, 123456789, "web1", 1}};
  nlohmann::json in = nlohmann::json::array();
  for (const auto& c : cases)
    in.push_back({{"stimuli", c.stimuli},
                  {"repetitions", c.repetitions},
                  {"practice_trials", c.practice},
                  {"break_every", c.break_every},
                  {"protocol_seed", std::to_string(c.seed)},
                  {"participant", c.participant},
                  {"session", c.session}});
  TempDir dir;
  std::ofstream(dir / "cases.json") << in.dump();
  auto r = run_shell("node " + repo() + "/tests/web/schedule_dump.js " + repo() +
                     "/experiment/web/natlab-schedule.js " + (dir / "cases.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json js = nlohmann::json::parse(r.output);
  ASSERT_EQ(js.size(), cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const std::uint64_t seed =
        natlab::experiment::participant_seed(c.seed, c.participant, c.session);
    const auto s = natlab::experiment::make_schedule(
        {c.stimuli, c.repetitions, c.practice, c.break_every}, seed);
    EXPECT_EQ(js[i]["seed"].get<std::string>(), std::to_string(seed)) << "case " << i;
    ASSERT_EQ(js[i]["trials"].size(), s.trials.size()) << "case " << i;
    for (std::size_t t = 0; t < s.trials.size(); ++t) {
      EXPECT_EQ(js[i]["trials"][t][0].get<int>(), s.trials[t].stimulus)
          << "case " << i << " trial " << t + 1;
      EXPECT_EQ(js[i]["trials"][t][1].get<int>(), s.trials[t].repetition)
          << "case " << i << " trial " << t + 1;
      EXPECT_EQ(js[i]["trials"][t][2].get<int>(), s.trials[t].block)
          << "case " << i << " trial " << t + 1;
      if (t > 0) {
        EXPECT_NE(s.trials[t].stimulus, s.trials[t - 1].stimulus);
      }
    }
    ASSERT_EQ(js[i]["practice"].size(), s.practice.size());
    for (std::size_t p = 0; p < s.practice.size(); ++p)
      EXPECT_EQ(js[i]["practice"][p].get<int>(), s.practice[p].stimulus);
    std::vector<int> breaks;
    for (const auto& t : s.trials)
      if (natlab::experiment::break_after(t.number, static_cast<int>(s.trials.size()),
                                          c.break_every))
        breaks.push_back(t.number);
    EXPECT_EQ(js[i]["breaks"].get<std::vector<int>>(), breaks) << "case " << i;
  }
  EXPECT_EQ(js[0]["trials"].size(), 135u);  // the shipped design
}

TEST(WebProtocol, OnlineKeysAreOptionalAndChecked) {
  using natlab::experiment::parse_session_protocol;
  auto p = parse_session_protocol(
      "[session.online]\nsave_url = \"/save\"\ncompletion_url = "
      "\"https://example.org/done?cc=1\"\n",
      "s.toml");
  EXPECT_EQ(p.online.save_url, "/save");
  EXPECT_EQ(p.online.completion_url, "https://example.org/done?cc=1");
  EXPECT_EQ(parse_session_protocol("", "s.toml").online.save_url, "");
  EXPECT_THROW_MSG(parse_session_protocol("[session.online]\nsave_ur = \"/x\"\n", "s.toml"),
                   "s.toml:2: session.online.save_ur: unknown key (did you mean 'save_url'?)");
  EXPECT_THROW_MSG(
      parse_session_protocol("[session.online]\ncompletion_url = \"example.org\"\n", "s.toml"),
      "s.toml:2: session.online.completion_url: must start with https:// or http://, not "
      "'example.org'");
  EXPECT_THROW_MSG(parse_session_protocol("[session.online]\nsave_url = 3\n", "s.toml"),
                   "s.toml:2: session.online.save_url: expected a string");
}

// The site's colours are the protocol's [render] colours, as the lab app draws them.
TEST_F(WebExport, ColoursComeFromTheProtocolsRenderTable) {
  std::ofstream(out_ / "colours.toml")
      << kSmallProtocol << "[render]\nbackground = \"#1A2b3C\"\nfigure = \"#ffeedd\"\n";
  natlab::experiment::WebExportOptions o;
  o.protocol = out_ / "colours.toml";
  o.stimuli = six();
  const nlohmann::json config = natlab::experiment::web_study_config(o);
  EXPECT_EQ(config["render"]["background"], "#1a2b3c");
  EXPECT_EQ(config["render"]["figure"], "#ffeedd");
  o.protocol = small_protocol();
  EXPECT_EQ(natlab::experiment::web_study_config(o)["render"]["background"], "#000000");
}

TEST_F(WebExport, WritesASelfContainedSite) {
  const fs::path site = out_.path / "site";
  auto r = run_natlab("export web " + small_protocol() + " --stimuli " + six() + " --out " +
                      site.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("6 stimuli, 12 rated trials and 1 practice per participant"),
            std::string::npos)
      << r.output;
  for (const char* f :
       {"index.html", "study-config.js", "natlab-study.js", "plugin-natlab-rating.js",
        "natlab-schedule.js", "natlab.css", "protocol.toml", "jspsych-8.2.3/jspsych.js",
        "jspsych-8.2.3/jspsych.css", "jspsych-8.2.3/plugin-preload.js",
        "jspsych-8.2.3/plugin-html-keyboard-response.js", "jspsych-8.2.3/plugin-call-function.js",
        "jspsych-8.2.3/LICENSE", "jspsych-8.2.3/README.md"})
    EXPECT_TRUE(fs::is_regular_file(site / f)) << f;
  int videos = 0;
  for (const auto& e : fs::directory_iterator(site / "stimuli"))
    videos += e.path().extension() == ".mp4";
  EXPECT_EQ(videos, 6);
  // No link to any outside server: no script, style, font or source map from http(s).
  for (const auto& e : fs::recursive_directory_iterator(site)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".html" && ext != ".js" && ext != ".css") continue;
    const std::string text = slurp(e.path().string());
    for (const char* link : {"src=\"http", "href=\"http", "url(http", "sourceMappingURL=http",
                             "import(\"http", "from \"http"})
      EXPECT_EQ(text.find(link), std::string::npos) << e.path() << " has " << link;
  }
  const std::string index = slurp((site / "index.html").string());
  EXPECT_EQ(index.find("{{"), std::string::npos) << index;
  EXPECT_EQ(index.find("jatos.js"), std::string::npos);
  // The session design, as the browser reads it.
  std::string config = slurp((site / "study-config.js").string());
  config = config.substr(config.find('{'), config.rfind('}') - config.find('{') + 1);
  auto c = nlohmann::json::parse(config);
  EXPECT_EQ(c["session"]["repetitions"], 2);
  EXPECT_EQ(c["session"]["plays_per_trial"], 2);
  EXPECT_EQ(c["session"]["seed"], 2017);
  EXPECT_EQ(c["session"]["scale"]["low_label"], "most likely artificial");
  EXPECT_EQ(c["save_url"], "/save");
  EXPECT_EQ(c["completion_url"], "https://app.prolific.com/submissions/complete?cc=TEST");
  EXPECT_EQ(c["stimuli"].size(), 6u);
  EXPECT_EQ(c["video_codec"].get<std::string>().rfind("avc1.", 0), 0u) << c["video_codec"];
  // In the manifest's order (the lab app's stimulus indices).
  auto m = nlohmann::json::parse(slurp(six() + "/manifest.json"));
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(c["stimuli"][i]["id"], m["stimuli"][i]["id"]);
  // The MP4s as natlab render wrote them, read without FFmpeg.
  auto info = natlab::experiment::probe_mp4(six() + "/" + m["stimuli"][0]["id"].get<std::string>() +
                                            ".mp4");
  EXPECT_EQ(info.width, 160);
  EXPECT_EQ(info.height, 90);
  EXPECT_EQ(info.frames, 240);
  EXPECT_NEAR(info.fps, 60, 0.01);
}

TEST_F(WebExport, RunsInNatlabItselfWithoutTheStudyAppsLibraries) {
  const fs::path site = out_.path / "site";
  for (const std::string& args :
       {std::string("export web --help"),
        "export web " + small_protocol() + " --stimuli " + six() + " --out " + site.string()}) {
    auto r = run_shell("env LD_DEBUG=libs " + std::string(NATLAB_BINARY) + " " + args);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("find library=libstdc++"), std::string::npos)
        << "LD_DEBUG had no effect";
    for (const char* lib : {"libtorch", "libavcodec", "libSDL2", "libEGL"})
      EXPECT_EQ(r.output.find(std::string("find library=") + lib), std::string::npos)
          << args << " loads " << lib;
  }
}

TEST_F(WebExport, JatosTargetWritesAStudyArchive) {
  if (!have("python3")) GTEST_SKIP() << "python3 is absent: the archive is not read back";
  const fs::path site = out_.path / "online";
  auto r = run_natlab("export web " + small_protocol() + " --stimuli " + six() + " --out " +
                      site.string() + " --target jatos");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("online.jzip"), std::string::npos) << r.output;
  EXPECT_NE(slurp((site / "index.html").string()).find("<script src=\"jatos.js\"></script>"),
            std::string::npos);
  auto list = run_shell(
      "python3 -c \"import zipfile,sys,json; z=zipfile.ZipFile(sys.argv[1]); n=z.namelist(); "
      "print(len(n)); "
      "j=[x for x in n if x.endswith('.jas')]; d=json.loads(z.read(j[0])); print(j[0], "
      "d['version'], d['data']['dirName'], "
      "d['data']['componentList'][0]['htmlFilePath'], d['data']['endRedirectUrl']); "
      "print(all(x.startswith(d['data']['dirName'] + '/') for x in n if x != j[0])); "
      "print(d['data']['dirName'] + '/index.html' in n, d['data']['dirName'] + "
      "'/jspsych-8.2.3/jspsych.js' in n)\" " +
      site.string() + ".jzip");
  ASSERT_EQ(list.exit_code, 0) << list.output;
  EXPECT_NE(list.output.find("natlab_webtest.jas 3 natlab_webtest index.html "
                             "https://app.prolific.com/submissions/complete?cc=TEST"),
            std::string::npos)
      << list.output;
  EXPECT_NE(list.output.find("True\nTrue True"), std::string::npos) << list.output;
  // Same inputs, same archive identity (JATOS recognises a re-import).
  auto again = run_natlab("export web " + small_protocol() + " --stimuli " + six() + " --out " +
                          (out_ / "again") + " --target jatos");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(slurp((site / "study-config.js").string()), slurp(out_ / "again/study-config.js"));
}

TEST_F(WebExport, BadInputIsAClearErrorAndWritesNothing) {
  const fs::path site = out_.path / "site";
  auto expect_error = [&](const std::string& args, const std::string& message,
                          const fs::path& out) {
    auto r = run_natlab("export web " + args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
    if (out != site || !fs::exists(site)) {
      EXPECT_TRUE(nothing_written(out)) << args;
    }
  };
  const std::string shipped = repo() + "/protocols/naturalness.toml";
  // A set that does not match the protocol.
  expect_error(shipped + " --stimuli " + six(),
               "the set has 2 Gen, 2 Orig, 2 Bln stimuli, but " + shipped +
                   " asks for 15 Gen, 15 Orig, 15 Bln",
               site);
  // Not a stimulus set.
  expect_error(small_protocol() + " --stimuli " + out_.path.string(),
               "not a stimulus set (no manifest.json", site);
  // Missing videos: the exact command that makes them.
  const fs::path novid = out_.path / "novideos";
  fs::create_directory(novid);
  for (const auto& e : fs::directory_iterator(six()))
    if (e.path().extension() != ".mp4") fs::copy_file(e.path(), novid / e.path().filename());
  expect_error(small_protocol() + " --stimuli " + novid.string(),
               "the online study shows the set's rendered videos, but 6 of 6 are missing", site);
  expect_error(small_protocol() + " --stimuli " + novid.string(),
               "make them with `natlab render " + novid.string() + "`", site);
  // A video cut off while it was written, and one that is not a video.
  const fs::path cut = out_.path / "cut";
  fs::copy(six(), cut);
  auto m = nlohmann::json::parse(slurp(six() + "/manifest.json"));
  const std::string first = m["stimuli"][0]["id"].get<std::string>() + ".mp4";
  fs::resize_file(cut / first, fs::file_size(cut / first) / 2);
  expect_error(small_protocol() + " --stimuli " + cut.string(),
               "stimulus '" + m["stimuli"][0]["id"].get<std::string>() + "': video", site);
  std::ofstream(cut / first, std::ios::trunc) << "not a video";
  expect_error(small_protocol() + " --stimuli " + cut.string(), "not an MP4 file", site);
  // A protocol with a typo, and one whose completion URL is not a URL.
  std::ofstream(out_ / "typo.toml") << kSmallProtocol << "confirm = true\n";
  expect_error(out_ / "typo.toml" + " --stimuli " + six(), "session.online.confirm: unknown key",
               site);
  // ...and one in the renderer's table: export checks the whole file, as `run` does.
  std::ofstream(out_ / "render-typo.toml") << kSmallProtocol << "[render]\nbone_widht = 6\n";
  expect_error(out_ / "render-typo.toml" + " --stimuli " + six(),
               out_ / "render-typo.toml" + ":19: render.bone_widht: unknown key", site);
  // An output folder that exists is never written into.
  fs::create_directory(site);
  std::ofstream(site / "keep.txt") << "mine";
  expect_error(small_protocol() + " --stimuli " + six(), "--out " + site.string() + " exists",
               site);
  EXPECT_EQ(slurp((site / "keep.txt").string()), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(site), fs::directory_iterator()), 1);
  // ...nor beside it a JATOS archive that exists.
  std::ofstream(out_ / "s2.jzip") << "old";
  expect_error(small_protocol() + " --stimuli " + six() + " --target jatos", "s2.jzip exists",
               out_.path / "s2");
  EXPECT_EQ(slurp(out_ / "s2.jzip"), "old");
}

// Three simulated participants take the exported study in headless chromium (the videos really
// play, at 8× in this test), their data reaches a server on 127.0.0.1, every one has all its
// trials in the schedule's order, natlab analyze reads them, and the rating screen looks as
// expected. About 30 s.
TEST_F(WebExport, ThreeSimulatedParticipantsInChromium) {
  if (const std::string why = browser_missing(); !why.empty()) GTEST_SKIP() << why;
  const fs::path site = out_.path / "site", data = out_.path / "data",
                 shot = out_.path / "rating.png";
  auto r = run_natlab("export web " + small_protocol() + " --stimuli " + six() + " --out " +
                      site.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> participants = {"p01", "p02", "5f1a2b3c4d5e6f7a8b9c0d1e"};
  auto run = run_browser(" --site " + site.string() + " --data " + data.string() +
                         " --participants p01,p02,5f1a2b3c4d5e6f7a8b9c0d1e --query "
                         "'sim_rate=8&sim_rt=150' --screenshot " +
                         shot.string() + " --timeout 100");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  auto m = nlohmann::json::parse(slurp(six() + "/manifest.json"));
  for (const auto& p : participants) {
    const std::string file = (data / ("natlab-webtest-" + p + "-session1.json")).string();
    ASSERT_TRUE(fs::exists(file)) << run.output;
    const auto rows = rating_rows(file, "main");
    const auto s = natlab::experiment::make_schedule(
        {6, 2, 1, 5}, natlab::experiment::participant_seed(2017, p, 1));
    ASSERT_EQ(rows.size(), s.trials.size()) << p;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& row = rows[i];
      const auto& want = m["stimuli"][static_cast<std::size_t>(s.trials[i].stimulus)];
      EXPECT_EQ(row["participant"], p);
      EXPECT_EQ(row["trial"], static_cast<int>(i) + 1);
      EXPECT_EQ(row["stimulus"], want["id"]) << p << " trial " << i + 1;
      EXPECT_EQ(row["category"], want["category"]);
      EXPECT_EQ(row["repetition"], s.trials[i].repetition);
      EXPECT_EQ(row["block"], s.trials[i].block);
      EXPECT_GE(row["rating"].get<int>(), 1);
      EXPECT_LE(row["rating"].get<int>(), 5);
      EXPECT_EQ(row["plays"], 2) << "each stimulus is played plays_per_trial times";
      EXPECT_GT(row["response_time_ms"].get<double>(), 0);
      EXPECT_TRUE(row["response_device"] == "key" || row["response_device"] == "mouse");
      EXPECT_TRUE(row["early_keys"].is_number_integer());
      // The browser's frame timing while the video played (2 plays of 240 frames at 8×: ~1 s).
      EXPECT_GT(row["frames_shown"].get<int>(), 20) << row.dump();
      EXPECT_GT(row["median_frame_interval_ms"].get<double>(), 0);
      EXPECT_GE(row["max_frame_interval_ms"].get<double>(),
                row["median_frame_interval_ms"].get<double>());
      EXPECT_EQ(row["screen_width"].is_number_integer(), true);
      EXPECT_EQ(row["window_width"], 480);
      EXPECT_EQ(row["window_height"], 270);
      EXPECT_EQ(row["source"], "online");
      EXPECT_EQ(row["schedule_seed"],
                std::to_string(natlab::experiment::participant_seed(2017, p, 1)));
    }
    EXPECT_EQ(rating_rows(file, "practice").size(), 1u);
  }
  // natlab analyze reads the jsPsych files directly.
  auto a = run_natlab("analyze " + data.string() + " --out " + (out_ / "report"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_NE(a.output.find("36 ratings, 3 participants, 3 levels of category"), std::string::npos)
      << a.output;

  // The rating screen, held for the screenshot on the first participant's first trial. The expected
  // image was made by this code and checked by eye; fonts and anti-aliasing may differ slightly
  // between machines, layout and colours may not.
  const Picture got = read_picture(shot.string()),
                want = read_picture(natlab::test::fixture("web/rating_screen_480x270.png"));
  ASSERT_EQ(got.width, 480);
  ASSERT_EQ(got.width, want.width);
  ASSERT_EQ(got.height, want.height);
  long ink = 0, mismatched = 0;
  for (std::size_t i = 0; i < got.ink.size(); ++i) {
    const int g = got.ink[i], w = want.ink[i];
    if (g > 3 * 64 || w > 3 * 64) ++ink;
    if (std::abs(g - w) > 3 * 96) ++mismatched;
  }
  ASSERT_GT(ink, 1000);
  EXPECT_LT(static_cast<double>(mismatched) / static_cast<double>(ink), 0.1)
      << mismatched << " of " << ink << " ink pixels differ";
}

// The shipped protocol's whole design in the browser: 135 rated trials in the schedule's order
// (jsPsych's data-only simulation: no video plays, the timeline and schedule are the real ones),
// sent as jsPsych's CSV, which natlab analyze reads together with JSON files and the lab app's TSV.
TEST_F(WebExport, TheShippedDesignInChromium) {
  if (const std::string why = browser_missing(); !why.empty()) GTEST_SKIP() << why;
  const fs::path site = out_.path / "site", data = out_.path / "data";
  auto r = run_natlab("export web " + *dir_ / "shipped.toml" + " --stimuli " + full() + " --out " +
                      site.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("45 stimuli, 135 rated trials and 3 practice per participant"),
            std::string::npos)
      << r.output;
  auto run =
      run_browser(" --site " + site.string() + " --data " + data.string() +
                  " --participants 01,02 --mode data-only --query data_format=csv --timeout 60");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string csv = (data / "natlab-naturalness-01-session1.csv").string();
  ASSERT_TRUE(fs::exists(csv)) << run.output;
  // The rows in order, read back as natlab analyze reads them: trial, stimulus.
  auto m = nlohmann::json::parse(slurp(full() + "/manifest.json"));
  const auto s = natlab::experiment::make_schedule(
      {45, 3, 3, 45}, natlab::experiment::participant_seed(2017, "01", 1));
  ASSERT_EQ(s.trials.size(), 135u);
  std::string order;
  for (const auto& t : s.trials)
    order += m["stimuli"][static_cast<std::size_t>(t.stimulus)]["id"].get<std::string>() + ",";
  auto got = run_shell(
      "python3 -c \"import csv,sys; r=[x for x in csv.DictReader(open(sys.argv[1])) if "
      "x['trial_type']=='natlab-rating' "
      "and x['phase']=='main']; print(len(r)); print(','.join(x['stimulus'] for x in r) + ',')\" " +
      csv);
  ASSERT_EQ(got.exit_code, 0) << got.output;
  EXPECT_EQ(got.output, "135\n" + order + "\n");
  // Lab and online data together: two lab participants' TSVs beside the two online CSVs.
  for (const char* p : {"L1", "L2"}) {
    std::ofstream lab(out_ / ("data/sub-" + std::string(p) + "_task-naturalness_beh.tsv"));
    lab << "participant\tsession\ttrial\tstimulus\tcategory\trepetition\trating\n";
    int trial = 0;
    for (const auto& st : m["stimuli"]) {
      ++trial;
      lab << p << "\t1\t" << trial << "\t" << st["id"].get<std::string>() << "\t"
          << st["category"].get<std::string>() << "\t1\t" << ((trial * 7 + p[1]) % 5 + 1) << "\n";
    }
  }
  auto a = run_natlab("analyze " + data.string() + " --out " + (out_ / "report"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_NE(a.output.find("360 ratings, 4 participants, 3 levels of category"), std::string::npos)
      << a.output;
  auto by_source =
      run_natlab("analyze " + data.string() + " --by source --out " + (out_ / "report-source"));
  ASSERT_EQ(by_source.exit_code, 0) << by_source.output;
  EXPECT_NE(by_source.output.find("lab: n = 90"), std::string::npos) << by_source.output;
  EXPECT_NE(by_source.output.find("online: n = 270"), std::string::npos) << by_source.output;
}

// The JATOS version in chromium, with a stand-in for JATOS's jatos.js (tests/web/jatos_stub.js):
// the data goes through jatos.submitResultData and the study run ends with jatos.endStudy.
TEST_F(WebExport, JatosVersionSavesThroughJatosJs) {
  if (const std::string why = browser_missing(); !why.empty()) GTEST_SKIP() << why;
  const fs::path site = out_.path / "study", data = out_.path / "data";
  auto r = run_natlab("export web " + small_protocol() + " --stimuli " + six() + " --out " +
                      site.string() + " --target jatos");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto run = run_browser(" --site " + site.string() + " --data " + data.string() +
                         " --participants j01 --mode data-only --jatos-stub " + repo() +
                         "/tests/web/jatos_stub.js --timeout 60");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("\"jatos_ended\": \"endStudy true\""), std::string::npos) << run.output;
  const std::string file = (data / "jatos-j01.json").string();
  ASSERT_TRUE(fs::exists(file)) << run.output;
  const auto rows = rating_rows(file, "main");
  ASSERT_EQ(rows.size(), 12u);
  EXPECT_EQ(rows[0]["target"], "jatos");
  EXPECT_EQ(rows[0]["participant"], "j01");
}

// A browser that cannot decode the videos stops with a clear message before any trial, saves
// nothing and goes nowhere (here: one MP4 of the site replaced by bytes that are not a video).
TEST_F(WebExport, AVideoTheBrowserCannotPlayStopsTheStudyBeforeAnyTrial) {
  if (const std::string why = browser_missing(); !why.empty()) GTEST_SKIP() << why;
  const fs::path site = out_.path / "site", data = out_.path / "data";
  auto r = run_natlab("export web " + small_protocol() + " --stimuli " + six() + " --out " +
                      site.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path video = *fs::directory_iterator(site / "stimuli");
  std::ofstream(video, std::ios::trunc) << std::string(4096, 'x');
  auto run = run_browser(" --site " + site.string() + " --data " + data.string() +
                         " --participants b01 --timeout 30");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("\"finished\": \"stopped\""), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("This browser cannot play the study's videos"), std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(data) && !fs::is_empty(data)) << "nothing is saved";
}
