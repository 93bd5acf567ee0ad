#!/usr/bin/env bash
# Large-scene speed and thread scaling: a formed layer of 10^5 grains (bench/layer.toml: the seed's
# material under gravity, settled on the floor of a wide box) on 1 and 2 threads, per
# particle-step against the seed scene measured in the same run (before and after), with the
# contacts per grain of the timed state.
#
#   bench/scaling.sh [STEPS]     (default 300 timed steps, best of 2, after forming 0.12 s)
#
# The layer is formed once (0.12 s of simulated time at the forming overrides below, see
# bench/layer.toml; on rayon's global pool, RAYON_NUM_THREADS or one thread per core), then
# timed from that state on pools of 1 and 2 threads, alternating (`gdamp bench --threads 1,2`).
# The engine's results must not depend on the thread count: the script checks that both
# timed runs end with the same contacts and listed pairs.
set -euo pipefail
steps=${1:-300}
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet -p gdamp
gdamp=$CARGO_TARGET_DIR/release/gdamp
echo "machine: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores); load: $(uptime | sed 's/.*load average: //')"
form=(--form-time 0.12 --form-set material.restitution=0.3 --form-set time.dt=2.54e-6
      --form-set limits.energy_tolerance=1)
layer=(bench/layer.toml "${form[@]}" --steps "$steps" --repeat 2)
seed_before=$(RAYON_NUM_THREADS=1 "$gdamp" bench --steps 100000 --repeat 3 | tail -1)
both=$("$gdamp" bench "${layer[@]}" --threads 1,2)
one=$(echo "$both" | grep ' threads=1 ')
two=$(echo "$both" | grep ' threads=2 ')
seed_after=$(RAYON_NUM_THREADS=1 "$gdamp" bench --steps 100000 --repeat 3 | tail -1)
echo "seed (507), before:  $seed_before"
echo "layer 1e5, 1 thread:  $one"
echo "layer 1e5, 2 threads: $two"
echo "seed (507), after:   $seed_after"
echo "load after: $(uptime | sed 's/.*load average: //')"
field() { echo "$2" | sed -n "s/.* $1=\([0-9.e+-]*\).*/\1/p"; }
for key in contacts_at_end listed_pairs; do
  if [ "$(field $key "$one")" != "$(field $key "$two")" ]; then
    echo "error: $key differs between 1 and 2 threads: the results depend on the thread count" >&2
    exit 1
  fi
done
rate=particle_steps_per_s
awk -v s0="$(field $rate "$seed_before")" -v s1="$(field $rate "$seed_after")" \
    -v a="$(field $rate "$one")" -v b="$(field $rate "$two")" \
    -v z="$(field contacts_per_grain "$one")" -v w="$(field wall_contacts_per_grain "$one")" \
    -v f="$(field form_wall_s "$one")" 'BEGIN{
  seed = 0.5 * (1e9 / s0 + 1e9 / s1)
  printf "timed state: %.2f contacts per grain (2 x grain-grain contacts / grains), %.3f wall contacts per grain\n", z, w
  printf "forming: %.0f s\n", f
  printf "ns per particle-step: seed %.2f (%.2f before, %.2f after); layer on 1 thread %.2f (%.2fx the seed), on 2 threads %.2f (%.2fx the seed; speed-up %.2fx)\n",
    seed, 1e9 / s0, 1e9 / s1, 1e9 / a, 1e9 / a / seed, 1e9 / b, 1e9 / b / seed, b / a }'
