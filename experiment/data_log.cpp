#include "experiment/data_log.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.hpp"

namespace fs = std::filesystem;

namespace natlab::experiment {
namespace {

std::string sys_error(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// TSV cells cannot hold tabs or newlines.
std::string cell(const std::string& s) {
  std::string out = s;
  for (auto& c : out)
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  return out.empty() ? "n/a" : out;
}

std::string format_row(const RatingRow& r) {
  std::vector<std::string> cells = {cell(r.participant),
                                    std::to_string(r.session),
                                    std::to_string(r.trial),
                                    std::to_string(r.block),
                                    cell(r.stimulus),
                                    cell(r.category),
                                    std::to_string(r.repetition),
                                    r.rating ? std::to_string(*r.rating) : "n/a",
                                    r.rating ? fixed(r.response_time_ms, 1) : "n/a",
                                    cell(r.response_device),
                                    cell(r.response_key),
                                    std::to_string(r.early_keys),
                                    fixed(r.stimulus_onset_s, 4),
                                    fixed(r.scale_onset_s, 4),
                                    r.rating ? fixed(r.response_s, 4) : "n/a",
                                    cell(r.wall_time),
                                    std::to_string(r.frames_shown),
                                    std::to_string(r.frames_dropped),
                                    fixed(r.max_frame_interval_ms, 2),
                                    r.vsync ? "1" : "0"};
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? "\t" : "") + cells[i];
  return line + "\n";
}

std::string header_line() {
  std::string line;
  for (const auto& [name, desc] : rating_columns()) line += (line.empty() ? "" : "\t") + name;
  return line + "\n";
}

void write_all(int fd, const std::string& data, const std::string& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(sys_error("cannot write", path));
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& rating_columns() {
  static const std::vector<std::pair<std::string, std::string>> columns = {
      {"participant", "Participant label (the sub-<label> of the folder)"},
      {"session",
       "Session number of this participant (the run-<N> of the event log and session files)"},
      {"trial", "Trial number within the session, from 1; practice trials are not in this table"},
      {"block", "Block number; a break separates blocks"},
      {"stimulus", "Stimulus id from the stimulus set's manifest (does not reveal the category)"},
      {"category", "Stimulus category (Gen, Orig, Bln)"},
      {"repetition",
       "How many times this stimulus has been rated in this session, this trial included"},
      {"rating",
       "Likert rating, 1 = most likely artificial … 5 = most likely natural; n/a = no response"},
      {"response_time_ms",
       "Time from the onset of the rating scale (first frame it was shown) to the response, ms"},
      {"response_device", "key or mouse"},
      {"response_key", "Key name (e.g. 3, KP_3) or click"},
      {"early_keys", "Number keys pressed before the scale appeared (ignored)"},
      {"stimulus_onset_s",
       "Session clock (s since the session started) of the stimulus's first frame"},
      {"scale_onset_s", "Session clock of the rating scale's first frame"},
      {"response_s", "Session clock of the response"},
      {"wall_time", "Local date and time of the response (ISO 8601)"},
      {"frames_shown", "Display refreshes that showed the stimulus (all plays)"},
      {"frames_dropped",
       "Frame intervals longer than 1.5 refresh periods while the stimulus played"},
      {"max_frame_interval_ms",
       "Longest interval between two buffer swaps while the stimulus played, ms"},
      {"vsync",
       "1 if presentation was locked to the display's vertical refresh, 0 if paced by the clock"},
  };
  return columns;
}

void validate_participant_id(const std::string& id) {
  static const std::regex ok("^[A-Za-z0-9]+$");
  // It goes into file names (sub-ID_task-naturalness_run-N_session.json) of at most 255 bytes.
  if (id.size() > 64)
    throw Error("participant ID is " + std::to_string(id.size()) +
                " characters long, at most 64 are allowed");
  if (!std::regex_match(id, ok))
    throw Error("participant ID '" + id +
                "' must be letters and digits only (it becomes the folder name sub-" + id + ")");
}

ParticipantPaths participant_paths(const std::string& datadir, const std::string& participant) {
  validate_participant_id(participant);
  ParticipantPaths p;
  p.dir = (fs::path(datadir) / ("sub-" + participant) / "beh").string();
  std::string stem = p.dir + "/sub-" + participant + "_task-naturalness";
  p.ratings = stem + "_beh.tsv";
  p.sidecar = stem + "_beh.json";
  return p;
}

std::string ParticipantPaths::events(int session) const {
  return ratings.substr(0, ratings.size() - 8) + "_run-" + std::to_string(session) + "_events.tsv";
}
std::string ParticipantPaths::session_json(int session) const {
  return ratings.substr(0, ratings.size() - 8) + "_run-" + std::to_string(session) +
         "_session.json";
}

namespace {

// A line that was being written when the process died never returned from its write, so
// nobody was told it was saved: cut the file back to its last newline. Returns the kept text.
std::string cut_torn_last_line(const std::string& path, bool& repaired) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return "";  // a device (/dev/full in tests) has no lines to repair
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!text.empty() && text.back() != '\n') {
    auto keep = text.rfind('\n');
    keep = keep == std::string::npos ? 0 : keep + 1;
    if (::truncate(path.c_str(), static_cast<off_t>(keep)) != 0)
      throw Error(sys_error("cannot repair", path));
    text.resize(keep);
    repaired = true;
  }
  return text;
}

bool whole_number(const std::string& s) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

}  // namespace

SessionLock::SessionLock(const ParticipantPaths& paths) {
  std::error_code ec;  // e.g. --data names a file: a clear error, not an escaping filesystem_error
  fs::create_directories(paths.dir, ec);
  if (ec) throw Error("cannot create the participant folder " + paths.dir + ": " + ec.message());
  const std::string path = paths.dir + "/.natlab-lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(sys_error("cannot open", path));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    int saved = errno;
    char buf[256] = {};
    ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    if (saved != EWOULDBLOCK) {
      errno = saved;
      throw Error(sys_error("cannot lock", path));
    }
    throw Error("this participant's data is in use by another natlab run" +
                (holder.empty() ? "" : " (" + holder + ")") +
                ": only one session per participant can run at a time; wait until it ends (lock: " +
                path + ")");
  }
  char host[128] = "?";
  ::gethostname(host, sizeof host - 1);
  std::time_t now = std::time(nullptr);
  char when[32] = "";
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%S", std::localtime(&now));
  std::string who = "pid " + std::to_string(::getpid()) + " on " + host + ", since " + when + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    ssize_t ignored = ::pwrite(fd_, who.data(), who.size(), 0);  // informative only
    (void)ignored;
  }
}

