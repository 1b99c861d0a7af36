#include "experiment/session_protocol.hpp"

#include "core/error.hpp"

namespace natlab::experiment {
void SessionProtocol::validate(const std::string& file) const {
  if (scale.low_label.empty() || scale.high_label.empty())
    throw Error(file + ": session.scale labels must not be empty");
}

namespace {

// [session.online] URLs: a completion URL is a web address; neither may hold spaces or quotes
// (they go into the exported page's script).
void read_url(TomlSection& online, const std::string& key, std::string& out) {
  if (!online.string(key, out)) return;
  const bool web = out.rfind("https://", 0) == 0 || out.rfind("http://", 0) == 0;
  if (key == "completion_url" && !out.empty() && !web)
    throw online.error(key, "must start with https:// or http://, not '" + out + "'");
  if (out.find_first_of(" \t\n\"'<>") != std::string::npos)
    throw online.error(key, "must be a URL without spaces or quotes");
}

}  // namespace

SessionProtocol parse_session_protocol(const TomlFile& file) {
  SessionProtocol p;
  p.source = file.file();
  TomlSection root = file.root();
  auto session = root.table("session");
  if (!session) return p;
  session->integer("repetitions", p.repetitions, 1, 100);
  session->integer("plays_per_trial", p.plays_per_trial, 1, 10);
  session->integer("practice_trials", p.practice_trials, 0, 100);
  session->integer("break_every", p.break_every, 0, 100000);
  session->integer("inter_trial_interval_ms", p.inter_trial_interval_ms, 0, 60000);
  session->integer("fixation_ms", p.fixation_ms, 0, 60000);
  session->boolean("confirm_response", p.confirm_response);
  session->choice("present", p.present, {"live", "video"});
  int seed = static_cast<int>(p.seed);
  if (session->integer("seed", seed, 0, 2147483647)) p.seed = static_cast<std::uint64_t>(seed);
  session->strings("instructions", p.instructions);
  if (auto scale = session->table("scale")) {
    scale->integer("points", p.scale.points, 2, 9);
    scale->string("low_label", p.scale.low_label);
    scale->string("high_label", p.scale.high_label);
    scale->string("question", p.scale.question);
    scale->finish();
  }
  if (auto online = session->table("online")) {
    read_url(*online, "completion_url", p.online.completion_url);
    read_url(*online, "save_url", p.online.save_url);
    online->finish();
  }
  session->finish();
  p.validate(p.source);
  return p;
}

SessionProtocol parse_session_protocol(const std::string& text, const std::string& source) {
  return parse_session_protocol(TomlFile(text, source));
}

SessionProtocol load_session_protocol(const std::string& path) {
  return parse_session_protocol(TomlFile::read(path, "protocol"));
}

}  // namespace natlab::experiment
