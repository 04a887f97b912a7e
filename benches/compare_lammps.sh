#!/usr/bin/env bash
# plunge vs LAMMPS on the same scene, same bed, same dt, side by side in one go.
#   benches/compare_lammps.sh [STEPS] [SPEED_M_PER_S]
# Prepares the paper preset's bed (seed 1) with plunge, then times STEPS impact steps with
# `plunge bench` and with LAMMPS (benches/lammps/run_lammps.sh), and prints both rates and
# the ratio. Needs LAMMPS: apt-get install -y --no-install-recommends lammps
set -euo pipefail
steps=${1:-20000} speed=${2:-35}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
plunge="$root/target/release/plunge"
"$plunge" prepare -o "$work/bed.csv" >/dev/null 2>&1
ours=$("$plunge" bench --bed "$work/bed.csv" --steps "$steps" --impact-speed-m-per-s "$speed")
theirs=$("$root/benches/lammps/run_lammps.sh" "$work/bed.csv" "$steps" "$speed")
echo "$ours"
echo "$theirs"
p=$(echo "$ours" | sed -n 's/.*plunge_steps_per_s=\([0-9.]*\).*/\1/p')
l=$(echo "$theirs" | sed -n 's/^lammps_steps_per_s=//p')
python3 -c "print(f'ratio_plunge_over_lammps={$p/$l:.2f}')"
