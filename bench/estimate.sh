#!/usr/bin/env bash
# The cost estimate against what runs take: each row of BENCHMARKS.md's "The cost estimate"
# table run as users run it (`gdamp run`, release build, one thread, recording its log), and
# `gdamp analyze`'s "cost per period" line (the estimate the log carries against the run's own
# wall time and log size):
#
#   bench/estimate.sh [fit|held|fill|all]     (default: all)
#
# "fit" are the rows crates/run/src/estimate.rs's constants are fitted on, "held" the held-out
# rows, "fill" the fill study's dense rows (fixtures/studies/fill.toml's scenes, 2 periods).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
g=$PWD/target/release/gdamp
which=${1:-all}
out=$(mktemp -d /tmp/estimate.XXXXXX)
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(uptime | sed 's/.*load average: //')"
printf '%-34s %-5s %8s %9s %9s %6s %9s %9s %6s\n' row role periods "wall est" "taken" ratio "log est" written ratio
row() { # name role periods [scene] -- sets...
  local name=$1 role=$2 periods=$3; shift 3
  local scene=()
  if [ "${1:-}" != "--" ] && [ -n "${1:-}" ]; then scene=("$1"); shift; fi
  [ "${1:-}" = "--" ] && shift
  local sets=()
  for s in "$@"; do sets+=(--set "$s"); done
  case $which in all|"$role") ;; *) return ;; esac
  (cd "$out" && $g run "${scene[@]}" "${sets[@]}" --periods "$periods" -o "$out/$name.mcap" > "$out/$name.txt" 2>&1)
  $g analyze "$out/$name.mcap" | sed -n 's/^cost per period: wall \([^ ]*\) s estimated, \([^ ]*\) s taken (actual \([^x]*\)x the estimate); log \([^ ]*\) MB estimated, \([^ ]*\) MB written (actual \([^x]*\)x.*/\1 \2 \3 \4 \5 \6/p' |
    { read -r we wt wr le lw lr; printf '%-34s %-5s %8s %9s %9s %6s %9s %9s %6s\n' "$name" "$role" "$periods" "$we" "$wt" "$wr" "$le" "$lw" "$lr"; }
  rm -f "$out/$name.mcap"
}
seed=fixtures/scenes/seed.toml
gravity='time.gravity=[0.0,0.0,-9.81]'
row seed-200 fit 200
row small-fast fit 20 "$PWD/fixtures/scenes/small-fast.toml"
row two-cavities fit 20 "$PWD/fixtures/scenes/two-cavities.toml"
row grains-1000 fit 20 -- particles.count=1000
row e-0.3 fit 5 -- material.restitution=0.3
row e-0.6 fit 10 -- material.restitution=0.6
row gravity-900-gamma-1.29 fit 5 -- particles.count=900 "$gravity"
row gravity-gamma-5 fit 10 -- drive.amplitude=0.05 "$gravity"
row small-fast-hexagon held 20 "$PWD/fixtures/scenes/small-fast.toml" -- "container.mesh=$PWD/fixtures/meshes/hexagon.stl"
row mu-0 held 20 -- material.friction=0.0
row a-30mm held 20 -- drive.amplitude=0.03
row f-10hz held 20 -- drive.frequency=10.0
row grains-300 held 20 -- particles.count=300
row hertz held 20 -- contact.model=hertz
row e-0.45 held 5 -- material.restitution=0.45
row gravity-gamma-2.5 held 10 -- drive.amplitude=0.025 "$gravity"
row mu-0.4-a-8mm held 20 -- material.friction=0.4 drive.amplitude=0.008
row grains-700-30hz held 10 -- particles.count=700 drive.frequency=30.0
for f in 0.35 0.45 0.5 0.55; do row "fill-$f-a-12.8mm" fill 2 -- particles.solid_fraction=$f drive.amplitude=0.0128; done
for f in 0.3 0.4 0.45 0.5; do row "fill-$f-a-30mm" fill 2 -- particles.solid_fraction=$f drive.amplitude=0.03; done
echo "load after: $(uptime | sed 's/.*load average: //')"
rm -rf "$out"
