#pragma once
// What keeps a session's data safe while it runs: the stop signals that end it cleanly, and the
// disk space reserved for its last words.
#include <sys/types.h>

#include <csignal>
#include <iterator>
#include <string>

namespace natlab::experiment {

// SIGTERM, SIGINT, SIGHUP, SIGQUIT and SIGPIPE end the session as "aborted" at the next frame,
// with the session JSON and event log written (SDL's own handlers are turned off: they would
// turn SIGTERM into a window-close request that waits for a confirmation on screen).
// stop_signal holds the signal received (0: none) while a StopSignals is alive.
extern volatile std::sig_atomic_t stop_signal;

class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  static constexpr int signals_[] = {SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGPIPE};
  struct sigaction previous_[std::size(signals_)]{};
};

const char* signal_name(int sig);  // "SIGTERM", …

// Space kept free on the data's disk for the session's last words: a full disk stops the
// session at a rating, and the session JSON must still say so ("write-error", not "running").
class DiskReserve {
 public:
  explicit DiskReserve(const std::string& dir);  // throws natlab::Error when there is no room
  ~DiskReserve() { release(); }
  void release();  // frees the space (for the JSON that reports a full disk)
  DiskReserve(const DiskReserve&) = delete;
  DiskReserve& operator=(const DiskReserve&) = delete;

 private:
  static constexpr off_t size = 256 * 1024;
  std::string path_;
};

}  // namespace natlab::experiment
