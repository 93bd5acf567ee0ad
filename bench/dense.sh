#!/usr/bin/env bash
# Contact-dense speed, gdamp against LIGGGHTS 3.8.0 in one run, one core each (issue 23):
#
#   bench/dense.sh [bed|poly|box|both|all]      (default both: bed and box; all: the three)
#
# bed: 900 seed grains under gravity (0, 0, -9.81) in the 50 mm box, not driven (a 1e-5 m
#      wiggle), settled for 0.15 s, then 100000 steps timed, both at dt = 6.3539e-7 s (the seed's
#      old default; DT=... to change). gdamp: `gdamp bench` (best of REPEAT=1 runs); LIGGGHTS:
#      bench/liggghts/dense.in, the same scene inserted at rest and settled for the same time,
#      the "Loop time" of its second run.
# poly: the bed polydisperse: 1200 grains (the bed's solid volume) of r = 1.5 and 3 mm, half the
#      mass each (`particles.radius` discrete; LIGGGHTS: bench/liggghts/poly.in, two templates and
#      particledistribution/discrete), otherwise as bed.
# box: 900 seed grains, no gravity, the seed's drive, 2 periods (PERIODS=...) from grains
#      inserted at rest, at gdamp's default step for that scene; whole processes (gdamp run
#      with its MCAP log, best of REPEAT=1, its CPU time beside; LIGGGHTS with its insertion),
#      LIGGGHTS's loop time beside.
# LIGGGHTS at the skins in SKINS (default 0.5 and 0.25 mm), the ratio taken against the fastest.
# TIMER=example times gdamp's beds with crates/sim/examples/bed.rs instead of `gdamp bench`: the
# same scene and settling, thread CPU time, the settled state cached in /tmp, and no release
# build of the whole program (the box always runs `gdamp run`).
# Needs `apt-get install liggghts`; builds gdamp in release (target dir: $CARGO_TARGET_DIR or target).
set -euo pipefail
what=${1:-both}
cd "$(dirname "$0")/.."
timer=${TIMER:-bench}
if [ "$timer" = example ]; then
  cargo build --release --quiet -p gdamp-sim --example bed
else
  cargo build --release --quiet --bin gdamp
fi
g=${CARGO_TARGET_DIR:-target}/release/gdamp
bed_example=${CARGO_TARGET_DIR:-target}/release/examples/bed
skins=${SKINS:-0.0005 0.00025}
load() { uptime | sed 's/.*load average: //'; }
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(load)"
us() { sed -n 's/.*us_per_step=\([0-9.e+-]*\).*/\1/p'; }
# fastest LIGGGHTS run over the skins: prints "us_per_step skin wall_s core_share" (INPUT: the
# script; core_share: the process's CPU time over its wall time, 1 on an idle core)
liggghts_best() {
  local dt=$1 steps=$2; shift 2
  local best="" line u w c err
  for skin in $skins; do
    err=$(mktemp)
    line=$(INPUT=${INPUT:-dense.in} bench/liggghts/run.sh "$dt" "$steps" -var skin "$skin" "$@" 2>"$err" | tail -1)
    u=$(echo "$line" | us)
    w=$(sed -n 's/^process: wall \([0-9.]*\) s.*/\1/p' "$err")
    c=$(sed -n 's/^process: .*(\([0-9.]*\)% of one core).*/\1/p' "$err")
    echo "  liggghts skin $skin m: $u us/step, process wall $w s, $c% of one core ($(grep -o 'other processes used [0-9.]* cores' "$err"))" >&2
    rm -f "$err"
    if [ -z "$best" ] || awk -v a="$u" -v b="${best%% *}" 'BEGIN{exit !(a < b)}'; then best="$u $skin $w $(awk -v c="$c" 'BEGIN{print c/100}')"; fi
  done
  echo "$best"
}
# gdamp on a settled bed: `gdamp bench`, or the bed example (TIMER=example); prints its
# "us_per_step=..." line. Arguments: a name for the cached state, then the scene's keys.
gdamp_bed() {
  local name=$1; shift
  if [ "$timer" = example ]; then
    local best="" u k
    for k in $(seq "${REPEAT:-1}"); do
      u=$(BED_REPS=1 "$bed_example" 100000 "/tmp/gdamp-dense-$name-$dt.state" "$@" | tail -1 \
        | sed -n 's/^cpu \([0-9.]*\) us\/step.*/\1/p')
      if [ -z "$best" ] || awk -v a="$u" -v b="$best" 'BEGIN{exit !(a < b)}'; then best=$u; fi
    done
    echo "us_per_step=$best (bed example, thread CPU time, best of ${REPEAT:-1})"
  else
    local sets=() key
    for key in "$@"; do sets+=(--set "$key"); done
    $g bench "${sets[@]}" --form-time 0.15 --steps 100000 --repeat "${REPEAT:-1}" | tail -1
  fi
}
bed_keys=(particles.count=900 drive.amplitude=0.00001 'time.gravity=[0.0,0.0,-9.81]')
poly_keys=(particles.count=1200 'particles.radius={distribution="discrete",values=[0.0015,0.003],weights=[0.5,0.5]}')
# one settled bed against LIGGGHTS: name, LIGGGHTS script, then gdamp's keys
bed_against() {
  local name=$1 input=$2; shift 2
  dt=${DT:-6.3539e-7}
  settle=$(python3 -c "print(round(0.15 / $dt))")
  echo "settled $name: $*, dt = $dt s, settled 0.15 s ($settle steps), 100000 steps timed"
  gline=$(gdamp_bed "$name" "$@" "time.dt=$dt")
  echo "  gdamp: $gline"
  read -r lus lskin _ lshare < <(INPUT=$input liggghts_best "$dt" 100000 -var dttr "$dt" -var ntr "$settle" -var gravity 9.81 -var A 0.00001)
  gus=$(echo "$gline" | us)
  # on a loaded machine LIGGGHTS's loop time (wall clock) counts the time it waited for a core:
  # its loop time times its share of a core approximates its CPU time per step
  awk -v n="$name" -v g="$gus" -v l="$lus" -v s="$lskin" -v c="$lshare" 'BEGIN{printf "%s: gdamp %.2f us/step, LIGGGHTS %.2f us/step (skin %s m; x %.2f of a core: %.2f us of CPU): gdamp faster by %.2fx (%.2fx on CPU time)\n", n, g, l, s, c, l*c, l/g, l*c/g}'
  echo "load after the $name: $(load)"
}
if [ "$what" = bed ] || [ "$what" = both ] || [ "$what" = all ]; then
  bed_against bed dense.in "${bed_keys[@]}"
