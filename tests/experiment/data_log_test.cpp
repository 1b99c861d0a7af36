// The data log never loses or duplicates a confirmed rating: not when the process is killed
// at any moment, not when the disk is full.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "experiment/data_log.hpp"
#include "test_support.hpp"

using namespace natlab::experiment;

namespace {

RatingRow row(int session, int trial) {
  RatingRow r;
  r.participant = "01";
  r.session = session;
  r.trial = trial;
  r.block = 1;
  r.stimulus = "s" + std::to_string(trial % 45);
  r.category = "Gen";
  r.repetition = 1;
  r.rating = 1 + trial % 5;
  r.response_time_ms = 812.5;
  r.response_device = "key";
  r.response_key = "3";
  r.wall_time = "2026-12-13T10:00:00";
  return r;
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Forks a child that runs work(confirm), where confirm(n) tells the parent through a pipe that
// step n is done; SIGKILLs it after `delay` µs and returns the last n confirmed (0: none, -1: no
// child).
template <class Work>
int kill_after(useconds_t delay, Work work) {
  int pipefd[2];
  if (pipe(pipefd) != 0) return -1;
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    close(pipefd[0]);
    work([&](int n) {
      if (::write(pipefd[1], &n, sizeof n) != sizeof n) _exit(3);
    });
    _exit(0);
  }
  close(pipefd[1]);
  // The delay counts from the first confirmed row, so the kill lands mid-session however slow
  // the fork and the first open are on a loaded machine.
  int confirmed = 0, n;
  if (read(pipefd[0], &n, sizeof n) == sizeof n) confirmed = n;
  usleep(delay);
  kill(pid, SIGKILL);
  int status;
  waitpid(pid, &status, 0);
  while (read(pipefd[0], &n, sizeof n) == sizeof n) confirmed = n;
  close(pipefd[0]);
  return confirmed;
}

}  // namespace

TEST(DataLog, BidsLayoutAndLongFormatRows) {
  natlab::test::TempDir dir;
  auto paths = participant_paths(dir.path.string(), "01");
  EXPECT_EQ(paths.ratings, (dir.path / "sub-01/beh/sub-01_task-naturalness_beh.tsv").string());
  EXPECT_EQ(paths.events(2),
            (dir.path / "sub-01/beh/sub-01_task-naturalness_run-2_events.tsv").string());
  {
    RatingsFile f(paths.ratings);
    f.append(row(1, 1));
    RatingRow none = row(1, 2);
    none.rating.reset();
    f.append(none);
  }
  auto l = lines(paths.ratings);
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0].substr(0, 48), "participant\tsession\ttrial\tblock\tstimulus\tcategor");
  EXPECT_EQ(l[1].rfind("01\t1\t1\t1\ts1\tGen\t1\t2\t812.5\tkey\t3\t0\t", 0), 0u) << l[1];
  EXPECT_NE(l[2].find("\tn/a\tn/a\t"), std::string::npos);
  EXPECT_THROW(participant_paths(dir.path.string(), "../etc"), natlab::Error);
}

TEST(DataLog, ReopeningAppendsAndCountsWhatIsOnDisk) {
  natlab::test::TempDir dir;
  std::string path = dir / "r.tsv";
  {
    RatingsFile f(path);
    for (int t = 1; t <= 5; ++t) f.append(row(1, t));
  }
  RatingsFile again(path);
  EXPECT_EQ(again.rows_for_session(1), 5);
  EXPECT_EQ(again.last_trial(1), 5);
  EXPECT_EQ(again.rows_for_session(2), 0);
  again.append(row(2, 1));
  EXPECT_EQ(lines(path).size(), 7u);
}

TEST(DataLog, TornLastLineIsCutOffOnReopen) {
  natlab::test::TempDir dir;
  std::string path = dir / "r.tsv";
  {
    RatingsFile f(path);
    f.append(row(1, 1));
  }
  std::ofstream(path, std::ios::app) << "01\t1\t2\t1\ts2\tGe";  // died in the middle of a row
  RatingsFile f(path);
  EXPECT_TRUE(f.repaired_torn_line());
  EXPECT_EQ(f.rows_for_session(1), 1);
  f.append(row(1, 2));
  auto l = lines(path);
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[2].substr(0, 12), "01\t1\t2\t1\ts2\t");
}

TEST(DataLog, RefusesToAppendToAForeignFile) {
  natlab::test::TempDir dir;
  std::ofstream(dir / "r.tsv") << "name\tscore\nx\t1\n";
  EXPECT_THROW(RatingsFile(dir / "r.tsv"), natlab::Error);
  EXPECT_EQ(lines(dir / "r.tsv").size(), 2u);  // untouched
}

