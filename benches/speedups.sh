#!/usr/bin/env bash
# Speed-ups of one impact's stepper, measured side by side (modes interleaved, REPEAT rounds):
#   1. threads: 1 vs 2 threads on the reference bed (paper preset, seed 1, 2050 discs) and on
#      a wide bed of 100 000 discs (benches/scenes/wide.toml; its preparation is cached in
#      $PLUNGE_BENCH_CACHE, default target/bench-cache, and takes a few minutes once);
#   2. the frictionless kernel (μ = 0) against the general kernel on the same scene.
#   benches/speedups.sh [REPEAT]
# Prints one line per measurement and the median ratios.
set -euo pipefail
repeat=${1:-3}
root=$(cd "$(dirname "$0")/.." && pwd)
cache=${PLUNGE_BENCH_CACHE:-$root/target/bench-cache}
mkdir -p "$cache"
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
plunge="$root/target/release/plunge"
scenes=$root/benches/scenes
[[ -f $cache/bed-paper.mcap ]] || "$plunge" --threads 2 prepare -o "$cache/bed-paper.mcap" >/dev/null 2>&1
[[ -f $cache/bed-wide.mcap ]] || { echo "preparing the wide bed (once)…" >&2; "$plunge" --threads 2 prepare --scene "$scenes/wide.toml" -o "$cache/bed-wide.mcap" >/dev/null; }

rate() { sed -n 's/^repeat=0 recording=off .*plunge_steps_per_s=\([0-9.]*\).*/\1/p'; }
declare -A rates
measure() {  # measure NAME THREADS STEPS [plunge bench args…]
  local name=$1 threads=$2 steps=$3; shift 3
  local r; r=$("$plunge" --threads "$threads" bench --steps "$steps" "$@" | rate)
  echo "$name threads=$threads steps_per_s=$r"
  rates[$name]+="$r "
}
for ((k = 0; k < repeat; k++)); do
  measure paper-1 1 20000 --bed "$cache/bed-paper.mcap"
  measure paper-2 2 20000 --bed "$cache/bed-paper.mcap"
  measure wide-1 1 300 --scene "$scenes/wide.toml" --bed "$cache/bed-wide.mcap"
  measure wide-2 2 300 --scene "$scenes/wide.toml" --bed "$cache/bed-wide.mcap"
  measure frictionless 1 20000 --scene "$scenes/frictionless.toml" --bed "$cache/bed-paper.mcap"
  measure frictionless-general 1 20000 --scene "$scenes/frictionless-general.toml" --bed "$cache/bed-paper.mcap"
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
ratio() { python3 -c "print(f'{$(median "${rates[$1]}")/$(median "${rates[$2]}"):.2f}')"; }
echo "speedup_threads_2_over_1_paper_bed=$(ratio paper-2 paper-1)"
echo "speedup_threads_2_over_1_wide_bed=$(ratio wide-2 wide-1)"
echo "speedup_frictionless_kernel=$(ratio frictionless frictionless-general)"
