// Usage: bench_study_video [NATLAB] [WIDTHxHEIGHT]   (NATLAB: the natlab program, default the build's)
// The study app with present = "video" at 1080p, in real time: a stimulus set of 4 stimuli (1 Gen,
// 2 Orig, 1 Bln) rendered to 1920x1080 MP4s, then a simulated session of 8 trials (every
// stimulus twice, played once; inter-trial interval 1000 ms, fixation 500 ms) under the
// offscreen driver unless DISPLAY is set. Prints, per trial, the time from the rating of the
// previous trial to this trial's stimulus onset (the protocol asks for 1.5 s) and the frames
// dropped while the video played, then the session's peak memory (max RSS).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

double seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Runs `cmd` with sh; returns the exit status, its peak RSS (KiB, descendants included) and wall time.
struct Ran {
  int status = -1;
  long max_rss_kib = 0;
  double wall_s = 0;
};
Ran run(const std::string& cmd) {
  Ran r;
  double t0 = seconds();
  pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.max_rss_kib = ru.ru_maxrss;
  r.wall_s = seconds() - t0;
  return r;
}

std::vector<std::map<std::string, std::string>> read_tsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::map<std::string, std::string>> rows;
  std::vector<std::string> header;
  for (std::string line; std::getline(in, line);) {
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

}  // namespace

int main(int argc, char** argv) {
  const std::string natlab = argc > 1 ? argv[1] : std::string(NATLAB_BINARY_DIR) + "/natlab";
  const std::string size = argc > 2 ? argv[2] : "1920x1080";
  int w = 1920, h = 1080;
  std::sscanf(size.c_str(), "%dx%d", &w, &h);
  char tmpl[] = "/tmp/natlab-bench-video-XXXXXX";
  if (!mkdtemp(tmpl)) return 1;
  const std::string dir = tmpl;
  {
    std::ofstream p(dir + "/video.toml");
    p << "[stimuli.gen]\ncount = 1\n[stimuli.orig]\ncount = 2\n[stimuli.bln]\ncount = 1\n\n"
      << "[render]\nwidth = " << w << "\nheight = " << h << "\npreset = \"veryfast\"\n\n"
      << "[session]\npresent = \"video\"\nrepetitions = 2\nplays_per_trial = 1\npractice_trials = "
         "0\n"
      << "inter_trial_interval_ms = 1000\nfixation_ms = 500\n";
  }
  const std::string quiet = " >/dev/null 2>&1";
  if (run(natlab + " stimuli build " + dir + "/video.toml --out " + dir + "/set" + quiet).status !=
          0 ||
      run(natlab + " render " + dir + "/set --protocol " + dir + "/video.toml" + quiet).status !=
          0) {
    std::fprintf(stderr, "bench_study_video: cannot build or render the set in %s\n", dir.c_str());
    return 1;
  }
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display) setenv("SDL_VIDEODRIVER", "offscreen", 0);
  std::printf(
      "natlab %s, present = \"video\", %s videos of 240 frames, window %s, real time (driver: "
      "%s)\n",
      natlab.c_str(), size.c_str(), size.c_str(),
      std::getenv("SDL_VIDEODRIVER") ? std::getenv("SDL_VIDEODRIVER") : "default");
  Ran r = run(natlab + " run " + dir + "/video.toml --stimuli " + dir +
              "/set --participant bench --data " + dir + "/data --windowed --size " + size +
              " --simulate 1 </dev/null >" + dir + "/run.txt 2>&1");
  if (r.status != 0) {
    std::fprintf(stderr, "bench_study_video: the session failed (%d), see %s/run.txt\n", r.status,
                 dir.c_str());
    return 1;
  }
  auto rows = read_tsv(dir + "/data/sub-bench/beh/sub-bench_task-naturalness_beh.tsv");
  std::printf("%-6s %28s %16s\n", "trial", "rating → next onset (s)", "frames dropped");
  std::vector<double> gaps;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    double gap = i == 0 ? 0
                        : std::stod(rows[i].at("stimulus_onset_s")) -
                              std::stod(rows[i - 1].at("response_s"));
    if (i > 0) gaps.push_back(gap);
    std::printf("%-6zu %28s %16s\n", i + 1,
                i == 0 ? "(first)" : (std::to_string(gap).substr(0, 5)).c_str(),
                rows[i].at("frames_dropped").c_str());
  }
  std::sort(gaps.begin(), gaps.end());
  if (!gaps.empty())
    std::printf(
        "between trials: median %.2f s, max %.2f s (protocol: 1.50 s); session %.1f s wall, peak "
        "RSS %.0f MiB\n",
        gaps[gaps.size() / 2], gaps.back(), r.wall_s, static_cast<double>(r.max_rss_kib) / 1024.0);
  std::filesystem::remove_all(dir);
  return 0;
}
