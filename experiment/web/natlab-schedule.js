// The trial schedule of the lab app (experiment/schedule.cpp), ported to the browser: the same
// seed gives the same order, trial for trial. std::mt19937_64 and the unbiased draw are
// reproduced exactly with BigInt; the web tests (tests/web/) compare this file's schedules with
// the C++ ones. Works as a browser script (window.natlabSchedule) and as a Node module.
(function (root) {
  "use strict";
  const MASK = (1n << 64n) - 1n;
  const UINT64_MAX = MASK;

  // std::mt19937_64: the 64-bit Mersenne Twister with the standard's parameters.
  class MersenneTwister64 {
    constructor(seed) {
      this.n = 312;
      this.mt = new Array(this.n);
      this.mt[0] = BigInt.asUintN(64, BigInt(seed));
      for (let i = 1; i < this.n; ++i) {
        const prev = this.mt[i - 1];
        this.mt[i] = (6364136223846793005n * (prev ^ (prev >> 62n)) + BigInt(i)) & MASK;
      }
      this.index = this.n;
    }
    twist() {
      const n = this.n, m = 156, mt = this.mt;
      const upper = 0xffffffff80000000n, lower = 0x7fffffffn, a = 0xb5026f5aa96619e9n;
      for (let i = 0; i < n; ++i) {
        const x = (mt[i] & upper) | (mt[(i + 1) % n] & lower);
        let xa = x >> 1n;
        if (x & 1n) xa ^= a;
        mt[i] = mt[(i + m) % n] ^ xa;
      }
      this.index = 0;
    }
    next() {
      if (this.index >= this.n) this.twist();
      let y = this.mt[this.index++];
      y ^= (y >> 29n) & 0x5555555555555555n;
      y ^= (y << 17n) & 0x71d67fffeda60000n;
      y ^= (y << 37n) & 0xfff7eee000000000n;
      y ^= y >> 43n;
      return y & MASK;
    }
  }

  // Unbiased draw in [0, bound), as schedule.cpp's draw().
  function draw(rng, bound) {
    const b = BigInt(bound);
    const limit = UINT64_MAX - (UINT64_MAX % b);
    let r;
    do r = rng.next(); while (r >= limit);
    return Number(r % b);
  }

  function shuffle(v, rng) {
    for (let i = v.length; i > 1; --i) {
      const j = draw(rng, i);
      const t = v[i - 1];
      v[i - 1] = v[j];
      v[j] = t;
    }
  }

  function arrangeable(counts, prev) {
    let total = 0, most = 0;
    for (const c of counts) {
      total += c;
      most = Math.max(most, c);
    }
    if (most > Math.floor((total + 1) / 2)) return false;
    return prev < 0 || counts[prev] <= Math.floor(total / 2);
  }

  function randomOrderWithoutRepeats(stimuli, repetitions, rng) {
    const counts = new Array(stimuli).fill(repetitions), order = [];
    let prev = -1;
    const total = stimuli * repetitions;
    for (let step = 0; step < total; ++step) {
      const candidates = [];
      for (let k = 0; k < stimuli; ++k) {
        if (k === prev || counts[k] === 0) continue;
        --counts[k];
        const ok = arrangeable(counts, k);
        ++counts[k];
        if (ok) for (let c = 0; c < counts[k]; ++c) candidates.push(k);
      }
      if (candidates.length === 0) throw new Error("cannot order the trials without a stimulus twice in a row (too few stimuli)");
      prev = candidates[draw(rng, candidates.length)];
      --counts[prev];
      order.push(prev);
    }
    return order;
  }

  // The protocol seed mixed with the participant ID (its UTF-8 bytes) and session number (FNV-1a),
  // as participant_seed() in schedule.cpp. Returns a BigInt.
  function participantSeed(protocolSeed, participant, session) {
    let h = 1469598103934665603n ^ BigInt.asUintN(64, BigInt(protocolSeed));
    for (const c of new TextEncoder().encode(participant)) h = ((h ^ BigInt(c)) * 1099511628211n) & MASK;
    h = ((h ^ BigInt.asUintN(64, BigInt(session))) * 1099511628211n) & MASK;
    return h;
  }

  function breakAfter(number, total, breakEvery) {
    return breakEvery > 0 && number % breakEvery === 0 && number < total;
  }

  // spec: {stimuli, repetitions, practice_trials, break_every}; seed: BigInt or number.
  // Returns {practice: [trial], trials: [trial]}, trial = {number, block, stimulus, repetition, practice}.
  function makeSchedule(spec, seed) {
    if (spec.stimuli < 1) throw new Error("the schedule needs at least one stimulus");
    if (spec.repetitions > 1 && spec.stimuli < 2) throw new Error("a stimulus shown more than once needs at least 2 stimuli to avoid repeats");
    const rng = new MersenneTwister64(seed);
    const order = randomOrderWithoutRepeats(spec.stimuli, spec.repetitions, rng);
    const shown = new Array(spec.stimuli).fill(0), trials = [];
    for (let i = 0; i < order.length; ++i) {
      trials.push({
        number: i + 1,
        block: spec.break_every > 0 ? Math.floor(i / spec.break_every) + 1 : 1,
        stimulus: order[i],
        repetition: ++shown[order[i]],
        practice: false,
      });
    }
    const pool = [];
    for (let k = 0; k < spec.stimuli; ++k) pool.push(k);
    shuffle(pool, rng);
    const practice = [];
    for (let p = 0; p < spec.practice_trials; ++p)
      practice.push({ number: 0, block: 0, stimulus: pool[p % pool.length], repetition: 1, practice: true });
    return { practice, trials };
  }

  const api = { MersenneTwister64, participantSeed, makeSchedule, breakAfter };
  if (typeof module !== "undefined" && module.exports) module.exports = api;
  else root.natlabSchedule = api;
})(typeof window !== "undefined" ? window : this);
