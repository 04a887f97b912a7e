#!/usr/bin/env python3
"""Issue 28's step study from `plunge accuracy`'s accuracy.json (benches/step_study.sh runs it).

Prints, per projectile size and impact speed, the paired bias of each N = t_c/dt against the
paper's dt with its 95 % CI, its paired SD and the beds a CI of ±0.5 % would need (the issue's
target: (1.96·SD / 0.5 %)²); the bias pooled
over the 12 cells (per bed, the mean of its cells' paired differences: one number a bed, so
the CI is a plain t interval over beds); a first- against a second-order fit of the pooled
bias in dt; and draws bias against N with CIs, one panel per size (PNG and SVG).

    benches/step_study.py OUT/accuracy.json FIGURE_STEM
"""
import json
import math
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 10: 2.228, 20: 2.086, 30: 2.042, 40: 2.021, 60: 2.000, 120: 1.980}


def t95(dof):
    """Two-sided 95 % Student t quantile (interpolated in 1/dof between tabulated values)."""
    keys = sorted(T975)
    if dof in T975:
        return T975[dof]
    if dof > keys[-1]:
        return 1.960 + (T975[120] - 1.960) * 120 / dof
    lo = max(k for k in keys if k < dof)
    hi = min(k for k in keys if k > dof)
    w = (1 / dof - 1 / hi) / (1 / lo - 1 / hi)
    return T975[hi] + w * (T975[lo] - T975[hi])


def mean_ci(x):
    n = len(x)
    m = sum(x) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in x) / (n - 1))
    return m, t95(n - 1) * sd / math.sqrt(n), sd


def main(path, stem):
    runs = json.load(open(path))["runs"]
    ref_label = next(r["setting"] for r in runs if r["setting"].startswith("reference"))
    depth = {}
    n_of = {}
    for r in runs:
        key = (r["setting"], r["projectile_diameter_m"], r["impact_speed_m_per_s"], r["seed"])
        depth[key] = r["max_depth_m"]
        n_of[r["setting"]] = r["steps_per_contact"]
    settings = sorted({r["setting"] for r in runs if r["setting"] != ref_label}, key=lambda s: -n_of[s])
    sizes = sorted({r["projectile_diameter_m"] for r in runs})
    speeds = sorted({r["impact_speed_m_per_s"] for r in runs})
    seeds = sorted({r["seed"] for r in runs})
    cells = [(d, v) for d in sizes for v in speeds]
    ref_mean = {c: sum(depth[(ref_label, *c, s)] for s in seeds) / len(seeds) for c in cells}
    print(f"beds: {len(seeds)} (seeds {seeds[0]}–{seeds[-1]}); reference {ref_label}, N = {n_of[ref_label]:.1f}")
    print("\nper cell: bias = mean paired (same-bed) difference / reference mean, 95 % CI; beds for a CI of ±0.5 %")
    print("| N | d (mm) | v0 (m/s) | bias ± 95 % CI | shown within ±1 % | paired SD | beds for ±0.5 % |")
    print("|---|---|---|---|---|---|---|")
    table = defaultdict(dict)
    per_bed = defaultdict(lambda: defaultdict(list))
    for s in settings:
        for c in cells:
            diffs = [(depth[(s, *c, b)] - depth[(ref_label, *c, b)]) / ref_mean[c] for b in seeds]
            m, ci, sd = mean_ci(diffs)
            table[s][c] = (m, ci, sd)
            for b, x in zip(seeds, diffs):
                per_bed[s][b].append(x)
            need = math.ceil((1.96 * sd / 0.005) ** 2)
            shown = "yes" if abs(m) + ci <= 0.01 else "no"
            print(f"| {n_of[s]:.0f} | {c[0] * 1e3:.0f} | {c[1]:.0f} | {m * 100:+.2f} % ± {ci * 100:.2f} % | {shown} | {sd * 100:.2f} % | {need} |")
    print("\npooled over the 12 cells (a bed's mean paired difference):")
    print("| N | pooled bias ± 95 % CI | largest cell |bias| + CI | cells shown within ±1 % |")
    print("|---|---|---|---|")
    pooled = {}
    for s in settings:
        x = [sum(v) / len(v) for v in per_bed[s].values()]
        m, ci, _ = mean_ci(x)
        pooled[s] = (m, ci)
        worst = max(abs(a) + b for a, b, _ in table[s].values())
        shown = sum(1 for a, b, _ in table[s].values() if abs(a) + b <= 0.01)
        print(f"| {n_of[s]:.0f} | {m * 100:+.3f} % ± {ci * 100:.3f} % | {worst * 100:.2f} % | {shown} of {len(cells)} |")
    # Order: pooled bias = C · (1/N)^p, weighted least squares for p = 1 and p = 2.
    print("\norder of the pooled bias in dt (bias = C·N^-p, weighted by 1/CI²):")
    for p in (1, 2):
        xs = [n_of[s] ** -p for s in settings]
        ys = [pooled[s][0] for s in settings]
        ws = [1 / max(pooled[s][1] / 1.96, 1e-12) ** 2 for s in settings]
        c = sum(w * x * y for w, x, y in zip(ws, xs, ys)) / sum(w * x * x for w, x in zip(ws, xs))
        chi2 = sum(w * (y - c * x) ** 2 for w, x, y in zip(ws, xs, ys))
        print(f"  p = {p}: C = {c:+.4g}, χ² = {chi2:.2f} on {len(settings) - 1} dof")
    chi0 = sum((pooled[s][0] / (pooled[s][1] / 1.96)) ** 2 for s in settings)
    print(f"  no bias at all (C = 0): χ² = {chi0:.2f} on {len(settings)} dof")

    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 3.8), sharey=True)
    colours = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a"]
    for ax, d in zip(axes, sizes):
        for k, v in enumerate(speeds):
            ns = [n_of[s] for s in settings]
            ms = [table[s][(d, v)][0] * 100 for s in settings]
            cis = [table[s][(d, v)][1] * 100 for s in settings]
            shift = [n * (1 + 0.04 * (k - 1.5)) for n in ns]
            ax.errorbar(shift, ms, yerr=cis, fmt="o-", ms=4, lw=1, capsize=2, color=colours[k % 4], label=f"{v:.0f} m/s")
        ax.axhspan(-1, 1, color="0.9", zorder=0)
        ax.axhline(0, color="0.4", lw=0.8)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks([25, 50, 100, 200, 400])
        ax.set_xticklabels(["25", "50", "100", "200", "400"])
        ax.set_title(f"D = {d * 1e3:.0f} mm ({len(seeds)} beds)", fontsize=11)
        ax.set_xlabel("N = t_c / dt", fontsize=11)
        ax.tick_params(labelsize=10)
    axes[0].set_ylabel("max-depth bias vs paper dt (%), 95 % CI", fontsize=11)
    axes[0].set_ylim(-6, 12)
    axes[-1].legend(fontsize=9, loc="upper right")
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{stem}.{ext}", dpi=130)
    print(f"\nwrote {stem}.png, {stem}.svg")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
