// natlab export web: the study as a jsPsych site for online participants (docs/online-study.md).
#include <cstdio>
#include <iostream>
#include <memory>

#include "app/commands.hpp"
#include "core/error.hpp"
#include "experiment/web_export.hpp"

namespace natlab::cli {

void add_export_commands(CLI::App& app) {
  auto* exp = app.add_subcommand(
      "export", "Export a study for other platforms (web: a jsPsych site for online participants)");
  exp->require_subcommand(1);
  auto o = std::make_shared<experiment::WebExportOptions>();
  auto* web =
      exp->add_subcommand("web",
                          "Write the study as a self-contained jsPsych 8 site: index.html, "
                          "jsPsych, the stimulus set's rendered MP4s and the "
                          "protocol's session design (instructions, practice, the lab app's seeded "
                          "schedule, plays, the rating scale). "
                          "Participants open SITE/index.html?participant=ID (Prolific's "
                          "PROLIFIC_PID works too); see docs/online-study.md. "
                          "Nothing is written unless everything checks out; SITE must not exist.");
  web->add_option("protocol", o->protocol,
                  "the protocol file (its [session] table, and [session.online])")
      ->required();
  web->add_option("--stimuli", o->stimuli,
                  "the stimulus set folder, with its videos (`natlab render DIR`)")
      ->required();
  web->add_option("--out", o->out, "the site folder to write (must not exist)")->required();
  web->add_option("--target", o->target,
                  "static: any web server, data to [session.online] save_url or offered for "
                  "download; jatos: also "
                  "SITE.jzip for JATOS's Import study, data saved through jatos.js")
      ->check(CLI::IsMember({"static", "jatos"}))
      ->capture_default_str();
  web->callback([o] {
    const experiment::WebExportResult r = experiment::export_web_study(*o);
    char size[32];
    std::snprintf(size, sizeof size, "%.1f MB", static_cast<double>(r.bytes) / 1e6);
    char minutes[32];
    std::snprintf(minutes, sizeof minutes, "%.0f", r.minutes);
    std::cout << "wrote " << r.site << " (" << size << "): " << r.stimuli << " stimuli, "
              << r.trials << " rated trials and " << r.practice
              << " practice per participant, about " << minutes << " min\n";
    if (!r.jzip.empty())
      std::cout << "wrote " << r.jzip << ": import it in JATOS (Studies > Import study)\n";
    for (const auto& n : r.notes) std::cout << "note: " << n << "\n";
    if (r.jzip.empty())
      std::cout << "try it: python3 -m http.server 8000 --bind 127.0.0.1 --directory " << r.site
                << ", then open http://127.0.0.1:8000/?participant=test01 (add &simulate=visual to "
                   "watch a simulated "
                   "participant)\n";
  });
}

}  // namespace natlab::cli
