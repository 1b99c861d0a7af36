#include "app/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace natlab::cli {

ProgressBar::ProgressBar(std::string label, long total)
    : label_(std::move(label)),
      total_(total),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void ProgressBar::update(long done, const std::string& detail) {
  done_ = done;
  auto now = std::chrono::steady_clock::now();
  if (tty_ && (now - last_draw_ > std::chrono::milliseconds(100) || done == total_)) {
    last_draw_ = now;
    draw(detail);
  }
}

void ProgressBar::draw(const std::string& detail) {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double frac = total_ > 0 ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
  int width = 30, filled = static_cast<int>(frac * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '.');
  double eta =
      done_ > 0 ? elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_) : 0.0;
  std::fprintf(stderr, "\r%s [%s] %ld/%ld  %.0fs elapsed, ETA %.0fs  %s\033[K", label_.c_str(),
               bar.c_str(), done_, total_, elapsed, eta, detail.c_str());
  std::fflush(stderr);
}

void ProgressBar::finish(const std::string& detail) {
  if (finished_) return;
  finished_ = true;
  done_ = total_;
  if (tty_) {
    draw(detail);
    std::fprintf(stderr, "\n");
  } else {
    double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "%s: %ld/%ld done in %.1fs %s\n", label_.c_str(), done_, total_, elapsed,
                 detail.c_str());
  }
}

}  // namespace natlab::cli
