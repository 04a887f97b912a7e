#!/usr/bin/env bash
# Convention sensitivity of the paper's result: the paper grid at 20–65 m/s (3 projectile
# sizes × 10 speeds × 5 bed seeds, dt = t_c/200 as fixtures/sweeps/paper-auto.toml) under
# plunge's defaults and under each LAMMPS `pair granular` convention, on the same beds
# (benches/same_beds.sh: the defaults' beds are everyone's, so only the impact dynamics differ).
#   benches/conventions.sh [OUT] [JOBS]
# Prints one markdown row per convention and projectile (see benches/same_beds.sh).
# ≈ 12 min on 2 cores. OUT (default conventions-out) keeps the runs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(realpath -m "${1:-conventions-out}") jobs=${2:-2}
mkdir -p "$out/scenes"

# name and [model] lines of each convention ("default" first: its beds are everyone's).
conventions=(
  "default|"
  "no-clamp|attractive_normal = true"
  "no-clamp+cap|attractive_normal = true\ncoulomb_limit = \"total_magnitude\""
  "contact-point|lever_arm = \"contact_point\""
  "lammps|attractive_normal = true\ncoulomb_limit = \"total_magnitude\"\nlever_arm = \"contact_point\""
)
variants=()
for c in "${conventions[@]}"; do
  name=${c%%|*} model=${c#*|}
  printf 'preset = "paper"\n\n[time]\nsteps_per_contact = 200\n\n[model]\n%b\n' "$model" >"$out/scenes/$name.toml"
  variants+=("$name=$out/scenes/$name.toml")
done
exec "$root/benches/same_beds.sh" "$out" "$jobs" 5 "${variants[@]}"
