#!/usr/bin/env bash
# Frame timing of the study app: a simulated session (every stimulus once, played once) at
# 1920×1080, drawing every frame live, as fast as possible. Prints the render time per frame
# (draw + swap + glFinish; median and 99th percentile) against the 16.7 ms budget of 60 Hz.
# Usage: scripts/bench-study.sh [BUILD] [WIDTHxHEIGHT]
set -euo pipefail
build=${1:-build}
size=${2:-1920x1080}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
root=$(cd "$(dirname "$0")/.." && pwd)
cat > "$work/bench.toml" <<TOML
[session]
repetitions = 1
plays_per_trial = 1
practice_trials = 0
fixation_ms = 0
inter_trial_interval_ms = 0
TOML
"$build/natlab" stimuli build "$root/protocols/naturalness.toml" --out "$work/stimuli" >/dev/null
[[ -n "${DISPLAY:-}" ]] || export SDL_VIDEODRIVER=${SDL_VIDEODRIVER:-offscreen}
echo "study app, $size, 45 stimuli × 240 frames, live rendering (driver: ${SDL_VIDEODRIVER:-x11})"
"$build/natlab" run "$work/bench.toml" --stimuli "$work/stimuli" --participant bench --data "$work/data" \
  --windowed --size "$size" --simulate 1 --fast | grep '^timing'
echo "budget at 60 Hz: 16.7 ms per frame"
