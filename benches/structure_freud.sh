#!/usr/bin/env bash
# The structure metrics of `plunge-stats --bed-structure` beside an independent computation
# (freud's neighbour query and hexatic order parameter, a sampled packing fraction) on the
# paper bed of seed SEED (default 1): tests/python/structure_freud.py --report.
#   benches/structure_freud.sh [SEED]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seed=${1:-1}
cargo build --release --quiet --workspace --manifest-path "$root/Cargo.toml"
work=$(mktemp -d "${TMPDIR:-/tmp}/plunge-freud.XXXXXX")
trap 'rm -rf "$work"' EXIT
venv=$root/target/bench-venv
[[ -x $venv/bin/python ]] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet 'freud-analysis==3.4.*' 'numpy>=1.22'
"$root/target/release/plunge" prepare --seed "$seed" -o "$work/bed.mcap" >/dev/null 2>&1
"$root/target/release/plunge" prepare --seed "$seed" -o "$work/bed.csv" >/dev/null 2>&1
"$root/target/release/plunge-stats" --bed-structure --json "$work/bed.mcap" >"$work/structure.json"
"$venv/bin/python" "$root/tests/python/structure_freud.py" "$work/bed.csv" "$work/structure.json" 0.05 --report
