// Whole sessions of the study app, run by the simulated participant under SDL's offscreen
// video driver: what lands on disk, resuming after a kill, write errors, the rating screen.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "experiment/data_log.hpp"
#include "motion/motion_io.hpp"
#include "stimuli/gl_context.hpp"
#include "stimuli/video.hpp"
#include "test_support.hpp"

using natlab::test::run_natlab;

namespace {

std::string repo() { return std::string(NATLAB_TEST_DATA) + "/../.."; }

// Rows of a TSV as maps column → value.
std::vector<std::map<std::string, std::string>> read_tsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream ss(line);
    for (std::string c; std::getline(ss, c, '\t');) cells.push_back(c);
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

// [stimuli.*] counts that match the categories of these manifest entries (a protocol for a small set).
std::string counts_toml(const nlohmann::json& stimuli) {
  std::map<std::string, int> n{{"Gen", 0}, {"Orig", 0}, {"Bln", 0}};
  for (const auto& s : stimuli) n[s["category"].get<std::string>()]++;
  return "\n[stimuli.gen]\ncount = " + std::to_string(n["Gen"]) +
         "\n[stimuli.orig]\ncount = " + std::to_string(n["Orig"]) +
         "\n[stimuli.bln]\ncount = " + std::to_string(n["Bln"]) + "\n";
}

class StudyApp : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("SDL_VIDEODRIVER", "offscreen", 1);
    stimuli_ = new natlab::test::TempDir();
    auto r = run_natlab("stimuli build " + repo() + "/protocols/naturalness.toml --out " +
                        stimuli_->path.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete stimuli_; }

  std::string run(const std::string& protocol, const std::string& participant,
                  const std::string& extra, int* code = nullptr,
                  const std::string& size = "160x90") {
    auto r = run_natlab("run " + protocol + " --stimuli " + stimuli_->path.string() +
                        " --participant " + participant + " --data " + data_.path.string() +
                        " --windowed --size " + size + " " + extra + " </dev/null");
    if (code) *code = r.exit_code;
    return r.output;
  }
  std::string ratings(const std::string& p) {
    return natlab::experiment::participant_paths(data_.path.string(), p).ratings;
  }
  std::string short_protocol() { return natlab::test::fixture("experiment/short.toml"); }

  static natlab::test::TempDir* stimuli_;
  natlab::test::TempDir data_;
};
natlab::test::TempDir* StudyApp::stimuli_ = nullptr;

}  // namespace

TEST_F(StudyApp, SimulatedThesisSessionWrites135RatingsOfEveryStimulusThreeTimes) {
  int code = -1;
  std::string out = run(repo() + "/protocols/naturalness.toml", "01", "--simulate 1 --fast", &code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("complete, 135 of 135 trials rated"), std::string::npos) << out;
  auto rows = read_tsv(ratings("01"));
  ASSERT_EQ(rows.size(), 135u);
  std::map<std::string, int> per_stimulus;
  std::map<std::string, int> per_category;
  int early = 0, keypad = 0, mouse = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    EXPECT_EQ(r.at("trial"), std::to_string(i + 1));
    EXPECT_EQ(r.at("participant"), "01");
    EXPECT_EQ(r.at("session"), "1");
    per_stimulus[r.at("stimulus")]++;
    per_category[r.at("category")]++;
    EXPECT_EQ(r.at("repetition"), std::to_string(per_stimulus[r.at("stimulus")]));
    int rating = std::stoi(r.at("rating"));
    EXPECT_GE(rating, 1);
    EXPECT_LE(rating, 5);
    EXPECT_EQ(r.at("frames_shown"),
              "480");  // 2 plays × 240 frames, each refresh one frame at 60 Hz
    EXPECT_EQ(r.at("vsync"), "0");
    EXPECT_TRUE(r.at("response_device") == "key" || r.at("response_device") == "mouse");
    early += std::stoi(r.at("early_keys"));
    keypad += r.at("response_key").rfind("KP_", 0) == 0;
    mouse += r.at("response_device") == "mouse";
    if (i > 0) {
      EXPECT_NE(r.at("stimulus"), rows[i - 1].at("stimulus")) << "trial " << i + 1;
    }
  }
  // The simulated participant uses the top row, the keypad and the mouse, and sometimes
  // presses a key while the stimulus plays: those are counted, and the rating still comes after.
  EXPECT_GT(early, 0);
  EXPECT_GT(keypad, 0);
  EXPECT_GT(mouse, 0);
  EXPECT_EQ(per_stimulus.size(), 45u);
  for (auto& [s, n] : per_stimulus) EXPECT_EQ(n, 3) << s;
  EXPECT_EQ(per_category["Gen"], 45);
  EXPECT_EQ(per_category["Orig"], 45);
  EXPECT_EQ(per_category["Bln"], 45);

  auto paths = natlab::experiment::participant_paths(data_.path.string(), "01");
  auto session = natlab::experiment::read_json(paths.session_json(1));
  EXPECT_EQ(session["status"], "complete");
  EXPECT_EQ(session["format"], "natlab-session");
  EXPECT_NE(session["protocol"].get<std::string>().find("[stimuli.gen]"), std::string::npos);
  EXPECT_EQ(session["schedule"]["trials"].size(), 135u);
  EXPECT_FALSE(session["display"]["vsync"].get<bool>());
  auto sidecar = natlab::experiment::read_json(paths.sidecar);
  EXPECT_EQ(sidecar["rating"]["Levels"]["1"], "most likely artificial");
  EXPECT_TRUE(std::filesystem::exists(paths.events(1)));
}

