"""The structure metrics of `plunge-stats --bed-structure` against an independent computation.

    python structure_freud.py BED.csv STRUCTURE.json BOX_WIDTH_M [--report]

BED.csv is `plunge prepare -o bed.csv` of the same scene and seed as the bed recording whose
`plunge-stats --bed-structure --json` output is STRUCTURE.json (the two are the same bed, bit
for bit; positions are rounded to f32 here, as the recording's frames hold them).

- neighbours are found by freud's AABB query (freud-analysis), |ψ₆| by freud's `Hexatic`
  order parameter (ψ₆,i = (1/n_i) Σ_j exp(6iθ_ij) over the neighbours within r_max);
- the packing fraction from each disc's area inside the window, sampled on a 2000 × 2000 grid
  over the disc for the discs an edge cuts, not by plunge's closed-form cut areas.

Definitions shared with plunge (tools/src/analysis/structure.rs): the window holds the discs
whose centres lie at least 2 mean diameters from the side walls, the floor and the highest disc
top; neighbours of a window disc are all discs (inside the window or not); a contact is a
centre distance below r_i + r_j; ψ₆'s neighbours lie within 1.2 (r_i + r_j). freud's query has
one cutoff for all pairs, 1.2 × 2 r for equal discs, so for unequal discs freud's neighbour set
differs from plunge's per-pair one: this check is made on beds of equal discs.

With --report it prints both sets of numbers (the bench on the paper bed); otherwise it asserts
agreement: Z, the rattler and crystalline fractions exactly, |ψ₆| to 1e-6 (freud computes in
single precision), φ to 1e-4 (the sampling's own resolution).
"""
import csv
import json
import sys

import freud
import numpy as np

EDGE_GAP_DIAMETERS = 2.0
NEIGHBOUR_CUTOFF = 1.2
CRYSTALLINE_PSI6 = 0.7
SAMPLES = 2000


def read_bed(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    x = np.array([float(r["x_m"]) for r in rows], dtype=np.float32).astype(np.float64)
    y = np.array([float(r["y_m"]) for r in rows], dtype=np.float32).astype(np.float64)
    r = np.array([float(r["radius_m"]) for r in rows], dtype=np.float32).astype(np.float64)
    return x, y, r


def structure(x, y, r, width_m):
    if np.ptp(r) > 0:
        raise SystemExit("unequal discs: freud's single cutoff is not plunge's per-pair one (see the docstring)")
    d = 2 * r.mean()
    gap = EDGE_GAP_DIAMETERS * d
    top = (y + r).max()
    x0, x1, y0, y1 = gap, width_m - gap, gap, top - gap
    inside = np.flatnonzero((x >= x0) & (x < x1) & (y >= y0) & (y < y1))
    # A 2D freud box far larger than the bed, positions centred in it, so nothing wraps.
    span = 10 * max(width_m, top)
    box = freud.box.Box(Lx=span, Ly=span, is2D=True)
    points = np.column_stack([x - width_m / 2, y - top / 2, np.zeros_like(x)])
    query = freud.locality.AABBQuery(box, points)
    # Candidates from freud's (single-precision) query a little beyond contact; the contact
    # test itself in double precision, as plunge makes it.
    candidates = query.query(points[inside], {"r_max": 1.01 * 2 * r.max(), "exclude_ii": False}).toNeighborList()
    touching = np.zeros(len(inside), dtype=int)
    for q, p in zip(candidates.query_point_indices, candidates.point_indices):
        i = inside[q]
        if i != p and np.hypot(x[p] - x[i], y[p] - y[i]) < r[i] + r[p]:
            touching[q] += 1
    hexatic = freud.order.Hexatic(k=6)
    hexatic.compute(system=(box, points), neighbors={"r_max": NEIGHBOUR_CUTOFF * 2 * r.max(), "exclude_ii": True})
    psi6 = np.abs(hexatic.particle_order[inside])
    # φ: each disc's area inside the window, by sampling its bounding square on a grid
    # (SAMPLES² points) for the discs the window's edges cut; whole discs need no sampling.
    u = (np.arange(SAMPLES) + 0.5) / SAMPLES * 2 - 1
    ux, uy = np.meshgrid(u, u)
    in_unit_disc = ux**2 + uy**2 < 1
    area = 0.0
    for xi, yi, ri in zip(x, y, r):
        if xi - ri >= x0 and xi + ri <= x1 and yi - ri >= y0 and yi + ri <= y1:
            area += np.pi * ri * ri
        elif xi + ri > x0 and xi - ri < x1 and yi + ri > y0 and yi - ri < y1:
            px, py = xi + ri * ux, yi + ri * uy
            kept = in_unit_disc & (px >= x0) & (px < x1) & (py >= y0) & (py < y1)
            area += kept.sum() * (2 * ri / SAMPLES) ** 2
    return {
        "window_discs": len(inside),
        "packing_fraction": area / ((x1 - x0) * (y1 - y0)),
        "coordination_number": touching.mean(),
        "rattler_fraction": (touching == 0).mean(),
        "mean_psi6": psi6.mean(),
        "crystalline_fraction": (psi6 > CRYSTALLINE_PSI6).mean(),
    }


def main():
    bed_csv, structure_json = sys.argv[1], sys.argv[2]
    width_m = float(sys.argv[3])
    report = "--report" in sys.argv[4:]
    (bed,) = json.load(open(structure_json, encoding="utf-8"))["beds"]
    ours = bed["structure"]
    theirs = structure(*read_bed(bed_csv), width_m)
    for key in ours:
        print(f"{key:22} plunge {ours[key]:.10g}  independent {theirs[key]:.10g}")
    if report:
        return
    assert ours["window_discs"] == theirs["window_discs"], "window"
    assert ours["window_discs"] >= 5, "a window of a few discs at least"
    for key in ("coordination_number", "rattler_fraction", "crystalline_fraction"):
        assert abs(ours[key] - theirs[key]) < 1e-12, key
    assert abs(ours["mean_psi6"] - theirs["mean_psi6"]) < 1e-6, "mean_psi6"
    assert abs(ours["packing_fraction"] - theirs["packing_fraction"]) < 1e-4, "packing_fraction"
    print("bed structure: OK: plunge-stats agrees with freud and a grid-sampled packing fraction")


if __name__ == "__main__":
    main()
