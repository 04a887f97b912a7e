#!/usr/bin/env bash
# Issue 28's step study: paired runs at the paper's dt (the reference, N = 1217.7) and at the
# steps N = t_c/dt of STEPS (default 400,200,100,50,25) on the same beds, at 5, 20, 35 and
# 65 m/s, for the 2, 3 and 4 mm projectiles of the paper grid, with the binary copied to
# OUT/bin first (a rebuild meanwhile changes nothing). `plunge accuracy` journals every run in
# OUT/runs.jsonl, bed by bed, and reuses the runs it lists, so the study can be stopped at any
# time, continued, or extended to more beds for some steps only (session 21: seeds 1–31 at
# every step, then more beds at 200,100); benches/step_study.py then analyses the journal's
# whole beds, each step on its own count.
#   benches/step_study.sh OUT BEDS [STEPS] [JOBS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ $# -ge 2 ]] || { sed -n 2,10p "$0" >&2; exit 2; }
out=$(realpath -m "$1") beds=$2 steps=${3:-400,200,100,50,25} jobs=${4:-2}
mkdir -p "$out/bin"
if [[ ! -x $out/bin/plunge ]]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml"
  cp "$root/target/release/plunge" "$out/bin/"
fi
"$out/bin/plunge" accuracy --seeds "$(seq -s, 1 "$beds")" --impact-speeds-m-per-s 5,20,35,65 \
  --projectile-diameters-m 0.002,0.003,0.004 --steps-per-contact "$steps" \
  --stiffness-factors --sleep-steps-per-contact --jobs "$jobs" --out "$out" >"$out/accuracy.stdout" 2>"$out/accuracy.log"
python3 "$root/benches/step_study.py" "$out/runs.jsonl" "$out/bias-vs-n"