SessionLock::~SessionLock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the flock
}

RatingsFile::RatingsFile(const std::string& path) : path_(path) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  if (ec) throw Error("cannot create the folder of " + path + ": " + ec.message());
  bool existed = fs::exists(path);
  if (existed) {
    std::string text = cut_torn_last_line(path, repaired_);
    std::istringstream lines(text);
    std::string line;
    long line_no = 0;
    while (std::getline(lines, line)) {
      ++line_no;
      if (line_no == 1) {
        if (line + "\n" != header_line())
          throw error_at(path, 1,
                         "this file's columns are not those of a natlab ratings table; refusing to "
                         "append to it");
        continue;
      }
      std::vector<std::string> cells;
      std::istringstream in_line(line);
      for (std::string c; std::getline(in_line, c, '\t');) cells.push_back(c);
      if (!line.empty() && line.back() == '\t') cells.emplace_back();
      const std::size_t expected = rating_columns().size();
      std::string why;
      if (cells.size() != expected) {
        why = std::to_string(cells.size()) + " of " + std::to_string(expected) + " fields";
      } else if (!whole_number(cells[1]) || !whole_number(cells[2])) {
        why = "unreadable session or trial number";
      } else if (cells[7] != "n/a" && !whole_number(cells[7])) {
        why = "unreadable rating '" + cells[7] + "'";
      }
      if (!why.empty()) {
        bad_rows_.push_back(path + ":" + std::to_string(line_no) + ": " + why +
                            " (not a whole row; its trial counts as not rated)");
        continue;
      }
      trials_.emplace_back(std::stoi(cells[1]), std::stoi(cells[2]));
    }
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(sys_error("cannot open", path));
  if (!existed || fs::file_size(path) == 0) {
    write_all(fd_, header_line(), path);
    if (::fsync(fd_) != 0) throw Error(sys_error("cannot sync", path));
  }
}

