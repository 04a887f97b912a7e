#!/usr/bin/env bash
# The paper grid at 20–65 m/s (3 projectile sizes × 10 speeds × SEEDS bed seeds) under several
# scenes on the same beds: the first scene's beds are copied into every other sweep, so only
# the impact runs differ (the scenes must prepare the same beds: they may differ in the impact's
# step, contact conventions or stop rules, not in the bed's grains, box or settling).
#   benches/same_beds.sh OUT JOBS SEEDS NAME=SCENE.toml [NAME=SCENE.toml ...]
# Prints one markdown row per scene and projectile: n, the mean max depth at 20, 35 and 65 m/s
# and the exponent b of depth ∝ v^b over 20–65 m/s (arrested runs) with its 95 % bootstrap CI
# over beds. OUT keeps the runs; a sweep skips the runs already in OUT.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ $# -ge 4 ]] || { sed -n 2,9p "$0" >&2; exit 2; }
out=$(realpath -m "$1") jobs=$2 seeds=$3
shift 3
cargo build --release --quiet --workspace --manifest-path "$root/Cargo.toml"
bin=$root/target/release
mkdir -p "$out"
names=() first=
for variant in "$@"; do
  name=${variant%%=*} scene=$(realpath "${variant#*=}")
  names+=("$name")
  cat >"$out/$name.sweep.toml" <<SWEEP
scene = "$scene"
impact_speeds_m_per_s = [20, 25, 30, 35, 40, 45, 50, 55, 60, 65]
projectile_diameters_m = [0.002, 0.003, 0.004]
seeds = [$(seq -s ', ' 1 "$seeds")]
SWEEP
  if [[ -n $first ]]; then
    mkdir -p "$out/$name/beds"
    cp -n "$out/$first/beds/"bed-seed*.mcap "$out/$name/beds/"
  else
    first=$name
  fi
  t0=$SECONDS
  "$bin/plunge" sweep "$out/$name.sweep.toml" --out "$out/$name" --jobs "$jobs" >"$out/$name.log" 2>&1
  echo "same_beds: $name in $((SECONDS - t0)) s" >&2
  "$bin/plunge-stats" "$out/$name/runs/"*.mcap --json --fit-min-speed-m-per-s 20 >"$out/$name.stats.json"
done

python3 - "$root/benches" "$out" "${names[@]}" <<'PY'
import json, sys
sys.path.insert(0, sys.argv[1])
from stats_cells import group_cells
out, names = sys.argv[2], sys.argv[3:]
print("| scene | D (mm) | n (not arrested) | depth 20 m/s (mm) | depth 35 m/s (mm) | depth 65 m/s (mm) | b, 20–65 m/s [95 % CI] |")
print("|---|---|---|---|---|---|---|")
for name in names:
    for g in json.load(open(f"{out}/{name}.stats.json"))["groups"]:
        print(f"| {name} | " + " | ".join(group_cells(g)) + " |")
PY
