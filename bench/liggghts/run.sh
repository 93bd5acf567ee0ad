#!/usr/bin/env bash
# Time LIGGGHTS 3.8.0 on the seed scene (seed.in) for a given time step and step count.
#
#   bench/liggghts/run.sh DT STEPS [extra liggghts args, e.g. -var ntr 0 -var skin 0.001]
#
# Inserts the 507 particles, runs the transient (default: 1 period, 100000 steps at 2e-6 s),
# then STEPS steps at DT, and reports LIGGGHTS's own "Loop time" of that last run.
# stdout (last line):  liggghts_us_per_step=<x> steps=<n> dt=<dt>
# stderr: load, the timing breakdown of the measured run, the work directory (kept if KEEP=1).
# Serial: one MPI rank (processors 1 1 1). LIGGGHTS binary: $LIGGGHTS or `liggghts`.
# INPUT=dense.in runs that script of this directory instead of seed.in (bench/dense.sh).
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n '2,10p' "$0" >&2
  exit 2
fi
dt=$1; steps=$2; shift 2
here=$(cd "$(dirname "$0")" && pwd)
bin=${LIGGGHTS:-liggghts}
# without it a comparison would print gdamp's side alone, as if LIGGGHTS had not been asked
command -v "$bin" >/dev/null || { echo "error: '$bin' not found: apt-get install liggghts (or set LIGGGHTS=path)" >&2; exit 1; }
work=$(mktemp -d /tmp/liggghts-run.XXXXXX)
input=${INPUT:-seed.in}
cp "$here/$input" "$work/"
if [ -f "$here/box.stl" ]; then cp "$here/box.stl" "$work/"; else python3 "$here/gen_box.py" 50 "$work/box.stl"; fi
cd "$work"
busy() { awk '/^cpu /{print $2+$3+$4+$7+$8+$9, $5+$6}' /proc/stat; }  # busy idle jiffies
echo "load before: $(uptime)" >&2
b0=$(busy)
# (-screen none crashes 3.8.0 while reading the STL: it prints to a NULL screen)
/usr/bin/time -f "%e %U %S" -o time.txt \
  "$bin" -in "$input" -log log.liggghts -echo none -var dt "$dt" -var nsteps "$steps" "$@" > screen.txt \
  || { tail -20 screen.txt >&2; exit 1; }
b1=$(busy)
echo "load after:  $(uptime)" >&2
# CPU the other processes of the machine used meanwhile, in cores (2 on this machine)
read -r el us sy < time.txt
awk -v b0="$b0" -v b1="$b1" -v el="$el" -v us="$us" -v sy="$sy" -v hz="$(getconf CLK_TCK)" 'BEGIN{
  split(b0,a," "); split(b1,b," ");
  printf "process: wall %.1f s, cpu %.1f s (%.0f%% of one core); other processes used %.2f cores meanwhile\n",
    el, us+sy, 100*(us+sy)/el, ((b[1]-a[1])/hz-(us+sy))/el }' >&2
# the measured run is the last "Loop time" block of the log
loop=$(grep '^Loop time of' log.liggghts | tail -1)
awk '/^Loop time of/{blk=""} {blk=blk $0 "\n"} END{printf "%s", blk}' log.liggghts \
  | grep -E '^(Loop time|Pair|Neigh|Comm|Outpt|Other|Neighbor list builds|Dangerous)' >&2 || true
n=$(echo "$loop" | awk '{print $9}')
secs=$(echo "$loop" | awk '{print $4}')
if [ "$n" != "$steps" ]; then echo "last run had $n steps, expected $steps" >&2; exit 1; fi
if [ "${KEEP:-0}" = 1 ]; then echo "work dir: $work" >&2; else rm -rf "$work"; fi
awk -v s="$secs" -v n="$n" -v dt="$dt" 'BEGIN{printf "liggghts_us_per_step=%.3f steps=%d dt=%s\n", 1e6*s/n, n, dt}'
