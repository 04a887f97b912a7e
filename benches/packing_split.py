#!/usr/bin/env python3
"""Does the exponent b depend on the bed's packing? Splits the beds of a sweep at their median
packing fraction and fits depth ∝ v^b to each half, as plunge-stats does (least squares of
log mean max depth on log speed, arrested runs at or above the lowest speed), with a bootstrap
95 % CI over the beds of each half (1000 resamples, fixed seed).

    plunge-stats --bed-structure --json SWEEP/beds/*.mcap > beds.json
    plunge-stats --json SWEEP/runs/*.mcap > runs.json
    benches/packing_split.py beds.json runs.json [LOWEST_SPEED_M_PER_S, default 20]
"""
import collections
import json
import math
import random
import statistics
import sys


def exponent(depths_by_speed):
    speeds = sorted(depths_by_speed)
    xs = [math.log(v) for v in speeds]
    ys = [math.log(statistics.mean(depths_by_speed[v])) for v in speeds]
    mx, my = statistics.mean(xs), statistics.mean(ys)
    return sum((a - mx) * (b - my) for a, b in zip(xs, ys)) / sum((a - mx) ** 2 for a in xs)


def main() -> None:
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    lowest = float(sys.argv[3]) if len(sys.argv) == 4 else 20.0
    beds = {int(b["seed"]): b["structure"] for b in json.load(open(sys.argv[1]))["beds"]}
    depths = collections.defaultdict(lambda: collections.defaultdict(dict))  # diameter → seed → speed → depth
    for r in json.load(open(sys.argv[2]))["runs"]:
        if r["stop_reason"] == "arrested" and r["impact_speed_m_per_s"] >= lowest and r["seed"] in beds:
            depths[r["projectile_diameter_m"]][r["seed"]][r["impact_speed_m_per_s"]] = r["max_depth_m"]
    order = sorted(beds, key=lambda s: beds[s]["packing_fraction"])
    halves = {"loose": order[: len(order) // 2], "dense": order[len(order) // 2 :]}
    for name, seeds in halves.items():
        phi = statistics.mean(beds[s]["packing_fraction"] for s in seeds)
        psi6 = statistics.mean(beds[s]["mean_psi6"] for s in seeds)
        print(f"{name} half: {len(seeds)} beds, packing fraction {phi:.4f}, |psi6| {psi6:.3f}")
    rng = random.Random(0)
    for diameter in sorted(depths):
        cells = []
        for name, seeds in halves.items():
            def fit(draw):
                pooled = collections.defaultdict(list)
                for s in draw:
                    for v, d in depths[diameter][s].items():
                        pooled[v].append(d)
                return exponent(pooled)
            boots = sorted(fit([rng.choice(seeds) for _ in seeds]) for _ in range(1000))
            cells.append(f"{name} b = {fit(seeds):.3f} [{boots[25]:.3f}, {boots[974]:.3f}]")
        print(f"D = {diameter * 1e3:g} mm: " + " | ".join(cells))


if __name__ == "__main__":
    main()
