#pragma once
// Session data that survives anything: one row per rating, appended to a long-format TSV and
// fsync'ed before the next trial starts; a per-session event log of every flip and input; a
// per-session JSON with the protocol, seed, schedule and status. Plain C++ (no SDL).
//
// Layout (BIDS-style; a natlab "session" is a BIDS run of the task):
//   DATADIR/sub-ID/beh/sub-ID_task-naturalness_beh.tsv         every rating of every session
//   DATADIR/sub-ID/beh/sub-ID_task-naturalness_beh.json        what each column means
//   DATADIR/sub-ID/beh/sub-ID_task-naturalness_run-N_events.tsv  flips and inputs of session N
//   DATADIR/sub-ID/beh/sub-ID_task-naturalness_run-N_session.json protocol, seed, schedule, status
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace natlab::experiment {

struct RatingRow {
  std::string participant;
  int session = 1;
  int trial = 0;
  int block = 0;
  std::string stimulus, category;
  int repetition = 0;
  std::optional<int> rating;    // empty: no response (written "n/a")
  double response_time_ms = 0;  // from the onset of the rating scale
  std::string response_device;  // "key" or "mouse"
  std::string response_key;     // e.g. "3", "KP_3", "click"
  int early_keys = 0;           // keys pressed before the scale appeared (ignored)
  double stimulus_onset_s = 0;  // session clock (s since session start) of the first frame
  double scale_onset_s = 0;
  double response_s = 0;
  std::string wall_time;  // ISO 8601 local time of the response
  int frames_shown = 0;
  int frames_dropped = 0;  // frame intervals over 1.5 refresh periods
  double max_frame_interval_ms = 0;
  bool vsync = false;
};

// The columns of the ratings table, in order, with their BIDS sidecar descriptions.
const std::vector<std::pair<std::string, std::string>>& rating_columns();

struct ParticipantPaths {
  std::string dir, ratings, sidecar;
  std::string events(int session) const;
  std::string session_json(int session) const;
};
ParticipantPaths participant_paths(const std::string& datadir, const std::string& participant);

// Participant IDs become file names: letters, digits only (BIDS label rule).
void validate_participant_id(const std::string& id);

// One `natlab run` per participant at a time: an exclusive flock on DIR/sub-ID/beh/.natlab-lock,
// taken before anything is read and held until destruction (the kernel drops it when the
// process dies, however it dies). A second process gets natlab::Error naming the holder.
class SessionLock {
 public:
  explicit SessionLock(const ParticipantPaths& paths);
  ~SessionLock();
  SessionLock(const SessionLock&) = delete;
  SessionLock& operator=(const SessionLock&) = delete;

 private:
  int fd_ = -1;
};

// The ratings table, opened for appending. Opening repairs a torn last line (a row whose
// write never completed, so it was never confirmed) and reads which trials are on disk. A row
// in the middle that is not a whole row (wrong number of fields, unreadable numbers) does not
// count as rated: it is named in bad_rows() and its trial is asked again on resume.
class RatingsFile {
 public:
  explicit RatingsFile(const std::string& path);
  ~RatingsFile();
  RatingsFile(const RatingsFile&) = delete;
  RatingsFile& operator=(const RatingsFile&) = delete;

  // Writes the row with one write() and fsync()s it; on any failure (e.g. a full disk) the
  // file is cut back to the rows before it and natlab::Error says what happened.
  void append(const RatingRow& row);

  int rows_for_session(int session) const;  // rated trials of a session already on disk
  int last_trial(int session) const;        // 0 when none
  std::vector<int> rated_trials(
      int session) const;  // trial numbers with a whole row, in file order
  bool repaired_torn_line() const { return repaired_; }
  const std::vector<std::string>& bad_rows() const { return bad_rows_; }  // "file:line: why"
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  bool repaired_ = false;
  std::vector<std::pair<int, int>> trials_;  // (session, trial) on disk
  std::vector<std::string> bad_rows_;
};

// Buffered log of timestamped events; flush() makes them durable (at trial ends). Opening an
// existing log cuts a torn last line (a kill mid-write), so the next line starts on its own.
class EventLog {
 public:
  explicit EventLog(const std::string& path);
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;
  void write(double t, const std::string& event, int trial, const std::string& detail);
  void flush();  // fflush + fsync; throws natlab::Error on failure
  bool repaired_torn_line() const { return repaired_; }

 private:
  std::string path_;
  bool repaired_ = false;
  std::FILE* file_ = nullptr;
};

// Writes JSON to `path` atomically (temp file, fsync, rename), so a crash leaves the old or
// the new version, never half of one.
void write_json_atomically(const std::string& path, const nlohmann::json& value);
nlohmann::json read_json(const std::string& path);

// The sessions a participant already has: number → contents of its session JSON.
std::vector<std::pair<int, nlohmann::json>> existing_sessions(const ParticipantPaths& paths);

}  // namespace natlab::experiment
