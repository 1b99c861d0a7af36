#pragma once
// Which session a `natlab run` starts or resumes, with which trials. Plain C++ over the
// participant's data folder: the schedule of every session is stored in its session JSON
// when it starts, so a resumed session continues with exactly the trials that were not
// rated, whatever happens to seeds or code in between.
#include <optional>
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
  int break_every = 0;
};

struct UnfinishedSession {
  int session = 0;
  int rated = 0, total = 0;
};

// The participant's most recent session if it was not completed and has trials left.
std::optional<UnfinishedSession> find_unfinished_session(const ParticipantPaths& paths, const RatingsFile& ratings);
int next_session_number(const ParticipantPaths& paths, const RatingsFile& ratings);

SessionPlan plan_new_session(const SessionProtocol& protocol, const std::vector<StimulusEntry>& stimuli,
                             const std::string& participant, int session);
// Throws natlab::Error when the stored schedule names stimuli the set does not have, or the
// ratings on disk do not match it.
SessionPlan plan_resumed_session(const ParticipantPaths& paths, const RatingsFile& ratings, int session,
                                 const std::vector<StimulusEntry>& stimuli);

// The schedule part of a session JSON, and back.
nlohmann::json schedule_json(const SessionPlan& plan);

}  // namespace natlab::experiment
