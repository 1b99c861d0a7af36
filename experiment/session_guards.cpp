#include "experiment/session_guards.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.hpp"

namespace natlab::experiment {

volatile std::sig_atomic_t stop_signal = 0;

namespace {
extern "C" void on_stop_signal(int sig) { stop_signal = sig; }
}  // namespace

StopSignals::StopSignals() {
  stop_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (std::size_t i = 0; i < std::size(signals_); ++i) sigaction(signals_[i], &sa, &previous_[i]);
}

StopSignals::~StopSignals() {
  for (std::size_t i = 0; i < std::size(signals_); ++i)
    sigaction(signals_[i], &previous_[i], nullptr);
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGTERM: return "SIGTERM";
    case SIGINT: return "SIGINT";
    case SIGHUP: return "SIGHUP";
    case SIGQUIT: return "SIGQUIT";
    case SIGPIPE: return "SIGPIPE";
  }
  return "a signal";
}

DiskReserve::DiskReserve(const std::string& dir) : path_(dir + "/.natlab-reserve") {
  int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error("cannot write into " + dir + ": " + std::strerror(errno));
  int rc = ::posix_fallocate(fd, 0, size);
  ::close(fd);
  if (rc != 0) {
    ::unlink(path_.c_str());
    throw Error("cannot start a session: no room for " + std::to_string(size / 1024) + " KB in " +
                dir + " (" + std::strerror(rc) + ")");
  }
}

void DiskReserve::release() {
  if (!path_.empty()) ::unlink(path_.c_str());
  path_.clear();
}

}  // namespace natlab::experiment
