#!/usr/bin/env bash
# Issue 25: the exponent against the bed's structure. Runs each sweep of
# fixtures/sweeps/bed-structure/ named on the command line (NAME for NAME.toml) into OUT/NAME,
# with binaries copied to OUT/bin first (a rebuild meanwhile changes nothing), then analyses it:
#   OUT/NAME.beds.json   plunge-stats --bed-structure --json OUT/NAME/beds/*.mcap
#   OUT/NAME.stats.json  plunge-stats --json --fit-min-speed-m-per-s 20 (column-mean surface)
#   OUT/NAME.top.json    the same with --surface highest-top
# and prints the sweep's wall time. benches/bed_structure.py tabulates and plots them.
#   benches/bed_structure.sh OUT JOBS NAME [NAME ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ $# -ge 3 ]] || { sed -n 2,10p "$0" >&2; exit 2; }
out=$(realpath -m "$1") jobs=$2
shift 2
mkdir -p "$out/bin"
if [[ ! -x $out/bin/plunge ]]; then
  cargo build --release --quiet --workspace --manifest-path "$root/Cargo.toml"
  cp "$root/target/release/"{plunge,plunge-stats} "$out/bin/"
fi
bin=$out/bin
for name in "$@"; do
  t0=$SECONDS
  "$bin/plunge" sweep "$root/fixtures/sweeps/bed-structure/$name.toml" --out "$out/$name" --jobs "$jobs" >"$out/$name.log" 2>&1
  echo "bed_structure: $name: sweep $((SECONDS - t0)) s wall" | tee -a "$out/times.txt" >&2
  "$bin/plunge-stats" --bed-structure --json "$out/$name/beds/"*.mcap >"$out/$name.beds.json"
  "$bin/plunge-stats" "$out/$name/runs/"*.mcap --json --fit-min-speed-m-per-s 20 >"$out/$name.stats.json"
  "$bin/plunge-stats" "$out/$name/runs/"*.mcap --json --fit-min-speed-m-per-s 20 --surface highest-top >"$out/$name.top.json"
done
