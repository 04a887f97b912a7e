#!/usr/bin/env bash
# Issue 28's step study: paired runs at the paper's dt (the reference, N = 1217.7) and at
# N = 400, 200, 100, 50, 25 on the same beds, at 5, 20, 35 and 65 m/s, for the 2, 3 and 4 mm
# projectiles of the paper grid, with the binary copied to OUT/bin first (a rebuild meanwhile
# changes nothing). `plunge accuracy` journals every run in OUT/runs.jsonl, bed by bed, so the
# study can be stopped at any time and rerun with the seeds it finished (BEDS) to analyse
# them; benches/step_study.py then tabulates and draws OUT/accuracy.json.
#   benches/step_study.sh OUT BEDS [JOBS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ $# -ge 2 ]] || { sed -n 2,8p "$0" >&2; exit 2; }
out=$(realpath -m "$1") beds=$2 jobs=${3:-2}
mkdir -p "$out/bin"
if [[ ! -x $out/bin/plunge ]]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml"
  cp "$root/target/release/plunge" "$out/bin/"
fi
"$out/bin/plunge" accuracy --seeds "$(seq -s, 1 "$beds")" --impact-speeds-m-per-s 5,20,35,65 \
  --projectile-diameters-m 0.002,0.003,0.004 --steps-per-contact 400,200,100,50,25 \
  --stiffness-factors --sleep-steps-per-contact --jobs "$jobs" --out "$out" >"$out/accuracy.stdout" 2>"$out/accuracy.log"
python3 "$root/benches/step_study.py" "$out/accuracy.json" "$out/bias-vs-n"
