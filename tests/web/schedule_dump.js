// Prints the schedules of experiment/web/natlab-schedule.js for the cases in argv[3] (a JSON file:
// [{stimuli, repetitions, practice_trials, break_every, protocol_seed, participant, session}]), as
// JSON: [{seed, trials: [[stimulus, repetition, block]...], practice: [stimulus...]}]. For
// tests/web/web_export_test.cpp, which compares them with experiment/schedule.cpp's.
const fs = require("fs");
const schedule = require(process.argv[2]);
const cases = JSON.parse(fs.readFileSync(process.argv[3], "utf8"));
const out = cases.map((c) => {
  const seed = schedule.participantSeed(BigInt(c.protocol_seed), c.participant, c.session);
  const s = schedule.makeSchedule(c, seed);
  return {
    seed: seed.toString(),
    trials: s.trials.map((t) => [t.stimulus, t.repetition, t.block]),
    practice: s.practice.map((t) => t.stimulus),
    breaks: s.trials.filter((t) => schedule.breakAfter(t.number, s.trials.length, c.break_every)).map((t) => t.number),
  };
});
process.stdout.write(JSON.stringify(out));
