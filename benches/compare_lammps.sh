#!/usr/bin/env bash
# plunge vs LAMMPS on the same scene, same bed, same dt, in interleaved pairs.
#   benches/compare_lammps.sh [STEPS] [SPEED_M_PER_S] [PAIRS]
# Prepares the paper preset's bed (seed 1) with plunge, then PAIRS times (default 5): times
# STEPS impact steps with `plunge bench` (recording off, then default recording, twice; the
# second of each counts) and with
# LAMMPS (benches/lammps/run_lammps.sh), printing each pair's rates and ratios; then the median
# ratio with its min–max, for recording off and default. This machine drifts by 2–3× from day
# to day: only ratios of interleaved runs mean anything. Needs LAMMPS:
#   apt-get install -y --no-install-recommends lammps
set -euo pipefail
steps=${1:-20000} speed=${2:-35} pairs=${3:-5}
source "$(dirname "$0")/reference_bed.sh" bed.csv
# The second repetition of each mode: the first mode of a process also pays its warm-up.
rate() { sed -n "s/^repeat=1 recording=$1 .*plunge_steps_per_s=\([0-9.]*\).*/\1/p"; }
: >"$work/pairs"
for k in $(seq 1 "$pairs"); do
    ours=$("$plunge" bench --bed "$bed" --steps "$steps" --impact-speed-m-per-s "$speed" --recording off,default --repeat 2)
    theirs=$("$root/benches/lammps/run_lammps.sh" "$bed" "$steps" "$speed")
    off=$(echo "$ours" | rate off)
    default=$(echo "$ours" | rate default)
    lammps=$(echo "$theirs" | sed -n 's/^lammps_steps_per_s=//p')
    echo "$off $default $lammps" >>"$work/pairs"
    python3 -c "print(f'pair $k: plunge off {$off:.0f}, default {$default:.0f}, LAMMPS {$lammps:.0f} steps/s; ratio off {$off/$lammps:.2f}x, default {$default/$lammps:.2f}x')"
done
python3 - "$work/pairs" <<'PY'
import statistics, sys
rows = [list(map(float, line.split())) for line in open(sys.argv[1])]
for name, col in (("recording off", 0), ("default recording", 1)):
    ratios = [r[col] / r[2] for r in rows]
    print(f"ratio_plunge_over_lammps {name}: median {statistics.median(ratios):.2f}x "
          f"(min {min(ratios):.2f}, max {max(ratios):.2f}, {len(ratios)} pairs)")
PY
