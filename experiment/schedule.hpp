#pragma once
// The trial schedule of one session: which stimulus each trial shows, in a seeded random
// order with no stimulus twice in a row, where the breaks fall, and where a resumed session
// picks up. Plain C++: no display involved.
#include <cstdint>
#include <string>
#include <vector>

namespace natlab::experiment {

struct Trial {
  int number = 0;    // 1-based, over the main trials of the session (practice trials: 0)
  int block = 0;     // 1-based block; a break separates blocks (practice: 0)
  int stimulus = 0;  // index into the session's stimulus list
  int repetition =
      0;  // 1-based: how many times this stimulus has been shown so far, this one included
  bool practice = false;
};

struct ScheduleSpec {
  int stimuli = 0;
  int repetitions = 3;
  int practice_trials = 0;
  int break_every = 0;  // trials per block; 0: one block
};

// The break rule: a break follows main trial `number` (1-based) of `total` every `break_every`
// trials, but never after the last one.
inline bool break_after(int number, int total, int break_every) {
  return break_every > 0 && number % break_every == 0 && number < total;
}

// The seed of a participant's schedule: the protocol seed mixed with the participant ID and
// session number, so every participant (and session) gets their own order, reproducibly.
std::uint64_t participant_seed(std::uint64_t protocol_seed, const std::string& participant,
                               int session);

struct Schedule {
  std::vector<Trial> practice;
  std::vector<Trial> trials;  // the main trials, in order
};

Schedule make_schedule(const ScheduleSpec& spec, std::uint64_t seed);

}  // namespace natlab::experiment
