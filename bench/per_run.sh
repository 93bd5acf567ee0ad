#!/usr/bin/env bash
# One whole run of the seed scene, gdamp against LIGGGHTS 3.8.0 at the same time step for the
# same periods, back to back:
#
#   bench/per_run.sh [PERIODS] [DT]     (defaults: 5 periods; DT = gdamp's default for the seed)
#
# Both start from grains inserted at rest and run PERIODS drive periods at DT. gdamp: `gdamp run`
# (release build, recording its MCAP log as users run it), process wall time. LIGGGHTS:
# bench/liggghts/run.sh with no transient (-var ntr 0), its "Loop time" of the run, with the
# thesis's 5 mm skin and with 1, 0.5 and 0.25 mm skins (SKINS="..." to change), the ratio
# taken against the fastest; its insertion is not counted. One core each. Needs `apt-get install liggghts`.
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
# LIGGGHTS's fastest skin depends on the step: try the thesis's and three smaller ones
best=""; best_us=""
for skin in ${SKINS:-0.005 0.001 0.0005 0.00025}; do
  line=$(bench/liggghts/run.sh "$dt" "$steps" -var ntr 0 -var skin "$skin" 2>/dev/null | tail -1)
  u=$(echo "$line" | sed -n 's/.*us_per_step=\([0-9.e+-]*\).*/\1/p')
  echo "liggghts skin $skin m: $line"
  if [ -z "$best_us" ] || awk -v a="$u" -v b="$best_us" 'BEGIN{exit !(a < b)}'; then best=$skin; best_us=$u; fi
done
echo "load after: $(uptime | sed 's/.*load average: //')"
awk -v g="$gw" -v a="$best_us" -v n="$steps" -v s="$best" 'BEGIN{
  printf "gdamp %.2f s; LIGGGHTS at its fastest skin (%s m) %.1f s; gdamp faster by %.1fx\n",
    g, s, a*n/1e6, a*n/1e6/g }'
rm -rf "$log"