TEST_F(StudyApp, KilledSessionResumesWithExactlyTheRemainingTrials) {
  std::string cmd = std::string(NATLAB_BINARY) + " run " + short_protocol() + " --stimuli " +
                    stimuli_->path.string() + " --participant 07 --data " + data_.path.string() +
                    " --windowed --size 160x90 --simulate 5 --fast";
  pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it hard once a handful of ratings are on disk.
  for (int i = 0; i < 600; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (std::filesystem::exists(ratings("07")) && read_tsv(ratings("07")).size() >= 7) break;
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  std::size_t before = read_tsv(ratings("07")).size();
  ASSERT_GE(before, 7u);
  ASSERT_LT(before, 45u) << "the session ended before it could be killed";

  int code = -1;
  std::string refused = run(short_protocol(), "07", "--simulate 5 --fast", &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(refused.find("has an unfinished session 1 (" + std::to_string(before) +
                         " of 45 trials rated): run again with --resume"),
            std::string::npos)
      << refused;

  std::string out = run(short_protocol(), "07", "--simulate 5 --fast --resume", &code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("(resumed): complete, 45 of 45 trials rated (" + std::to_string(45 - before) +
                     " now)"),
            std::string::npos)
      << out;
  auto rows = read_tsv(ratings("07"));
  ASSERT_EQ(rows.size(), 45u);
  std::set<std::string> stimuli;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("trial"), std::to_string(i + 1));
    EXPECT_TRUE(stimuli.insert(rows[i].at("stimulus")).second)
        << "stimulus rated twice: " << rows[i].at("stimulus");
  }
  // The order is the one the session started with.
  auto paths = natlab::experiment::participant_paths(data_.path.string(), "07");
  auto session = natlab::experiment::read_json(paths.session_json(1));
  for (std::size_t i = 0; i < rows.size(); ++i)
    EXPECT_EQ(session["schedule"]["trials"][i][2], rows[i].at("stimulus"));
  EXPECT_EQ(session["resumes"].size(), 1u);
}

TEST_F(StudyApp, EndedSessionIsKeptAndANewSessionNeverOverwritesIt) {
  int code = -1;
  std::string out = run(short_protocol(), "03", "--simulate 2 --fast --stop-after 4", &code);
  EXPECT_EQ(code, 3) << out;
  EXPECT_NE(out.find("aborted, 4 of 45 trials rated"), std::string::npos) << out;
  out = run(short_protocol(), "03", "--simulate 2 --fast --new-session --stop-after 2", &code);
  EXPECT_EQ(code, 3) << out;
  EXPECT_NE(out.find("session 2 of participant 03"), std::string::npos) << out;
  auto rows = read_tsv(ratings("03"));
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[3].at("session"), "1");
  EXPECT_EQ(rows[4].at("session"), "2");
  EXPECT_EQ(rows[4].at("trial"), "1");
}