fi
if [ "$what" = poly ] || [ "$what" = all ]; then
  bed_against poly poly.in "${bed_keys[@]}" "${poly_keys[@]}"
fi
if [ "$what" = box ] || [ "$what" = both ] || [ "$what" = all ]; then
  periods=${PERIODS:-2}
  dt=$($g scene --set particles.count=900 | sed -n 's/^# runs at dt = \([^ ]*\) s.*/\1/p')
  steps=$(python3 -c "print(round($periods * 0.2 / $dt))")
  echo "driven dense box: 900 grains, $periods periods at gdamp's default dt = $dt s ($steps steps), from rest"
  # gdamp's whole process, best of REPEAT; its CPU time beside (the log is compressed and
  # written on a thread of its own, so a second core takes that part)
  gw="" gcpu=""
  for k in $(seq "${REPEAT:-1}"); do
    log=$(mktemp -d /tmp/dense-box.XXXXXX)
    /usr/bin/time -f "%e %U %S" -o "$log/time.txt" \
      $g run --set particles.count=900 --periods "$periods" -o "$log/box.mcap" > "$log/gdamp.txt" 2>&1
    read -r w u sy < "$log/time.txt"
    c=$(awk -v u="$u" -v s="$sy" 'BEGIN{print u + s}')
    echo "  gdamp: whole process $w s wall, $c s CPU ($(grep -m1 'mean eta' "$log/gdamp.txt" || true))"
    if [ -z "$gw" ] || awk -v a="$w" -v b="$gw" 'BEGIN{exit !(a < b)}'; then gw=$w gcpu=$c; fi
    rm -rf "$log"
  done
  read -r lus lskin lw _ < <(liggghts_best "$dt" "$steps" -var ntr 0)
  awk -v g="$gw" -v c="$gcpu" -v l="$lus" -v n="$steps" -v w="$lw" -v s="$lskin" 'BEGIN{
    printf "box: gdamp %.2f s (%.2f s CPU); LIGGGHTS (skin %s m) process %.1f s, loop %.1f s: gdamp faster by %.1fx (process) and %.1fx (loop)\n",
      g, c, s, w, l*n/1e6, w/g, l*n/1e6/g }'
  echo "load after the box: $(load)"
fi
