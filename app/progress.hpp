#pragma once
// A one-line terminal progress bar with rate and ETA; quiet when stderr is not a terminal
// except for a final summary line, so logs stay readable.
#include <chrono>
#include <string>

namespace natlab::cli {

class ProgressBar {
 public:
  ProgressBar(std::string label, long total);
  void update(long done, const std::string& detail = {});
  void finish(const std::string& detail = {});

 private:
  std::string label_;
  long total_;
  long done_ = 0;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  void draw(const std::string& detail);
};

}  // namespace natlab::cli
