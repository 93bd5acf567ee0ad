#!/usr/bin/env bash
# Speed of gdamp against the seed's tool, LIGGGHTS 3.8.0, on the seed scene, in one run:
#
#   bench/compare.sh [DT] [STEPS]        (defaults: 1e-7 s, 200000 steps)
#
# Runs `gdamp bench` (release build; state formed for one period at DT) and
# bench/liggghts/run.sh (state formed for one period at 2e-6 s) back to back, each measured on
# the same number of steps at DT, and prints both figures and their ratio. LIGGGHTS is run with
# the thesis's 5 mm neighbour skin and with a 1 mm skin (its faster setting); gdamp with its own
# default skin (0.1 radius). Needs `apt-get install liggghts`. One core each (gdamp's seed scene
# is below its parallel threshold; LIGGGHTS runs one MPI rank).
set -euo pipefail
dt=${1:-1e-7}; steps=${2:-200000}
cd "$(dirname "$0")/.."
cargo build --release --quiet
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(uptime | sed 's/.*load average: //')"
g=$(${CARGO_TARGET_DIR:-target}/release/gdamp bench --steps "$steps" --repeat 3 --set time.dt="$dt" | tail -1)
echo "gdamp:            $g"
l5=$(bench/liggghts/run.sh "$dt" "$steps" 2>/dev/null | tail -1)
echo "liggghts skin 5mm: $l5"
l1=$(bench/liggghts/run.sh "$dt" "$steps" -var skin 0.001 2>/dev/null | tail -1)
echo "liggghts skin 1mm: $l1"
echo "load after: $(uptime | sed 's/.*load average: //')"
us() { echo "$1" | sed -n 's/.*us_per_step=\([0-9.e+-]*\).*/\1/p'; }
awk -v g="$(us "$g")" -v a="$(us "$l5")" -v b="$(us "$l1")" 'BEGIN{
  printf "gdamp %.3f us/step; LIGGGHTS %.3f (5 mm skin) and %.3f (1 mm skin) us/step; speed-up %.1fx and %.1fx\n", g, a, b, a/g, b/g }'
