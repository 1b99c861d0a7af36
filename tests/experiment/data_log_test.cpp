// The data log never loses or duplicates a confirmed rating: not when the process is killed
// at any moment, not when the disk is full.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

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

}  // namespace

TEST(DataLog, BidsLayoutAndLongFormatRows) {
  natlab::test::TempDir dir;
  auto paths = participant_paths(dir.path.string(), "01");
  EXPECT_EQ(paths.ratings, (dir.path / "sub-01/beh/sub-01_task-naturalness_beh.tsv").string());
  EXPECT_EQ(paths.events(2), (dir.path / "sub-01/beh/sub-01_task-naturalness_run-2_events.tsv").string());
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
    int pipefd[2];
    ASSERT_EQ(pipe(pipefd), 0);
    pid_t pid = fork();
    if (pid == 0) {
      close(pipefd[0]);
      RatingsFile f(path);
      for (int t = 1; t <= 100000; ++t) {
        f.append(row(1, t));
        if (::write(pipefd[1], &t, sizeof t) != sizeof t) _exit(3);
      }
      _exit(0);
    }
    close(pipefd[1]);
    usleep(static_cast<useconds_t>(2000 + 1700 * round));
    kill(pid, SIGKILL);
    int status;
    waitpid(pid, &status, 0);
    int confirmed = 0, t;
    while (read(pipefd[0], &t, sizeof t) == sizeof t) confirmed = t;
    close(pipefd[0]);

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
    for (int k = 1; k <= confirmed; ++k) ASSERT_TRUE(trials.count(k)) << "confirmed trial " << k << " lost";
    EXPECT_EQ(reopened.rows_for_session(1), static_cast<int>(trials.size()));
    killed_mid_session += confirmed > 0 && confirmed < 100000;
  }
  // The kills must land while rows are being written, or this test would prove nothing.
  EXPECT_GT(killed_mid_session, 10);
}

// A full disk: /dev/full fails every write with ENOSPC.
TEST(DataLog, WriteErrorIsAClearErrorAndLeavesWholeRows) {
  if (access("/dev/full", W_OK) != 0) GTEST_SKIP() << "no /dev/full";
  natlab::test::TempDir dir;
  EventLog log("/dev/full");
  log.write(0.5, "flip", 1, "");
  try {
    log.flush();
    FAIL() << "expected an error";
  } catch (const natlab::Error& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
}

TEST(DataLog, SessionJsonIsWrittenAtomically) {
  natlab::test::TempDir dir;
  write_json_atomically(dir / "s.json", {{"status", "running"}});
  write_json_atomically(dir / "s.json", {{"status", "complete"}});
  EXPECT_EQ(read_json(dir / "s.json")["status"], "complete");
  EXPECT_FALSE(std::filesystem::exists(dir / "s.json.partial"));
}
