#!/usr/bin/env python3
"""Beds of different preparation protocols under the same impacts: their structure, depths and
exponents side by side, and whether the packing-depth relation inside the first ensemble
predicts the depths of the others.

For each sweep folder SWEEP (name=SWEEP on the command line, the reference ensemble first):

    plunge-stats --bed-structure --json SWEEP/beds/*.mcap > SWEEP/beds.json
    plunge-stats --json --fit-min-speed-m-per-s 20 SWEEP/runs/*.mcap > SWEEP/stats.json
    benches/bed_protocols.py pour=SWEEP_A lattice=SWEEP_B ...

Prints a markdown table (one row per protocol and projectile: beds, packing fraction φ,
coordination Z, |ψ6| and the crystalline fraction as mean ± sd over the beds, the mean max
depth at 20, 35 and 65 m/s over arrested runs, and plunge-stats' exponent b over 20–65 m/s
with its bootstrap 95 % CI over beds), then the prediction: each bed's relative depth (every
arrested run at 20–65 m/s over the reference ensemble's mean depth of its projectile and
speed, averaged over the bed's runs) regressed on φ over the reference beds, evaluated at each
other ensemble's mean φ, beside that ensemble's measured relative depth.
"""
import collections
import json
import statistics
import sys

from stats_cells import group_cells

LOWEST_SPEED_M_PER_S = 20.0


def load(folder):
    beds = {int(b["seed"]): b["structure"] for b in json.load(open(f"{folder}/beds.json"))["beds"]}
    stats = json.load(open(f"{folder}/stats.json"))
    runs = [r for r in stats["runs"] if r["stop_reason"] == "arrested" and r["impact_speed_m_per_s"] >= LOWEST_SPEED_M_PER_S]
    return beds, stats, runs


def mean_sd(values):
    return f"{statistics.mean(values):.4g} ± {statistics.stdev(values):.2g}" if len(values) > 1 else f"{values[0]:.4g}"


def relative_depths(runs, reference_means):
    """Each bed's mean of its runs' depth over the reference cell means."""
    per_bed = collections.defaultdict(list)
    for r in runs:
        cell = (r["projectile_diameter_m"], r["impact_speed_m_per_s"])
        if cell in reference_means:
            per_bed[int(r["seed"])].append(r["max_depth_m"] / reference_means[cell])
    return {seed: statistics.mean(v) for seed, v in per_bed.items()}


def main() -> None:
    if len(sys.argv) < 3 or any("=" not in a for a in sys.argv[1:]):
        sys.exit(__doc__)
    ensembles = [(a.split("=", 1)[0], load(a.split("=", 1)[1])) for a in sys.argv[1:]]

    print("| protocol | beds | φ | Z | \\|ψ₆\\| | crystalline | D (mm) | n (not arrested) | depth 20 m/s (mm) | depth 35 m/s (mm) | depth 65 m/s (mm) | b, 20–65 m/s [95 % CI] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, (beds, stats, _) in ensembles:
        s = list(beds.values())
        structure = [mean_sd([b[k] for b in s]) for k in ("packing_fraction", "coordination_number", "mean_psi6", "crystalline_fraction")]
        for g in stats["groups"]:
            print(f"| {name} | {len(beds)} | " + " | ".join(structure + group_cells(g, LOWEST_SPEED_M_PER_S)) + " |")

    reference_name, (reference_beds, _, reference_runs) = ensembles[0]
    cells = collections.defaultdict(list)
    for r in reference_runs:
        cells[(r["projectile_diameter_m"], r["impact_speed_m_per_s"])].append(r["max_depth_m"])
    reference_means = {c: statistics.mean(v) for c, v in cells.items()}
    own = relative_depths(reference_runs, reference_means)
    seeds = sorted(own)
    phis = [reference_beds[s]["packing_fraction"] for s in seeds]
    slope, intercept = statistics.linear_regression(phis, [own[s] for s in seeds])
    r = statistics.correlation(phis, [own[s] for s in seeds])
    print()
    print(f"{reference_name}: relative depth = {intercept:.3f} + ({slope:.2f}) φ over its {len(seeds)} beds (correlation {r:.2f})")
    for name, (beds, _, runs) in ensembles[1:]:
        measured = relative_depths(runs, reference_means)
        phi = statistics.mean(beds[s]["packing_fraction"] for s in measured)
        predicted = intercept + slope * phi
        print(f"{name}: mean φ {phi:.4f}, relative depth predicted {predicted:.3f}, measured {statistics.mean(measured.values()):.3f} ± {statistics.stdev(measured.values()):.3f} (sd over {len(measured)} beds)")


if __name__ == "__main__":
    main()
