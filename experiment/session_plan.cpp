#include "experiment/session_plan.hpp"

#include <filesystem>
#include <set>
#include <sstream>

#include "core/error.hpp"

namespace natlab::experiment {
namespace {

int scheduled_trials(const nlohmann::json& session) {
  if (!session.is_object()) return 0;
  const auto schedule = session.value("schedule", nlohmann::json::object());
  if (!schedule.is_object()) return 0;
  const auto trials = schedule.value("trials", nlohmann::json::array());
  return trials.is_array() ? static_cast<int>(trials.size()) : 0;
}

}  // namespace

std::optional<UnfinishedSession> find_unfinished_session(const ParticipantPaths& paths,
                                                         const RatingsFile& ratings) {
  auto sessions = existing_sessions(paths);
  if (sessions.empty()) return std::nullopt;
  const auto& [number, json] = sessions.back();
  if (json.value("status", "") == "complete") return std::nullopt;
  int total = scheduled_trials(json);
  int rated = ratings.rows_for_session(number);
  if (rated >= total) return std::nullopt;
  return UnfinishedSession{number, rated, total};
}

std::vector<int> completed_sessions(const ParticipantPaths& paths, const RatingsFile& ratings) {
  std::vector<int> out;
  for (const auto& [number, json] : existing_sessions(paths)) {
    const int total = scheduled_trials(json);
    if (json.value("status", "") == "complete" ||
        (total > 0 && ratings.rows_for_session(number) >= total))
      out.push_back(number);
  }
  return out;
}

std::string protocol_difference(const std::string& started_with, const std::string& now) {
  if (started_with == now) return "";
  auto lines = [](const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  };
  const auto a = lines(started_with), b = lines(now);
  std::string diff;
  int shown = 0;
  for (std::size_t i = 0; i < std::max(a.size(), b.size()) && shown < 5; ++i) {
    const std::string x = i < a.size() ? "'" + a[i] + "'" : "(no line)",
                      y = i < b.size() ? "'" + b[i] + "'" : "(no line)";
    if (x == y) continue;
    diff += "\n  line " + std::to_string(i + 1) + ": " + x + " when the session started, now " + y;
    ++shown;
  }
  return diff.empty() ? "\n  (line endings or trailing whitespace differ)" : diff;
}

int next_session_number(const ParticipantPaths& paths, const RatingsFile& ratings) {
  int last = 0;
  for (const auto& [number, json] : existing_sessions(paths)) last = std::max(last, number);
  for (int s = last + 1;; ++s)
    if (ratings.rows_for_session(s) == 0 && !std::filesystem::exists(paths.session_json(s)))
      return s;
}

SessionPlan plan_new_session(const SessionProtocol& protocol,
                             const std::vector<StimulusEntry>& stimuli,
                             const std::string& participant, int session) {
  SessionPlan plan;
  plan.session = session;
  plan.seed = participant_seed(protocol.seed, participant, session);
  plan.break_every = protocol.break_every;
  Schedule s = make_schedule({static_cast<int>(stimuli.size()), protocol.repetitions,
                              protocol.practice_trials, protocol.break_every},
                             plan.seed);
  for (const auto& t : s.practice)
    plan.practice.push_back({t, stimuli[static_cast<std::size_t>(t.stimulus)].id});
  for (const auto& t : s.trials)
    plan.trials.push_back({t, stimuli[static_cast<std::size_t>(t.stimulus)].id});
  return plan;
}

nlohmann::json schedule_json(const SessionPlan& plan) {
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& p : plan.trials)
    trials.push_back({p.trial.number, p.trial.block, p.stimulus_id, p.trial.repetition});
  return {{"seed", plan.seed},
          {"break_every", plan.break_every},
          {"columns", {"trial", "block", "stimulus", "repetition"}},
          {"trials", trials}};
}

SessionPlan plan_resumed_session(const ParticipantPaths& paths, const RatingsFile& ratings,
                                 int session, const std::vector<StimulusEntry>& stimuli) {
  std::string file = paths.session_json(session);
  nlohmann::json json = read_json(file);
  SessionPlan plan;
  plan.session = session;
  plan.resumed = true;
  try {
    const auto& schedule = json.at("schedule");
    plan.seed = schedule.at("seed").get<std::uint64_t>();
    plan.break_every = schedule.at("break_every").get<int>();
    std::set<std::string> known;
    for (const auto& s : stimuli) known.insert(s.id);
    for (const auto& row : schedule.at("trials")) {
      PlannedTrial p;
      p.trial.number = row.at(0).get<int>();
      p.trial.block = row.at(1).get<int>();
      p.stimulus_id = row.at(2).get<std::string>();
      p.trial.repetition = row.at(3).get<int>();
      if (!known.count(p.stimulus_id))
        throw Error(file + ": the session's stimulus '" + p.stimulus_id +
                    "' is not in this stimulus set; resume with the set it started with");
      for (std::size_t k = 0; k < stimuli.size(); ++k)
        if (stimuli[k].id == p.stimulus_id) p.trial.stimulus = static_cast<int>(k);
      plan.trials.push_back(p);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(file + ": " + e.what());
  }
  std::set<int> scheduled;
  for (const auto& p : plan.trials) scheduled.insert(p.trial.number);
  for (int t : ratings.rated_trials(session)) {
    if (!scheduled.count(t))
      throw Error(paths.ratings + ": session " + std::to_string(session) + " has a row for trial " +
                  std::to_string(t) +
                  ", which its schedule does not have; the file was edited by hand?");
    if (!plan.rated.insert(t).second)
      throw Error(paths.ratings + ": session " + std::to_string(session) +
                  " has two rows for trial " + std::to_string(t) +
                  "; the file was edited by hand, or two runs wrote into it");
  }
  plan.completed = static_cast<int>(plan.rated.size());
  return plan;
}

}  // namespace natlab::experiment
