#!/usr/bin/env bash
# Large-scene speed and thread scaling: the seed's material and solid fraction (0.136) with 10^5
# particles in a 0.29 m cube, on 1 and 2 threads, per particle against the seed scene measured
# in the same run.
#
#   bench/scaling.sh [STEPS]     (default 2000 timed steps after 0.005 periods of forming)
set -euo pipefail
steps=${1:-2000}
cd "$(dirname "$0")/.."
cargo build --release --quiet
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(uptime | sed 's/.*load average: //')"
big=(--set particles.count=100000 --set "container.size=[0.29,0.29,0.29]" --form-periods 0.005 --steps "$steps" --repeat 2)
seed=$(RAYON_NUM_THREADS=1 ./target/release/gdamp bench --steps 100000 --repeat 3 | tail -1)
one=$(RAYON_NUM_THREADS=1 ./target/release/gdamp bench "${big[@]}" | tail -1)
two=$(RAYON_NUM_THREADS=2 ./target/release/gdamp bench "${big[@]}" | tail -1)
echo "seed (507):      $seed"
echo "1e5, 1 thread:   $one"
echo "1e5, 2 threads:  $two"
echo "load after: $(uptime | sed 's/.*load average: //')"
ps() { echo "$1" | sed -n 's/.*particle_steps_per_s=\([0-9.e+-]*\).*/\1/p'; }
awk -v s="$(ps "$seed")" -v a="$(ps "$one")" -v b="$(ps "$two")" 'BEGIN{
  printf "ns per particle-step: seed %.2f; 1e5 on 1 thread %.2f, on 2 threads %.2f (speed-up %.2fx)\n", 1e9/s, 1e9/a, 1e9/b, b/a }'
