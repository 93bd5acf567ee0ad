#!/usr/bin/env bash
# A settled 10^4-grain damper (bench/damper.toml) on 1 and 2 threads, identical grains and grains
# that differ (bidisperse: r = 1.5 and 3 mm at half the mass each), from one formed state each,
# alternating the pools in one process (crates/sim/examples/threads.rs: wall clock and the
# process's CPU time per particle-step, best of REPS; the end state's bits must match on both).
#
#   bench/threads.sh [STEPS]     (default 300 timed steps, REPS=3; WHAT="identical bidisperse"
#                                 for both: the bidisperse bed's small grains overlap past the
#                                 limit at this forming step, so it is not run by default)
#
# The states are formed once (0.2 s at restitution 0.3 and dt = 2.54e-6 s, as bench/layer.toml
# forms its layer) and cached in $CARGO_TARGET_DIR (damper.state, damper-bi.state). Two threads
# need two free cores: the script prints the load before and after.
set -euo pipefail
steps=${1:-300}
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet -p gdamp-sim --example threads
ex=$CARGO_TARGET_DIR/release/examples/threads
load() { uptime | sed 's/.*load average: //'; }
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(load)"
bi='particles.radius={distribution="discrete",values=[0.0015,0.003],weights=[0.5,0.5]}'
for what in ${WHAT:-identical}; do
  if [ $what = identical ]; then
    out=$("$ex" "$steps" "$CARGO_TARGET_DIR/damper.state" bench/damper.toml)
  else
    out=$("$ex" "$steps" "$CARGO_TARGET_DIR/damper-bi.state" bench/damper.toml "$bi")
  fi
  echo "$out" | sed "s/^/$what: /"
  best() { echo "$out" | grep "^threads $1 " | sed 's/.* wall \([0-9.]*\) ns.*/\1/' | sort -g | head -1; }
  bits=$(echo "$out" | sed 's/.*bits //' | sort -u | wc -l)
  [ "$bits" = 1 ] || { echo "error: $what: the end state differs between the pools" >&2; exit 1; }
  awk -v a="$(best 1)" -v b="$(best 2)" -v w="$what" \
    'BEGIN{printf "%s: best wall ns per particle-step: 1 thread %.1f, 2 threads %.1f, speed-up %.2fx\n", w, a, b, a / b}'
done
echo "load after: $(load)"
