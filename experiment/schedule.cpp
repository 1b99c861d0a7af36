#include "experiment/schedule.hpp"

#include <algorithm>
#include <random>

#include "core/error.hpp"

namespace natlab::experiment {
namespace {

// Unbiased draw in [0, bound), the same on every platform (std::uniform_int_distribution is not).
std::size_t draw(std::mt19937_64& rng, std::size_t bound) {
  std::uint64_t limit = UINT64_MAX - UINT64_MAX % bound, r;
  do r = rng();
  while (r >= limit);
  return static_cast<std::size_t>(r % bound);
}

void shuffle(std::vector<int>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[draw(rng, i)]);
}

// Can `counts` still be laid out without two equal neighbours when the last shown was `prev`?
bool arrangeable(const std::vector<int>& counts, int prev) {
  long total = 0;
  int most = 0;
  for (int c : counts) total += c, most = std::max(most, c);
  if (most > (total + 1) / 2) return false;
  return prev < 0 || counts[static_cast<std::size_t>(prev)] <= total / 2;
}

// A random order of `repetitions` copies of each stimulus with no stimulus twice in a row:
// each next trial is drawn (weighted by how many showings a stimulus has left) among those that
// differ from the previous trial and leave the rest arrangeable, so it never paints itself
// into a corner.
std::vector<int> random_order_without_repeats(int stimuli, int repetitions, std::mt19937_64& rng) {
  std::vector<int> counts(static_cast<std::size_t>(stimuli), repetitions), order;
  int prev = -1;
  const long total = static_cast<long>(stimuli) * repetitions;
  for (long step = 0; step < total; ++step) {
    std::vector<int> candidates;  // one entry per remaining showing
    for (int k = 0; k < stimuli; ++k) {
      auto uk = static_cast<std::size_t>(k);
      if (k == prev || counts[uk] == 0) continue;
      --counts[uk];
      bool ok = arrangeable(counts, k);
      ++counts[uk];
      if (ok) candidates.insert(candidates.end(), static_cast<std::size_t>(counts[uk]), k);
    }
    if (candidates.empty())
      throw Error("cannot order the trials without a stimulus twice in a row (too few stimuli)");
    prev = candidates[draw(rng, candidates.size())];
    --counts[static_cast<std::size_t>(prev)];
    order.push_back(prev);
  }
  return order;
}

}  // namespace

std::uint64_t participant_seed(std::uint64_t protocol_seed, const std::string& participant,
                               int session) {
  std::uint64_t h = 1469598103934665603ULL ^ protocol_seed;
  for (unsigned char c : participant) h = (h ^ c) * 1099511628211ULL;
  h = (h ^ static_cast<std::uint64_t>(session)) * 1099511628211ULL;
  return h;
}

Schedule make_schedule(const ScheduleSpec& spec, std::uint64_t seed) {
  if (spec.stimuli < 1) throw Error("the schedule needs at least one stimulus");
  if (spec.repetitions > 1 && spec.stimuli < 2)
    throw Error("a stimulus shown more than once needs at least 2 stimuli to avoid repeats");
  std::mt19937_64 rng(seed);
  Schedule s;

  std::vector<int> order = random_order_without_repeats(spec.stimuli, spec.repetitions, rng);

  std::vector<int> shown(static_cast<std::size_t>(spec.stimuli), 0);
  for (std::size_t i = 0; i < order.size(); ++i) {
    Trial t;
    t.number = static_cast<int>(i) + 1;
    t.block = spec.break_every > 0 ? static_cast<int>(i) / spec.break_every + 1 : 1;
    t.stimulus = order[i];
    t.repetition = ++shown[static_cast<std::size_t>(order[i])];
    s.trials.push_back(t);
  }

  // Practice: distinct stimuli where possible, drawn with their own stream of the same seed.
  std::vector<int> pool;
  for (int k = 0; k < spec.stimuli; ++k) pool.push_back(k);
  shuffle(pool, rng);
  for (int p = 0; p < spec.practice_trials; ++p) {
    Trial t;
    t.practice = true;
    t.stimulus = pool[static_cast<std::size_t>(p) % pool.size()];
    t.repetition = 1;
    s.practice.push_back(t);
  }
  return s;
}

}  // namespace natlab::experiment
