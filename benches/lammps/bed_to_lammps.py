#!/usr/bin/env python3
"""Convert a plunge bed CSV into a LAMMPS data file (atom_style sphere) for impact.in.

Usage: bed_to_lammps.py BED.csv OUT.data [--impact-speed-m-per-s 35]

Bed discs become type 1 and one projectile (type 2) is added above the bed with the same
placement rule plunge uses. Python 3 standard library only.

Mass: plunge's discs are slabs of thickness T, m = rho*pi*r^2*T. LAMMPS's atom_style sphere
always turns the data-file density into a mass as density * 4/3*pi*r^3, also with
`dimension 2`. So the density written here is the one that makes that product equal the
plunge mass, nudged by ulps until LAMMPS's own floating-point product gives the same double
(LAMMPS 29Sep2021 computes 4.0*MY_PI/3.0*r*r*r; later versions use a MY_4PI3 constant that
is one ulp off, so run_lammps.sh checks the masses LAMMPS prints against these).
"""
import argparse
import csv
import math
import sys

THICKNESS_M = 1e-3          # disc thickness t
BED_DENSITY = 1000.0        # kg/m^3
PROJ_DENSITY = 2500.0       # kg/m^3
PROJ_RADIUS_M = 1.5e-3
PROJ_X_M = 0.025            # projectile centre x
PROJ_GAP_M = 0.05e-3        # gap between the projectile's lowest point and the bed top
BOX_WIDTH_M = 0.05          # walls at x = 0 and x = BOX_WIDTH_M, floor at y = 0
FOUR_PI_3 = 4.0 * math.pi / 3.0  # as LAMMPS 29Sep2021 writes it (not its MY_4PI3 constant)


def disc_mass(density, radius):
    """Plunge's disc mass rho*pi*r^2*t."""
    return density * math.pi * radius * radius * THICKNESS_M


def lammps_density(mass, radius):
    """Density d such that LAMMPS's d * (MY_4PI3*r*r*r) rounds to exactly `mass`."""
    volume = FOUR_PI_3 * radius * radius * radius  # same operations, same order as LAMMPS
    d = mass / volume
    for _ in range(8):  # at most a few ulps away
        got = d * volume
        if got == mass:
            return d
        d = math.nextafter(d, math.inf if got < mass else -math.inf)
    sys.exit(f"cannot match mass {mass!r} for radius {radius!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bed_csv")
    ap.add_argument("out_data")
    ap.add_argument("--impact-speed-m-per-s", type=float, default=35.0)
    args = ap.parse_args()

    with open(args.bed_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    bed = [(float(r["x_m"]), float(r["y_m"]), float(r["radius_m"]), float(r["vx_m_per_s"]),
            float(r["vy_m_per_s"]), float(r["omega_rad_per_s"])) for r in rows]
    if not bed:
        sys.exit("empty bed")

    # Projectile: lowest point = top of the highest bed disc under its footprint + gap.
    under = [y + r for x, y, r, *_ in bed if abs(x - PROJ_X_M) < PROJ_RADIUS_M + r]
    if not under:
        sys.exit("no bed disc under the projectile")
    proj_y = max(under) + PROJ_GAP_M + PROJ_RADIUS_M
    proj = (PROJ_X_M, proj_y, PROJ_RADIUS_M, 0.0, -args.impact_speed_m_per_s, 0.0)

    # Box: a little wider than the walls so no centre can reach a fixed boundary; the top is
    # shrink-wrapped in impact.in (boundary f fm p), the initial value just has to contain all.
    margin = 2e-3
    top = max(y + r for _, y, r, *_ in bed + [proj])
    atoms = [(1, BED_DENSITY, d) for d in bed] + [(2, PROJ_DENSITY, proj)]

    with open(args.out_data, "w") as out:
        out.write(f"plunge bed {args.bed_csv} + projectile at {args.impact_speed_m_per_s} m/s\n\n")
        out.write(f"{len(atoms)} atoms\n2 atom types\n\n")
        out.write(f"{-margin!r} {BOX_WIDTH_M + margin!r} xlo xhi\n")
        out.write(f"{-margin!r} {top + margin!r} ylo yhi\n")
        out.write("-0.0005 0.0005 zlo zhi\n\n")
        # atom_style sphere: id type diameter density x y z
        out.write("Atoms # sphere\n\n")
        for i, (typ, rho, (x, y, r, *_)) in enumerate(atoms, 1):
            dens = lammps_density(disc_mass(rho, r), r)
            out.write(f"{i} {typ} {2.0 * r!r} {dens!r} {x!r} {y!r} 0.0\n")
        # id vx vy vz wx wy wz (the disc spin is about z)
        out.write("\nVelocities\n\n")
        for i, (_, _, (_, _, _, vx, vy, w)) in enumerate(atoms, 1):
            out.write(f"{i} {vx!r} {vy!r} 0.0 0.0 0.0 {w!r}\n")

    print(f"atoms={len(atoms)} projectile_y_m={proj_y!r} "
          f"bed_mass_kg={disc_mass(BED_DENSITY, bed[0][2])!r} "
          f"projectile_mass_kg={disc_mass(PROJ_DENSITY, PROJ_RADIUS_M)!r}")


if __name__ == "__main__":
    main()