// A child appends rows and reports each one after append() returns; it is SIGKILLed at a
// random moment. Every reported row must be on disk exactly once, and the file must reopen.
TEST(DataLog, KillAtAnyMomentLosesNoConfirmedRowAndDuplicatesNone) {
  int killed_mid_session = 0;
  for (int round = 0; round < 25; ++round) {
    natlab::test::TempDir dir;
    std::string path = dir / "r.tsv";
    int confirmed = kill_after(static_cast<useconds_t>(2000 + 1700 * round), [&](auto confirm) {
      RatingsFile f(path);
      for (int t = 1; t <= 100000; ++t) {
        f.append(row(1, t));
        confirm(t);
      }
    });
    ASSERT_GE(confirmed, 0);

    RatingsFile reopened(path);
    auto l = lines(path);
    std::set<int> trials;
    for (std::size_t i = 1; i < l.size(); ++i) {
      std::istringstream cells(l[i]);
      std::string c[3];
      for (auto& x : c) std::getline(cells, x, '\t');
      EXPECT_TRUE(trials.insert(std::stoi(c[2])).second) << "duplicate trial " << c[2];
      EXPECT_EQ(std::count(l[i].begin(), l[i].end(), '\t'), 19) << "half-written row: " << l[i];
    }
    EXPECT_GE(static_cast<int>(trials.size()), confirmed) << "round " << round;
    for (int k = 1; k <= confirmed; ++k)
      ASSERT_TRUE(trials.count(k)) << "confirmed trial " << k << " lost";
    EXPECT_EQ(reopened.rows_for_session(1), static_cast<int>(trials.size()));
    killed_mid_session += confirmed > 0 && confirmed < 100000;
  }
  // The kills must land while rows are being written, or this test would prove nothing.
  EXPECT_GT(killed_mid_session, 10);
}

// A write that fails (a full disk, a file-size limit) is a clear error, and the ratings table
// keeps whole rows only: the row that could not be written is cut back, the next one appends.
TEST(DataLog, WriteErrorIsAClearErrorAndLeavesWholeRows) {
  natlab::test::TempDir dir;
  if (access("/dev/full", W_OK) == 0) {  // /dev/full fails every write with ENOSPC
    EventLog log("/dev/full");
    log.write(0.5, "flip", 1, "");
    EXPECT_THROW_MSG(log.flush(), "cannot write /dev/full: No space left on device");
  }
  // A child (the limit is per process) appends three rows, lowers RLIMIT_FSIZE to 40 bytes past
  // the end so that the fourth row is cut off half-way, then lifts it and appends a fifth.
  const std::string path = dir / "r.tsv";
  int pipefd[2];
  ASSERT_EQ(pipe(pipefd), 0);
  pid_t pid = fork();
  if (pid == 0) {
    close(pipefd[0]);
    signal(SIGXFSZ, SIG_IGN);  // as natlab run does: the limit is a write error, not a signal
    std::string message;
    try {
      RatingsFile f(path);
      for (int t = 1; t <= 3; ++t) f.append(row(1, t));
      rlimit limit{};
      getrlimit(RLIMIT_FSIZE, &limit);
      const rlim_t unlimited = limit.rlim_cur;
      limit.rlim_cur = static_cast<rlim_t>(std::filesystem::file_size(path) + 40);
      setrlimit(RLIMIT_FSIZE, &limit);
      message = natlab::test::thrown_message([&] { f.append(row(1, 4)); });
      limit.rlim_cur = unlimited;
      setrlimit(RLIMIT_FSIZE, &limit);
      f.append(row(1, 5));
    } catch (const std::exception& e) {
      message = std::string("unexpected: ") + e.what();
    }
    if (::write(pipefd[1], message.data(), message.size()) < 0) _exit(3);
    _exit(0);
  }
  close(pipefd[1]);
  std::string message;
  char buf[512];
  for (ssize_t n; (n = read(pipefd[0], buf, sizeof buf)) > 0;)
    message.append(buf, static_cast<std::size_t>(n));
  close(pipefd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  EXPECT_EQ(message, "cannot write " + path + ": File too large");

  auto l = lines(path);
  ASSERT_EQ(l.size(), 5u);  // header, trials 1, 2, 3 and 5
  for (std::size_t i = 1; i < l.size(); ++i) {
    EXPECT_EQ(std::count(l[i].begin(), l[i].end(), '\t'), 19) << "half-written row: " << l[i];
    EXPECT_EQ(l[i].rfind("01\t1\t" + std::to_string(i < 4 ? i : 5) + "\t", 0), 0u) << l[i];
  }
  RatingsFile reopened(path);
  EXPECT_FALSE(reopened.repaired_torn_line());
  EXPECT_EQ(reopened.rows_for_session(1), 4);
}

// A child rewrites the session JSON over and over and reports each version once
// write_json_atomically has returned; it is SIGKILLed at a random moment, mostly while the new
// version is being written and not yet renamed. The file always holds a whole version: the
// confirmed one or the next, never a torn one.
TEST(DataLog, SessionJsonIsWrittenAtomically) {
  const std::string payload(300000, 'x');
  int killed_before_rename = 0, round = 0;
  for (; round < 200 && killed_before_rename < 10;
       ++round) {  // until 10 kills landed in the window
    natlab::test::TempDir dir;
    const std::string path = dir / "s.json";
    write_json_atomically(path, {{"version", 0}, {"payload", payload}});
    int confirmed =
        kill_after(static_cast<useconds_t>(3000 + 900 * (round % 20)), [&](auto confirm) {
          for (int v = 1; v <= 1000000; ++v) {
            write_json_atomically(path, {{"version", v}, {"payload", payload}});
            confirm(v);
          }
        });
    ASSERT_GE(confirmed, 0);

    killed_before_rename += std::filesystem::exists(path + ".partial");
    nlohmann::json j;
    ASSERT_NO_THROW(j = read_json(path)) << "round " << round;  // a torn file does not parse
    EXPECT_EQ(j["payload"], payload) << "round " << round;
    const int version = j["version"];
    EXPECT_TRUE(version == confirmed || version == confirmed + 1)
        << "round " << round << ": file has version " << version << ", last confirmed "
        << confirmed;
  }
  // The kills must land between writing the temporary file and renaming it, or this test would
  // prove nothing.
  EXPECT_GE(killed_before_rename, 10) << "in " << round << " rounds";
}