TEST_F(StudyApp, FullDiskStopsTheSessionAndKeepsEveryEarlierRating) {
  // A file-size limit makes writes fail like a full disk (EFBIG instead of ENOSPC).
  auto r = run_natlab("run " + short_protocol() + " --stimuli " + stimuli_->path.string() +
                      " --participant 09 --data " + data_.path.string() +
                      " --windowed --size 160x90 --simulate 3 --fast </dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string sh = "ulimit -f 600; exec " + std::string(NATLAB_BINARY) + " run " +
                   short_protocol() + " --stimuli " + stimuli_->path.string() +
                   " --participant 10 --data " + data_.path.string() +
                   " --windowed --size 160x90 --simulate 3 --fast </dev/null 2>&1";
  FILE* p = popen(("bash -c '" + sh + "'").c_str(), "r");
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) out += buf;
  int status = pclose(p);
  EXPECT_EQ(WEXITSTATUS(status), 1) << out;
  EXPECT_NE(out.find("could not be written"), std::string::npos) << out;
  EXPECT_NE(out.find("File too large"), std::string::npos) << out;
  auto rows = read_tsv(ratings("10"));
  EXPECT_GT(rows.size(), 0u);
  EXPECT_LT(rows.size(), 45u);
  // The summary counts what is on disk, and the session JSON says why it stopped.
  EXPECT_NE(out.find("write-error, " + std::to_string(rows.size()) + " of 45 trials rated (" +
                     std::to_string(rows.size()) + " now)"),
            std::string::npos)
      << out;
  auto session = natlab::experiment::read_json(
      natlab::experiment::participant_paths(data_.path.string(), "10").session_json(1));
  EXPECT_EQ(session["status"], "write-error");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("trial"), std::to_string(i + 1));
    EXPECT_EQ(rows[i].size(), 20u) << "half-written row";
  }
}

TEST_F(StudyApp, RatingScreenLooksAsExpected) {
  natlab::test::TempDir shots;
  int code = -1;
  std::string out = run(short_protocol(), "11",
                        "--simulate 4 --fast --stop-after 1 --screenshots " + shots.path.string(),
                        &code, "480x270");
  ASSERT_EQ(code, 3) << out;
  // The expected image was made by this code and checked by eye (docs/study-app.md shows it);
  // fonts and anti-aliasing may differ slightly between machines, layout and colours may not.
  natlab::Image got = natlab::read_png(shots / "rating.png");
  natlab::Image want =
      natlab::read_png(natlab::test::fixture("experiment/rating_screen_480x270.png"));
  ASSERT_EQ(got.width, want.width);
  ASSERT_EQ(got.height, want.height);
  // Of the pixels with ink in either image, how many disagree clearly? A blank screen, a moved
  // scale or missing text gives nearly 1; the same screen gives nearly 0.
  long ink = 0, mismatched = 0;
  for (std::size_t i = 0; i < got.rgba.size(); i += 4) {
    int g = got.rgba[i] + got.rgba[i + 1] + got.rgba[i + 2],
        w = want.rgba[i] + want.rgba[i + 1] + want.rgba[i + 2];
    if (g > 3 * 64 || w > 3 * 64) ++ink;
    if (std::abs(g - w) > 3 * 96) ++mismatched;
  }
  ASSERT_GT(ink, 1000);
  EXPECT_LT(static_cast<double>(mismatched) / static_cast<double>(ink), 0.1)
      << mismatched << " of " << ink << " ink pixels differ";
}

