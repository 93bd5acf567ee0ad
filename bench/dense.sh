#!/usr/bin/env bash
# Contact-dense speed, gdamp against LIGGGHTS 3.8.0 in one run, one core each (issue 23):
#
#   bench/dense.sh [bed|box|both]      (default both)
#
# bed: 900 seed grains under gravity (0, 0, -9.81) in the 50 mm box, not driven (a 1e-5 m
#      wiggle), settled for 0.15 s, then 100000 steps timed, both at dt = 6.3539e-7 s (the seed's
#      old default; DT=... to change). gdamp: `gdamp bench` (best of REPEAT=1 runs); LIGGGHTS:
#      bench/liggghts/dense.in, the same scene inserted at rest and settled for the same time,
#      the "Loop time" of its second run.
# box: 900 seed grains, no gravity, the seed's drive, 2 periods (PERIODS=...) from grains
#      inserted at rest, at gdamp's default step for that scene; whole processes (gdamp run
#      with its MCAP log; LIGGGHTS with its insertion), LIGGGHTS's loop time beside.
# LIGGGHTS at the skins in SKINS (default 0.5 and 0.25 mm), the ratio taken against the fastest.
# Needs `apt-get install liggghts`; builds gdamp in release (target dir: $CARGO_TARGET_DIR or target).
set -euo pipefail
what=${1:-both}
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin gdamp
g=${CARGO_TARGET_DIR:-target}/release/gdamp
skins=${SKINS:-0.0005 0.00025}
load() { uptime | sed 's/.*load average: //'; }
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(load)"
us() { sed -n 's/.*us_per_step=\([0-9.e+-]*\).*/\1/p'; }
# fastest LIGGGHTS run over the skins: prints "us_per_step skin wall_s"
liggghts_best() {
  local dt=$1 steps=$2; shift 2
  local best="" line u w err
  for skin in $skins; do
    err=$(mktemp)
    line=$(INPUT=dense.in bench/liggghts/run.sh "$dt" "$steps" -var skin "$skin" "$@" 2>"$err" | tail -1)
    u=$(echo "$line" | us)
    w=$(sed -n 's/^process: wall \([0-9.]*\) s.*/\1/p' "$err")
    echo "  liggghts skin $skin m: $u us/step, process wall $w s ($(grep -o 'other processes used [0-9.]* cores' "$err"))" >&2
    rm -f "$err"
    if [ -z "$best" ] || awk -v a="$u" -v b="${best%% *}" 'BEGIN{exit !(a < b)}'; then best="$u $skin $w"; fi
  done
  echo "$best"
}
if [ "$what" = bed ] || [ "$what" = both ]; then
  dt=${DT:-6.3539e-7}
  settle=$(python3 -c "print(round(0.15 / $dt))")
  echo "settled bed: 900 grains, gravity, dt = $dt s, settled 0.15 s ($settle steps), 100000 steps timed"
  gline=$($g bench --set particles.count=900 --set drive.amplitude=0.00001 --set 'time.gravity=[0.0,0.0,-9.81]' \
    --set time.dt="$dt" --form-time 0.15 --steps 100000 --repeat "${REPEAT:-1}" | tail -1)
  echo "  gdamp: $gline"
  read -r lus lskin _ < <(liggghts_best "$dt" 100000 -var dttr "$dt" -var ntr "$settle" -var gravity 9.81 -var A 0.00001)
  gus=$(echo "$gline" | us)
  awk -v g="$gus" -v l="$lus" -v s="$lskin" 'BEGIN{printf "bed: gdamp %.2f us/step, LIGGGHTS %.2f us/step (skin %s m): gdamp faster by %.2fx\n", g, l, s, l/g}'
  echo "load after the bed: $(load)"
fi
if [ "$what" = box ] || [ "$what" = both ]; then
  periods=${PERIODS:-2}
  dt=$($g scene --set particles.count=900 | sed -n 's/^# runs at dt = \([^ ]*\) s.*/\1/p')
  steps=$(python3 -c "print(round($periods * 0.2 / $dt))")
  echo "driven dense box: 900 grains, $periods periods at gdamp's default dt = $dt s ($steps steps), from rest"
  log=$(mktemp -d /tmp/dense-box.XXXXXX)
  start=$(date +%s.%N)
  $g run --set particles.count=900 --periods "$periods" -o "$log/box.mcap" > "$log/gdamp.txt" 2>&1
  gw=$(python3 -c "print($(date +%s.%N) - $start)")
  echo "  gdamp: whole process $gw s ($(grep -m1 'mean eta' "$log/gdamp.txt" || true))"
  rm -rf "$log"
  read -r lus lskin lw < <(liggghts_best "$dt" "$steps" -var ntr 0)
  awk -v g="$gw" -v l="$lus" -v n="$steps" -v w="$lw" -v s="$lskin" 'BEGIN{
    printf "box: gdamp %.2f s; LIGGGHTS (skin %s m) process %.1f s, loop %.1f s: gdamp faster by %.1fx (process) and %.1fx (loop)\n",
      g, s, w, l*n/1e6, w/g, l*n/1e6/g }'
  echo "load after the box: $(load)"
fi
