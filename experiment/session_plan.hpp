#pragma once
// Which session a `natlab run` starts or resumes, with which trials. Plain C++ over the
// participant's data folder: the schedule of every session is stored in its session JSON
// when it starts, so a resumed session continues with exactly the trials that were not
// rated, whatever happens to seeds or code in between.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiment/data_log.hpp"
#include "experiment/schedule.hpp"
#include "experiment/session_protocol.hpp"

namespace natlab::experiment {

struct StimulusEntry {
  std::string id, category;
};

struct PlannedTrial {
  Trial trial;
  std::string stimulus_id;
};

struct SessionPlan {
  int session = 1;
  bool resumed = false;
  std::uint64_t seed = 0;
  std::vector<PlannedTrial> practice;
  std::vector<PlannedTrial> trials;  // the whole schedule of the session
  int completed = 0;                 // trials already rated (on disk)
  std::set<int> rated;  // their trial numbers (a torn row in the middle is not among them)
  int break_every = 0;
};

struct UnfinishedSession {
  int session = 0;
  int rated = 0, total = 0;
};

// The participant's most recent session if it has trials left. A session whose every trial is
// rated is complete, whatever its JSON says (a kill on the end screen, a full disk at the end).
std::optional<UnfinishedSession> find_unfinished_session(const ParticipantPaths& paths,
                                                         const RatingsFile& ratings);
// Sessions of the participant with every trial rated.
std::vector<int> completed_sessions(const ParticipantPaths& paths, const RatingsFile& ratings);
// "" when the texts are equal, else the first differing lines, for a refusal to resume a
// session with an edited protocol ("line 3: 'repetitions = 3' when the session started, now 'repetitions = 2'").
std::string protocol_difference(const std::string& started_with, const std::string& now);
int next_session_number(const ParticipantPaths& paths, const RatingsFile& ratings);

SessionPlan plan_new_session(const SessionProtocol& protocol,
                             const std::vector<StimulusEntry>& stimuli,
                             const std::string& participant, int session);
// Throws natlab::Error when the stored schedule names stimuli the set does not have, or the
// ratings on disk do not match it.
SessionPlan plan_resumed_session(const ParticipantPaths& paths, const RatingsFile& ratings,
                                 int session, const std::vector<StimulusEntry>& stimuli);

// The schedule part of a session JSON, and back.
nlohmann::json schedule_json(const SessionPlan& plan);

}  // namespace natlab::experiment