TEST_F(StudyApp, BadInputIsAClearErrorBeforeAnythingStarts) {
  natlab::test::TempDir dir;
  std::ofstream(dir / "typo.toml") << "[session]\nrepetitons = 3\n";
  int code = -1;
  std::string out = run(dir / "typo.toml", "01", "--simulate 1 --fast", &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(out.find(dir / "typo.toml" + ":2: session.repetitons: unknown key"), std::string::npos)
      << out;
  out = run(short_protocol(), "../x", "--simulate 1 --fast", &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(out.find("must be letters and digits only"), std::string::npos) << out;
  auto missing = run_natlab("run " + short_protocol() + " --stimuli " + (dir / "nothing") +
                            " --participant 01 --data " + (dir / "d"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("not a stimulus set (no manifest.json"), std::string::npos)
      << missing.output;
}

TEST_F(StudyApp, PresentsRenderedVideosDecodedBeforeEachTrial) {
  // A three-stimulus set with small videos.
  natlab::test::TempDir dir;
  auto manifest = natlab::experiment::read_json(stimuli_->path.string() + "/manifest.json");
  nlohmann::json small = manifest;
  small["stimuli"] = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    small["stimuli"].push_back(manifest["stimuli"][i]);
    std::string file = manifest["stimuli"][i]["file"];
    std::filesystem::copy_file(stimuli_->path / file, dir.path / file);
  }
  std::ofstream(dir / "manifest.json") << small.dump(1);
  std::ofstream(dir / "video.toml")
      << "[render]\nwidth = 160\nheight = 90\n\n[session]\npresent = \"video\"\nrepetitions = 1\n"
         "plays_per_trial = 1\npractice_trials = 0\nfixation_ms = 0\ninter_trial_interval_ms = 0\n"
      << counts_toml(small["stimuli"]);
  auto missing = run_natlab("run " + (dir / "video.toml") + " --stimuli " + dir.path.string() +
                            " --participant 12 --data " + data_.path.string() +
                            " --windowed --size 160x90 --simulate 1 --fast </dev/null");
  int code = missing.exit_code;
  std::string out = missing.output;
  EXPECT_EQ(code, 1);
  EXPECT_NE(
      out.find(
          "the protocol presents videos, but these are missing (make them with `natlab render`)"),
      std::string::npos)
      << out;

  auto rendered = run_natlab("render " + dir.path.string() + " --protocol " + (dir / "video.toml"));
  ASSERT_EQ(rendered.exit_code, 0) << rendered.output;
  natlab::test::TempDir data;
  auto r = run_natlab("run " + (dir / "video.toml") + " --stimuli " + dir.path.string() +
                      " --participant 12 --data " + data.path.string() +
                      " --windowed --size 320x180 --simulate 1 --fast </dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto rows = read_tsv(natlab::experiment::participant_paths(data.path.string(), "12").ratings);
  ASSERT_EQ(rows.size(), 3u);
  for (const auto& row : rows)
    EXPECT_EQ(row.at("frames_shown"), "240");  // one video frame per refresh

  // Frames are held compactly (Y'CbCr 4:2:0, or luma alone for a grey picture: at most
  // 1.5 bytes a pixel, not RGBA's 4), and shown in the colours of the live drawing.
  natlab::DecodedVideo v =
      natlab::decode_video(dir / (small["stimuli"][0]["id"].get<std::string>() + ".mp4"));
  ASSERT_EQ(v.frames.size(), 240u);
  EXPECT_LE(v.bytes(), static_cast<std::size_t>(160 * 90 * 3 / 2) * 240);
  natlab::test::TempDir video_shots, live_shots, data2, data3;
  for (auto [shots, data_dir, toml] : {std::tuple{&video_shots, &data2, std::string("video.toml")},
                                       std::tuple{&live_shots, &data3, std::string("live.toml")}}) {
    if (toml == "live.toml") {
      std::ifstream in(dir / "video.toml");
      std::string text((std::istreambuf_iterator<char>(in)), {});
      text.replace(text.find("present = \"video\""), 17, "present = \"live\"");
      std::ofstream(dir / "live.toml") << text;
    }
    auto shot =
        run_natlab("run " + (dir / toml) + " --stimuli " + dir.path.string() +
                   " --participant 12 --data " + data_dir->path.string() +
                   " --windowed --size 160x90 --simulate 1 --fast --stop-after 1 --screenshots " +
                   shots->path.string() + " </dev/null");
    ASSERT_EQ(shot.exit_code, 3) << shot.output;
  }
  natlab::Image got = natlab::read_png(video_shots / "stimulus.png"),
                want = natlab::read_png(live_shots / "stimulus.png");
  ASSERT_EQ(got.rgba.size(), want.rgba.size());
  long ink = 0, mismatched = 0;
  for (std::size_t i = 0; i < got.rgba.size(); i += 4) {
    int g = got.rgba[i] + got.rgba[i + 1] + got.rgba[i + 2],
        w = want.rgba[i] + want.rgba[i + 1] + want.rgba[i + 2];
    if (g > 3 * 64 || w > 3 * 64) ++ink;
    if (std::abs(g - w) > 3 * 96) ++mismatched;
  }
  ASSERT_GT(ink, 50);
  EXPECT_LT(static_cast<double>(mismatched) / static_cast<double>(ink), 0.15)
      << mismatched << " of " << ink << " ink pixels differ";
}

// ---- Nothing a researcher does by mistake corrupts a session ---------------------

namespace {

// A stimulus set with the first n stimuli of the suite's set (a session of n trials); returns
// the path of a protocol for it (to/protocol.toml: the short protocol, with the set's counts).
std::string copy_small_set(const std::filesystem::path& from, const std::filesystem::path& to,
                           int n) {
  auto manifest = natlab::experiment::read_json((from / "manifest.json").string());
  nlohmann::json small = manifest;
  small["stimuli"] = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    small["stimuli"].push_back(manifest["stimuli"][i]);
    std::string file = manifest["stimuli"][i]["file"];
    std::filesystem::copy_file(from / file, to / file);
  }
  std::ofstream(to / "manifest.json") << small.dump(1);
  std::ifstream in(natlab::test::fixture("experiment/short.toml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(to / "protocol.toml") << text << counts_toml(small["stimuli"]);
  return (to / "protocol.toml").string();
}

pid_t start(const std::string& cmd) {
  pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " </dev/null >/dev/null 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int exit_code_of(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

}  // namespace

TEST_F(StudyApp, SecondProcessForTheSameParticipantIsLockedOutAndSignalsEndTheSessionCleanly) {
  const std::string base = std::string(NATLAB_BINARY) + " run " + short_protocol() + " --stimuli " +
                           stimuli_->path.string() + " --data " + data_.path.string() +
                           " --windowed --size 160x90 --simulate 5 --fast --participant ";
  // Each signal ends a session as "aborted", with its JSON written; the one holding the lock is
  // stopped (SIGSTOP) while a second process tries the same participant.
  int n = 20;
  for (int sig : {SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGINT}) {
    const std::string id = std::to_string(++n);
    pid_t pid = start(base + id);
    for (int i = 0; i < 600; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (std::filesystem::exists(ratings(id)) && read_tsv(ratings(id)).size() >= 3) break;
    }
    kill(pid, SIGSTOP);
    const std::size_t before = read_tsv(ratings(id)).size();
    ASSERT_LT(before, 45u) << "the session ended before it could be stopped";
    if (sig == SIGTERM) {
      int code = -1;
      std::string out = run(short_protocol(), id, "--simulate 5 --fast --resume", &code);
      EXPECT_EQ(code, 1);
      EXPECT_NE(out.find("this participant's data is in use by another natlab run (pid " +
                         std::to_string(pid)),
                std::string::npos)
          << out;
      EXPECT_EQ(read_tsv(ratings(id)).size(), before)
          << "the second process wrote into the first one's file";
    }
    kill(pid, sig);
    kill(pid, SIGCONT);
    EXPECT_EQ(exit_code_of(pid), 3) << "signal " << sig;
    auto session = natlab::experiment::read_json(
        natlab::experiment::participant_paths(data_.path.string(), id).session_json(1));
    EXPECT_EQ(session["status"], "aborted") << "signal " << sig;
    EXPECT_NE(session["message"].get<std::string>().find("ended by SIG"), std::string::npos)
        << session.dump();
  }
  // The SIGTERM'd session resumes and completes with every trial once.
  int code = -1;
  std::string out = run(short_protocol(), "21", "--simulate 5 --fast --resume", &code);
  ASSERT_EQ(code, 0) << out;
  auto rows = read_tsv(ratings("21"));
  ASSERT_EQ(rows.size(), 45u);
  std::set<std::string> seen;
  for (const auto& r : rows) EXPECT_TRUE(seen.insert(r.at("stimulus")).second);
}

TEST_F(StudyApp, SessionWithEveryTrialRatedIsCompleteAndItsParticipantIsNotReusedSilently) {
  // Killed on the end screen: a one-trial set at real speed, SIGKILL once its rating is on disk.
  natlab::test::TempDir set;
  const std::string small_protocol = copy_small_set(stimuli_->path, set.path, 1);
  const std::string one = std::string(NATLAB_BINARY) + " run " + small_protocol + " --stimuli " +
                          set.path.string() + " --data " + data_.path.string() +
                          " --windowed --size 160x90 --simulate 2 --participant 31";
  pid_t pid = start(one);
  for (int i = 0; i < 1500; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (std::filesystem::exists(ratings("31")) && read_tsv(ratings("31")).size() >= 1) break;
  }
  std::this_thread::sleep_for(
      std::chrono::milliseconds(100));  // the end screen waits 0.3-0.8 s for SPACE
  kill(pid, SIGKILL);
  exit_code_of(pid);
  ASSERT_EQ(read_tsv(ratings("31")).size(), 1u);
  auto paths = natlab::experiment::participant_paths(data_.path.string(), "31");
  EXPECT_EQ(natlab::experiment::read_json(paths.session_json(1))["status"], "complete");
  auto r = run_natlab(
      "run " + small_protocol + " --stimuli " + set.path.string() + " --data " +
      data_.path.string() +
      " --participant 31 --windowed --size 160x90 --simulate 2 --fast --resume </dev/null");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("participant 31 has no unfinished session to resume"), std::string::npos)
      << r.output;

  // Ending right after the last rating (as Escape + Y would) is complete too, exit 0.
  int code = -1;
  std::string out = run(short_protocol(), "32", "--simulate 2 --fast --stop-after 45", &code);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("complete, 45 of 45 trials rated"), std::string::npos) << out;
  // Reusing a finished participant's label needs --new-session (a simulated run cannot be asked).
  out = run(short_protocol(), "32", "--simulate 2 --fast", &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(out.find("participant 32 has already completed session 1: run with --new-session to "
                     "start session 2"),
            std::string::npos)
      << out;
  EXPECT_EQ(read_tsv(ratings("32")).size(), 45u);
  out = run(short_protocol(), "32", "--simulate 2 --fast --new-session --stop-after 1", &code);
  EXPECT_NE(out.find("session 2 of participant 32"), std::string::npos) << out;
}

TEST_F(StudyApp, ResumingWithAnEditedProtocolIsRefusedWithTheDifference) {
  int code = -1;
  std::string out = run(short_protocol(), "33", "--simulate 3 --fast --stop-after 4", &code);
  ASSERT_EQ(code, 3) << out;
  natlab::test::TempDir dir;
  std::string text = read_text(short_protocol());
  text.replace(text.find("fixation_ms = 50"), 16, "fixation_ms = 500");
  std::ofstream(dir / "edited.toml") << text;
  out = run(dir / "edited.toml", "33", "--simulate 3 --fast --resume", &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(out.find("differs from the protocol it started with"), std::string::npos) << out;
  EXPECT_NE(out.find(": 'fixation_ms = 50' when the session started, now 'fixation_ms = 500'"),
            std::string::npos)
      << out;
  EXPECT_EQ(read_tsv(ratings("33")).size(), 4u);
  out = run(short_protocol(), "33", "--simulate 3 --fast --resume", &code);
  EXPECT_EQ(code, 0) << out;
}

TEST_F(StudyApp, TornRowsAndTornEventLinesAreRepairedAndTheTrialAskedAgain) {
  int code = -1;
  std::string out = run(short_protocol(), "34", "--simulate 4 --fast --stop-after 6", &code);
  ASSERT_EQ(code, 3) << out;
  // Trial 3's row cut short in the middle of the file, and a torn last line in the event log.
  auto paths = natlab::experiment::participant_paths(data_.path.string(), "34");
  std::string text = read_text(paths.ratings);
  std::size_t row3 = 0;
  for (int i = 0; i < 3; ++i) row3 = text.find('\n', row3) + 1;
  const std::size_t end3 = text.find('\n', row3);
  text.replace(row3, end3 - row3, text.substr(row3, 20));
  std::ofstream(paths.ratings, std::ios::trunc) << text;
  std::ofstream(paths.events(1), std::ios::app) << "12.5\tfli";
  out = run(short_protocol(), "34", "--simulate 4 --fast --resume", &code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("warning: " + paths.ratings + ":4: "), std::string::npos) << out;
  EXPECT_NE(out.find("not a whole row; its trial counts as not rated"), std::string::npos) << out;
  std::set<std::string> trials;
  for (const auto& r : read_tsv(paths.ratings))
    if (r.size() == 20) {
      EXPECT_TRUE(trials.insert(r.at("trial")).second) << "trial " << r.at("trial") << " twice";
    }
  EXPECT_EQ(trials.size(), 45u);
  EXPECT_TRUE(trials.count("3"));
  std::ifstream events(paths.events(1));
  for (std::string line; std::getline(events, line);)
    EXPECT_EQ(std::count(line.begin(), line.end(), '\t'), 3) << "glued or torn line: " << line;
}

TEST_F(StudyApp, TwoProcessesStartedTogetherForOneParticipantRunOneSession) {
  // Two `--resume` runs at once turned 240 trials into 403 rows, both "complete".
  const std::string cmd = std::string(NATLAB_BINARY) + " run " + short_protocol() + " --stimuli " +
                          stimuli_->path.string() + " --data " + data_.path.string() +
                          " --windowed --size 160x90 --simulate 6 --fast --participant 41";
  pid_t a = start(cmd), b = start(cmd);
  const int ca = exit_code_of(a), cb = exit_code_of(b);
  EXPECT_TRUE((ca == 0 && cb == 1) || (ca == 1 && cb == 0)) << ca << " " << cb;
  auto rows = read_tsv(ratings("41"));
  ASSERT_EQ(rows.size(), 45u);
  std::set<std::string> seen;
  for (const auto& r : rows) EXPECT_TRUE(seen.insert(r.at("session") + "/" + r.at("trial")).second);
}

// ---- The set is checked before the first trial; text fits the screen --------

TEST_F(StudyApp, SetThatIsNotTheProtocolsIsRefusedBeforeTheWindowOpens) {
  auto manifest = natlab::experiment::read_json(stimuli_->path.string() + "/manifest.json");
  // 2 stimuli of each category where the protocol asks for 15.
  natlab::test::TempDir two;
  nlohmann::json small = manifest;
  small["stimuli"] = nlohmann::json::array();
  std::map<std::string, int> n;
  for (const auto& e : manifest["stimuli"])
    if (n[e["category"].get<std::string>()]++ < 2) {
      small["stimuli"].push_back(e);
      std::filesystem::copy_file(stimuli_->path / e["file"].get<std::string>(),
                                 two.path / e["file"].get<std::string>());
    }
  std::ofstream(two / "manifest.json") << small.dump(1);
  auto r = run_natlab("run " + short_protocol() + " --stimuli " + two.path.string() +
                      " --participant 51 --data " + data_.path.string() +
                      " --windowed --size 160x90 --simulate 1 --fast </dev/null");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("the set has 2 Gen, 2 Orig, 2 Bln stimuli, but " + short_protocol() +
                          " asks for 15 Gen, 15 Orig, 15 Bln"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(ratings("51"))) << "it started anyway";

  // A stimulus of 100 frames (the protocol's are 240), in a set whose counts the protocol gives.
  natlab::test::TempDir one;
  const std::string protocol = copy_small_set(stimuli_->path, one.path, 1);
  const std::string id = manifest["stimuli"][0]["id"],
                    file = (one.path / manifest["stimuli"][0]["file"].get<std::string>()).string();
  natlab::Motion m = natlab::load_motion_npy(file);
  m.frames = 100;
  m.xyz.resize(static_cast<std::size_t>(100) * m.joints * 3);
  natlab::save_motion_npy(file, m);
  auto run_one = [&] {
    return run_natlab("run " + protocol + " --stimuli " + one.path.string() +
                      " --participant 52 --data " + data_.path.string() +
                      " --windowed --size 160x90 --simulate 1 --fast </dev/null");
  };
  r = run_one();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("stimulus '" + id + "' (" + file + ") has 100 frames, but " + protocol +
                          " asks for 240 ([stimuli] frames)"),
            std::string::npos)
      << r.output;
  // A manifest of another version, or of another frame rate.
  std::filesystem::copy_file(stimuli_->path / manifest["stimuli"][0]["file"].get<std::string>(),
                             file, std::filesystem::copy_options::overwrite_existing);
  auto one_manifest = natlab::experiment::read_json(one / "manifest.json");
  one_manifest["version"] = 2;
  std::ofstream(one / "manifest.json") << one_manifest.dump(1);
  r = run_one();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("manifest.json: stimulus set version 2, but this natlab reads version 1"),
            std::string::npos)
      << r.output;
  one_manifest["version"] = 1;
  one_manifest["fps"] = 30;
  std::ofstream(one / "manifest.json") << one_manifest.dump(1);
  r = run_one();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("manifest.json: the set is at 30 fps, but " + protocol +
                          " asks for 60 ([stimuli] fps)"),
            std::string::npos)
      << r.output;
  one_manifest["fps"] = 60;
  std::ofstream(one / "manifest.json") << one_manifest.dump(1);
  r = run_one();
  EXPECT_EQ(r.exit_code, 0) << r.output;  // the protocol's own set runs
}

TEST_F(StudyApp, CorruptOrWrongVideosAreFoundBeforeTheWindowOpens) {
  natlab::test::TempDir dir;
  copy_small_set(stimuli_->path, dir.path, 2);
  auto manifest = natlab::experiment::read_json(dir / "manifest.json");
  std::ofstream(dir / "video.toml") << "[render]\nwidth = 160\nheight = 90\npreset = "
                                       "\"ultrafast\"\n\n[session]\npresent = \"video\"\n"
                                       "repetitions = 1\nplays_per_trial = 1\npractice_trials = 0\n"
                                    << counts_toml(manifest["stimuli"]);
  auto rendered = run_natlab("render " + dir.path.string() + " --protocol " + (dir / "video.toml"));
  ASSERT_EQ(rendered.exit_code, 0) << rendered.output;
  const std::string second = dir / (manifest["stimuli"][1]["id"].get<std::string>() + ".mp4");
  auto run_it = [&](const std::string& participant) {
    return run_natlab("run " + (dir / "video.toml") + " --stimuli " + dir.path.string() +
                      " --participant " + participant + " --data " + data_.path.string() +
                      " --windowed --size 160x90 --simulate 1 --fast </dev/null");
  };
  // Cut short: fewer frames than the motion.
  const auto size = std::filesystem::file_size(second);
  std::filesystem::resize_file(second, size / 2);
  auto r = run_it("53");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("video " + second), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("frames, but its motion has 240"), std::string::npos) << r.output;
  EXPECT_EQ(read_tsv(ratings("53")).size(), 0u) << "a trial ran";
  // Not a video at all.
  std::ofstream(second, std::ios::trunc) << "not an mp4";
  r = run_it("54");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("stimulus '" + manifest["stimuli"][1]["id"].get<std::string>() +
                          "': video " + second + " cannot be played"),
            std::string::npos)
      << r.output;
}