RatingsFile::~RatingsFile() {
  if (fd_ >= 0) ::close(fd_);
}

void RatingsFile::append(const RatingRow& row) {
  std::string line = format_row(row);
  struct stat st {};
  if (::fstat(fd_, &st) != 0) throw Error(sys_error("cannot stat", path_));
  try {
    write_all(fd_, line, path_);
    if (::fsync(fd_) != 0) throw Error(sys_error("cannot sync", path_));
  } catch (const Error&) {
    int saved = errno;
    // Leave the table as it was before this row: whole rows only.
    if (::ftruncate(fd_, st.st_size) == 0) ::fsync(fd_);
    errno = saved;
    throw;
  }
  trials_.emplace_back(row.session, row.trial);
}

int RatingsFile::rows_for_session(int session) const {
  int n = 0;
  for (auto [s, t] : trials_) n += s == session;
  return n;
}

std::vector<int> RatingsFile::rated_trials(int session) const {
  std::vector<int> out;
  for (auto [s, t] : trials_)
    if (s == session) out.push_back(t);
  return out;
}

int RatingsFile::last_trial(int session) const {
  int last = 0;
  for (auto [s, t] : trials_)
    if (s == session) last = std::max(last, t);
  return last;
}

EventLog::EventLog(const std::string& path) : path_(path) {
  bool existed = fs::exists(path);
  if (existed) cut_torn_last_line(path, repaired_);
  file_ = std::fopen(path.c_str(), "a");
  if (!file_) throw Error(sys_error("cannot open", path));
  if (!existed) std::fputs("onset\tevent\ttrial\tdetail\n", file_);
}

EventLog::~EventLog() {
  if (file_) std::fclose(file_);
}

void EventLog::write(double t, const std::string& event, int trial, const std::string& detail) {
  std::fprintf(file_, "%.6f\t%s\t%d\t%s\n", t, event.c_str(), trial, cell(detail).c_str());
}

void EventLog::flush() {
  if (std::fflush(file_) != 0 || ::fsync(fileno(file_)) != 0)
    throw Error(sys_error("cannot write", path_));
}

void write_json_atomically(const std::string& path, const nlohmann::json& value) {
  std::string tmp = path + ".partial";
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(sys_error("cannot write", tmp));
  try {
    write_all(fd, value.dump(2) + "\n", tmp);
    if (::fsync(fd) != 0) throw Error(sys_error("cannot sync", tmp));
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw Error(sys_error("cannot write", path));
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open " + path);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + e.what());
  }
}

std::vector<std::pair<int, nlohmann::json>> existing_sessions(const ParticipantPaths& paths) {
  std::vector<std::pair<int, nlohmann::json>> out;
  if (!fs::is_directory(paths.dir)) return out;
  static const std::regex name(".*_run-([0-9]+)_session\\.json$");
  for (const auto& e : fs::directory_iterator(paths.dir)) {
    std::smatch m;
    std::string f = e.path().string();
    if (!std::regex_match(f, m, name)) continue;
    nlohmann::json j = read_json(f);
    if (!j.is_object() || (j.contains("status") && !j["status"].is_string()) ||
        (j.contains("schedule") && !j["schedule"].is_object()))
      throw Error(
          f +
          ": not a natlab session file (expected a JSON object with a status and a schedule); "
          "it was edited or replaced: restore it, or move it away to start a new session");
    out.emplace_back(std::stoi(m[1].str()), std::move(j));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

}  // namespace natlab::experiment
