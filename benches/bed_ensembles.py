#!/usr/bin/env python3
"""Two bed preparations judged as ensembles (issue 28 item 3): does a cheaper preparation give
the same beds? From benches/bed_structure.sh's outputs of each (NAME.beds.json: plunge-stats
--bed-structure --json; NAME.stats.json: plunge-stats --json of the impacts on them).

For each structure metric (φ, Z, |ψ₆|, crystalline fraction) and for the max depth at each
impact speed: the two ensembles' means ± SD, the difference of the means with its 95 % Welch
CI, and the two-sample Kolmogorov–Smirnov p-value (do the distributions differ?). Where both
ran on the same seeds, the same-seed mean difference with its t CI too (a bed of one and of the
other share their pour; valid for the mean whatever the pairing buys).

    benches/bed_ensembles.py A.beds.json A.stats.json B.beds.json B.stats.json
"""
import json
import sys

import numpy as np
from scipy import stats

METRICS = [("packing_fraction", "φ"), ("coordination_number", "Z"), ("mean_psi6", "|ψ₆|"), ("crystalline_fraction", "crystalline")]


def beds(path):
    """Seed → structure metrics."""
    with open(path) as f:
        return {int(b["seed"]): b["structure"] for b in json.load(f)["beds"]}


def depths(path):
    """(speed, seed) → max depth (m) of the arrested runs."""
    with open(path) as f:
        runs = json.load(f)["runs"]
    return {(r["impact_speed_m_per_s"], int(r["seed"])): r["max_depth_m"] for r in runs if r["stop_reason"] == "arrested"}


def compare(name, a, b, scale, unit):
    """One row: a and b map seed → value."""
    xa, xb = np.array(list(a.values())), np.array(list(b.values()))
    diff = xb.mean() - xa.mean()
    welch = stats.ttest_ind(xb, xa, equal_var=False).confidence_interval(0.95)
    ks = stats.ks_2samp(xa, xb).pvalue
    common = sorted(set(a) & set(b))
    paired = ""
    if len(common) > 2:
        d = np.array([b[s] - a[s] for s in common])
        half = stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d))
        paired = f"{d.mean() * scale:+.4g} ± {half * scale:.2g} ({len(common)})"
    print(
        f"| {name} | {xa.mean() * scale:.4g} ± {xa.std(ddof=1) * scale:.2g} ({len(xa)}) | {xb.mean() * scale:.4g} ± {xb.std(ddof=1) * scale:.2g} ({len(xb)}) "
        f"| {diff * scale:+.4g} [{welch.low * scale:+.3g}, {welch.high * scale:+.3g}] {unit} | {ks:.2f} | {paired} |"
    )


def main(a_beds, a_stats, b_beds, b_stats):
    print("| quantity | A: mean ± SD (n) | B: mean ± SD (n) | B − A, 95 % Welch CI | KS p | same-seed B − A ± 95 % CI (pairs) |")
    print("|---|---|---|---|---|---|")
    sa, sb = beds(a_beds), beds(b_beds)
    for key, label in METRICS:
        compare(label, {s: v[key] for s, v in sa.items()}, {s: v[key] for s, v in sb.items()}, 1, "")
    da, db = depths(a_stats), depths(b_stats)
    for v in sorted({v for v, _ in da} & {v for v, _ in db}):
        pick = lambda d: {s: x for (w, s), x in d.items() if w == v}  # noqa: E731
        compare(f"max depth at {v:g} m/s", pick(da), pick(db), 1e3, "mm")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(*sys.argv[1:])