namespace {

// An instruction page of about `n` characters of capitals (wide glyphs: one such line is wider
// than the largest texture a GL driver takes).
std::string long_page(std::size_t n) {
  const char* words[] = {"PLEASE", "WATCH", "EACH",    "FIGURE", "MOVE", "AND",
                         "RATE",   "HOW",   "NATURAL", "IT",     "LOOKS"};
  std::string s;
  for (std::size_t i = 0; s.size() < n; ++i)
    s += std::string(s.empty() ? "" : " ") + words[i % std::size(words)];
  return s.substr(0, n);
}

}  // namespace

TEST_F(StudyApp, LongInstructionPagesAreWrappedToTheScreen) {
  natlab::test::TempDir dir;
  std::ofstream(dir / "long.toml")
      << "[session]\nrepetitions = 1\nplays_per_trial = 1\npractice_trials = 0\nfixation_ms = 0\n"
         "inter_trial_interval_ms = 0\ninstructions = [\""
      << long_page(800) << "\"]\n";
  int n = 55;
  for (const std::string size : {"1920x1080", "160x90"}) {
    natlab::test::TempDir shots;
    int code = -1;
    std::string out =
        run(dir / "long.toml", std::to_string(++n),
            "--simulate 1 --fast --stop-after 1 --screenshots " + shots.path.string(), &code, size);
    ASSERT_EQ(code, 3) << size << ": " << out;
    natlab::Image page = natlab::read_png(shots / "instructions.png");
    // Ink (text) in some rows, several lines of it, and never in the outermost columns.
    int ink_rows = 0, edge_ink = 0;
    for (int y = 0; y < page.height; ++y) {
      bool ink = false;
      for (int x = 0; x < page.width; ++x) {
        const std::uint8_t* p = &page.rgba[(static_cast<std::size_t>(y) * page.width + x) * 4];
        if (p[0] + p[1] + p[2] > 3 * 64) {
          ink = true;
          if (x < 2 || x >= page.width - 2) ++edge_ink;
        }
      }
      ink_rows += ink;
    }
    EXPECT_EQ(edge_ink, 0) << size << ": text touches the left or right edge";
    EXPECT_GT(ink_rows, page.height / 5) << size << ": the page is not wrapped onto several lines";
  }
  // A page that cannot fit even at a smaller size is an error before the window opens.
  std::ofstream(dir / "huge.toml")
      << "[session]\ninstructions = [\"" << long_page(20000) << "\"]\n";
  int code = -1;
  std::string out = run(dir / "huge.toml", "58", "--simulate 1 --fast", &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(out.find("instruction page 1 (20000 characters) does not fit on a 160x90 screen"),
            std::string::npos)
      << out;
}

TEST_F(StudyApp, NoVisibleWindowAndNoSimulatedParticipantIsAnError) {
  // Under the offscreen driver nobody can see the window: it used to wait for keys forever.
  auto r = natlab::test::run_shell("timeout 60 " + std::string(NATLAB_BINARY) + " run " +
                                   short_protocol() + " --stimuli " + stimuli_->path.string() +
                                   " --participant 59 --data " + data_.path.string() +
                                   " --windowed --size 160x90 </dev/null");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(
      r.output.find(
          "the SDL video driver 'offscreen' shows no window: no participant could see the session"),
      std::string::npos)
      << r.output;
}
