#!/usr/bin/env bash
# Convention sensitivity of the paper's result: the paper grid at 20–65 m/s (3 projectile
# sizes × 10 speeds × 5 bed seeds, dt = t_c/200 as fixtures/sweeps/paper-auto.toml) under
# plunge's defaults and under each LAMMPS `pair granular` convention, on the same beds (the
# defaults' beds are copied into every other sweep, so only the impact dynamics differ).
#   benches/conventions.sh [OUT] [JOBS]
# Prints one markdown row per convention and projectile: n, the mean max depth at 20, 35 and
# 65 m/s and the exponent b of depth ∝ v^b over 20–65 m/s (arrested runs) with its 95 %
# bootstrap CI over beds. ≈ 12 min on 2 cores. OUT (default conventions-out) keeps the runs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(realpath -m "${1:-conventions-out}") jobs=${2:-2}
cargo build --release --quiet --workspace --manifest-path "$root/Cargo.toml"
bin=$root/target/release
mkdir -p "$out/scenes"

# name and [model] lines of each convention ("default" first: its beds are everyone's).
conventions=(
  "default|"
  "no-clamp|attractive_normal = true"
  "no-clamp+cap|attractive_normal = true\ncoulomb_limit = \"total_magnitude\""
  "contact-point|lever_arm = \"contact_point\""
  "lammps|attractive_normal = true\ncoulomb_limit = \"total_magnitude\"\nlever_arm = \"contact_point\""
)
for c in "${conventions[@]}"; do
  name=${c%%|*} model=${c#*|}
  printf 'preset = "paper"\n\n[time]\nsteps_per_contact = 200\n\n[model]\n%b\n' "$model" >"$out/scenes/$name.toml"
  cat >"$out/$name.sweep.toml" <<EOF
scene = "scenes/$name.toml"
impact_speeds_m_per_s = [20, 25, 30, 35, 40, 45, 50, 55, 60, 65]
projectile_diameters_m = [0.002, 0.003, 0.004]
seeds = [1, 2, 3, 4, 5]
EOF
  if [[ $name != default ]]; then
    mkdir -p "$out/$name/beds"
    cp -n "$out/default/beds/"bed-seed*.mcap "$out/$name/beds/"
  fi
  t0=$SECONDS
  "$bin/plunge" sweep "$out/$name.sweep.toml" --out "$out/$name" --jobs "$jobs" >"$out/$name.log" 2>&1
  echo "conventions: $name in $((SECONDS - t0)) s" >&2
  "$bin/plunge-stats" "$out/$name/runs/"*.mcap --json --fit-min-speed-m-per-s 20 >"$out/$name.stats.json"
done

python3 - "$out" "${conventions[@]%%|*}" <<'PY'
import json, sys
out, names = sys.argv[1], sys.argv[2:]
print("| convention | D (mm) | n (not arrested) | depth 20 m/s (mm) | depth 35 m/s (mm) | depth 65 m/s (mm) | b, 20–65 m/s [95 % CI] |")
print("|---|---|---|---|---|---|---|")
for name in names:
    stats = json.load(open(f"{out}/{name}.stats.json"))
    for g in stats["groups"]:
        pts = {p["impact_speed_m_per_s"]: p for p in g["points"]}
        n = sum(p["runs"] for p in g["points"])
        na = sum(p["not_arrested"] for p in g["points"])
        depth = lambda v: "n/a" if pts.get(v, {}).get("mean_max_depth_m") is None else f"{pts[v]['mean_max_depth_m'] * 1e3:.2f}"
        f = g["fit"]
        b = "n/a" if f is None else f"{f['exponent']:.3f}" + ("" if f["exponent_ci95"] is None else f" [{f['exponent_ci95'][0]:.3f}, {f['exponent_ci95'][1]:.3f}]")
        print(f"| {name} | {float(g['group']) * 1e3:g} | {n} ({na}) | {depth(20.0)} | {depth(35.0)} | {depth(65.0)} | {b} |")
PY
