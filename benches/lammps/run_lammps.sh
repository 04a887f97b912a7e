#!/usr/bin/env bash
# LAMMPS peer benchmark of plunge's impact scene.
#   run_lammps.sh BED.csv STEPS [SPEED_M_PER_S]
# Builds the data file in a temp dir, runs impact.in with serial `lmp` (Debian package
# `lammps`; override the binary with LMP=...), and prints key=value lines:
#   lammps_version, lammps_atoms, lammps masses, projectile final y and vy, loop time,
#   and exactly one `lammps_steps_per_s=` line = STEPS / LAMMPS's "Loop time" (the timed
#   loop only, not setup or data reading).
# CLAMP=0 lets the normal force become attractive (LAMMPS default); CLAMP=1 (default)
# clamps it at zero like plunge's default.
set -euo pipefail

if [[ $# -lt 2 || $# -gt 3 ]]; then
  echo "usage: $0 BED.csv STEPS [SPEED_M_PER_S]" >&2
  exit 2
fi
bed=$1 steps=$2 speed=${3:-35}
here=$(cd "$(dirname "$0")" && pwd)
lmp=${LMP:-lmp}
command -v "$lmp" >/dev/null || { echo "no '$lmp': apt-get install -y --no-install-recommends lammps" >&2; exit 1; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The converter prints the plunge masses it aimed for; keep them to check LAMMPS's.
conv=$(python3 "$here/bed_to_lammps.py" "$bed" "$tmp/impact.data" --impact-speed-m-per-s "$speed")

# Single process, one thread: the peer of plunge's single-threaded stepper.
if ! OMP_NUM_THREADS=1 "$lmp" -in "$here/impact.in" -log none -nocite \
    -var data "$tmp/impact.data" -var steps "$steps" -var clamp "${CLAMP:-1}" \
    >"$tmp/out.txt" 2>&1 || grep -q "ERROR" "$tmp/out.txt"; then
  tail -20 "$tmp/out.txt" >&2
  exit 1
fi

field() { grep -o "$1=[^ ]*" "$tmp/out.txt" | tail -1 | cut -d= -f2; }
loop=$(grep -m1 "^Loop time of" "$tmp/out.txt")
# "Loop time of X on 1 procs for N steps with M atoms"
read -r loop_s nsteps < <(awk '{print $4, $9}' <<<"$loop")

echo "lammps_version=$(head -1 "$tmp/out.txt" | sed 's/^LAMMPS (\(.*\))$/\1/' | tr ' ' '_')"
echo "lammps_atoms=$(field lammps_atoms)"
echo "lammps_mass_bed_kg=$(field lammps_mass_bed_kg)"
echo "lammps_mass_projectile_kg=$(field lammps_mass_projectile_kg)"
echo "lammps_projectile_final_y_m=$(field lammps_projectile_final_y_m)"
echo "lammps_projectile_final_vy_m_per_s=$(field lammps_projectile_final_vy_m_per_s)"
echo "lammps_loop_time_s=$loop_s"

# Masses must be the very doubles plunge uses; stop rather than report a different scene.
python3 - "$conv" "$(field lammps_mass_bed_kg)" "$(field lammps_mass_projectile_kg)" <<'EOF'
import sys
want = dict(kv.split("=") for kv in sys.argv[1].split())
got = {"bed_mass_kg": sys.argv[2], "projectile_mass_kg": sys.argv[3]}
for k, v in got.items():
    if float(v) != float(want[k]):
        sys.exit(f"LAMMPS {k}={v} differs from plunge's {want[k]}")
EOF

awk -v n="$nsteps" -v t="$loop_s" 'BEGIN { printf "lammps_steps_per_s=%.1f\n", n / t }'
