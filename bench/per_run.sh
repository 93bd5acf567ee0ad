#!/usr/bin/env bash
# One whole run of the seed scene, gdamp against LIGGGHTS 3.8.0 at the same time step for the
# same periods, back to back:
#
#   bench/per_run.sh [PERIODS] [DT]     (defaults: 5 periods; DT = gdamp's default for the seed)
#
# Both start from grains inserted at rest and run PERIODS drive periods at DT. gdamp: `gdamp run`
# (release build, recording its MCAP log as users run it), process wall time. LIGGGHTS:
# bench/liggghts/run.sh with no transient (-var ntr 0), its "Loop time" of the run, with the
# thesis's 5 mm skin and with a 1 mm skin (its faster setting); its insertion is not counted.
# One core each. Needs `apt-get install liggghts`.
set -euo pipefail
periods=${1:-5}
cd "$(dirname "$0")/.."
cargo build --release --quiet
g=./target/release/gdamp
dt=${2:-$($g scene | sed -n 's/^# runs at dt = \([^ ]*\) s.*/\1/p')}
steps=$(python3 -c "print(round($periods * 0.2 / $dt))")
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(uptime | sed 's/.*load average: //')"
echo "seed scene, $periods periods at dt = $dt s ($steps steps)"
log=$(mktemp -d /tmp/per-run.XXXXXX)
start=$(date +%s.%N)
$g run --set time.dt="$dt" --periods "$periods" -o "$log/seed.mcap" > "$log/gdamp.txt" 2>&1
gw=$(python3 -c "print($(date +%s.%N) - $start)")
grep "mean eta" "$log/gdamp.txt" || true
echo "gdamp:             wall $gw s"
l5=$(bench/liggghts/run.sh "$dt" "$steps" -var ntr 0 2>/dev/null | tail -1)
l1=$(bench/liggghts/run.sh "$dt" "$steps" -var ntr 0 -var skin 0.001 2>/dev/null | tail -1)
echo "liggghts skin 5mm: $l5"
echo "liggghts skin 1mm: $l1"
echo "load after: $(uptime | sed 's/.*load average: //')"
us() { echo "$1" | sed -n 's/.*us_per_step=\([0-9.e+-]*\).*/\1/p'; }
awk -v g="$gw" -v a="$(us "$l5")" -v b="$(us "$l1")" -v n="$steps" 'BEGIN{
  printf "gdamp %.1f s; LIGGGHTS %.1f s (5 mm skin), %.1f s (1 mm skin); gdamp faster by %.1fx and %.1fx\n",
    g, a*n/1e6, b*n/1e6, a*n/1e6/g, b*n/1e6/g }'
rm -rf "$log"
