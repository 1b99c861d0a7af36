#include "experiment/session_protocol.hpp"

#include <toml++/toml.h>

#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace natlab::experiment {
namespace {

long line_of(const toml::node& n) { return static_cast<long>(n.source().begin.line); }

class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix, const std::string& file)
      : table_(table), prefix_(std::move(prefix)), file_(file) {}

  // Calls `f(key, node)` for every key; unknown keys (f returns false) are errors.
  template <typename F>
  void each(F&& f, const char* known) {
    for (const auto& [key, node] : table_) {
      std::string k(key.str());
      if (!f(k, node))
        throw error_at(file_, line_of(node), "unknown key '" + prefix_ + k + "' (known: " + known + ")");
    }
  }
  int integer(const std::string& k, const toml::node& n, long lo, long hi) const {
    auto v = n.value_exact<std::int64_t>();
    if (!v) throw error_at(file_, line_of(n), "'" + prefix_ + k + "' must be an integer");
    if (*v < lo || *v > hi)
      throw error_at(file_, line_of(n), "'" + prefix_ + k + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi) +
                                            ", not " + std::to_string(*v));
    return static_cast<int>(*v);
  }
  std::string string(const std::string& k, const toml::node& n) const {
    auto v = n.value_exact<std::string>();
    if (!v) throw error_at(file_, line_of(n), "'" + prefix_ + k + "' must be a string");
    return *v;
  }
  bool boolean(const std::string& k, const toml::node& n) const {
    auto v = n.value_exact<bool>();
    if (!v) throw error_at(file_, line_of(n), "'" + prefix_ + k + "' must be true or false");
    return *v;
  }
  const toml::table& table(const std::string& k, const toml::node& n) const {
    if (!n.is_table()) throw error_at(file_, line_of(n), "'" + prefix_ + k + "' must be a table");
    return *n.as_table();
  }

 private:
  const toml::table& table_;
  std::string prefix_;
  const std::string& file_;
};

}  // namespace

void SessionProtocol::validate(const std::string& file) const {
  if (scale.low_label.empty() || scale.high_label.empty()) throw Error(file + ": session.scale labels must not be empty");
}

SessionProtocol parse_session_protocol(const std::string& text, const std::string& source) {
  toml::table doc;
  try {
    doc = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw error_at(source, static_cast<long>(e.source().begin.line), std::string(e.description()));
  }
  SessionProtocol p;
  p.source = source;
  const toml::node* session_node = doc.get("session");
  if (!session_node) return p;
  if (!session_node->is_table()) throw error_at(source, line_of(*session_node), "'session' must be a table");
  TableReader session(*session_node->as_table(), "session.", source);
  session.each(
      [&](const std::string& k, const toml::node& n) {
        if (k == "repetitions") p.repetitions = session.integer(k, n, 1, 100);
        else if (k == "plays_per_trial") p.plays_per_trial = session.integer(k, n, 1, 10);
        else if (k == "practice_trials") p.practice_trials = session.integer(k, n, 0, 100);
        else if (k == "break_every") p.break_every = session.integer(k, n, 0, 100000);
        else if (k == "inter_trial_interval_ms") p.inter_trial_interval_ms = session.integer(k, n, 0, 60000);
        else if (k == "fixation_ms") p.fixation_ms = session.integer(k, n, 0, 60000);
        else if (k == "confirm_response") p.confirm_response = session.boolean(k, n);
        else if (k == "present") {
          p.present = session.string(k, n);
          if (p.present != "live" && p.present != "video")
            throw error_at(source, line_of(n), "'session.present' must be \"live\" or \"video\", not \"" + p.present + "\"");
        }
        else if (k == "seed") p.seed = static_cast<std::uint64_t>(session.integer(k, n, 0, 2147483647));
        else if (k == "instructions") {
          const toml::array* pages = n.as_array();
          if (!pages) throw error_at(source, line_of(n), "'session.instructions' must be an array of strings (one per page)");
          p.instructions.clear();
          for (const auto& page : *pages) {
            auto v = page.value_exact<std::string>();
            if (!v) throw error_at(source, line_of(page), "'session.instructions' pages must be strings");
            p.instructions.push_back(*v);
          }
        } else if (k == "scale") {
          TableReader scale(session.table(k, n), "session.scale.", source);
          scale.each(
              [&](const std::string& sk, const toml::node& sn) {
                if (sk == "points") p.scale.points = scale.integer(sk, sn, 2, 9);
                else if (sk == "low_label") p.scale.low_label = scale.string(sk, sn);
                else if (sk == "high_label") p.scale.high_label = scale.string(sk, sn);
                else if (sk == "question") p.scale.question = scale.string(sk, sn);
                else return false;
                return true;
              },
              "points, low_label, high_label, question");
        } else if (k == "online") {
          TableReader online(session.table(k, n), "session.online.", source);
          online.each(
              [&](const std::string& ok, const toml::node& on) {
                std::string url;
                if (ok == "completion_url" || ok == "save_url") url = online.string(ok, on);
                else return false;
                const bool web = url.rfind("https://", 0) == 0 || url.rfind("http://", 0) == 0;
                if (ok == "completion_url" && !url.empty() && !web)
                  throw error_at(source, line_of(on), "'session.online.completion_url' must start with https:// or http://, not '" + url + "'");
                if (url.find_first_of(" \t\n\"'<>") != std::string::npos)
                  throw error_at(source, line_of(on), "'session.online." + ok + "' must be a URL without spaces or quotes");
                (ok == "completion_url" ? p.online.completion_url : p.online.save_url) = url;
                return true;
              },
              "completion_url, save_url");
        } else return false;
        return true;
      },
      "repetitions, plays_per_trial, practice_trials, break_every, inter_trial_interval_ms, fixation_ms, "
      "confirm_response, present, seed, instructions, scale, online");
  p.validate(source);
  return p;
}

SessionProtocol load_session_protocol(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open protocol " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_session_protocol(ss.str(), path);
}

}  // namespace natlab::experiment
