#!/usr/bin/env python3
"""Issue 25: the exponent b of depth ∝ v^b (3 mm projectile, 20–65 m/s) against the bed's
structure, from the analyses benches/bed_structure.sh leaves in OUT:

    benches/bed_structure.py OUT FIGURES_DIR > table.md

For every sweep of STUDY (and READINGS) found in OUT it prints one markdown row: beds, φ, Z,
|ψ₆| and the crystalline fraction (mean ± sd over the beds), b with its bootstrap 95 % CI over
beds for the column-mean surface and the highest top, the mean max depth at 35 m/s (± 95 % CI)
and the runs that did not arrest. Then the trend of b against φ over the STUDY points (least
squares weighted by 1/CI²), the φ where it crosses b = ½ with a 95 % interval (each point's b
redrawn from a normal law of its CI, 4000 times), and three figures in FIGURES_DIR: b against
φ, b against |ψ₆| (both surfaces, one marker per preparation family) and the 35 m/s depth
against φ (vertical bars: 95 % CIs; horizontal bars: the bed-to-bed sd of the structure).
Needs numpy and matplotlib (SVG for the docs, PNG beside it to look at).
"""
import json
import os
import statistics
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stats_layout import ci95_half_width_max_depth_m, exponent_ci95  # noqa: E402

# Sweep name → (label, preparation family); the families get one marker each.
STUDY = {
    "pour-prep-mu0.6": ("pour, preparation μ = 0.6", "pour"),
    "pour-spread0.2": ("pour, diameters ±20 %", "polydisperse pour"),
    "pour-prep-mu0.3": ("pour, preparation μ = 0.3", "pour"),
    "lammps-square-drop": ("square-lattice drop (LAMMPS recipe)", "square-lattice drop"),
    "pour": ("pour (preset)", "pour"),
    "lattice-drop": ("triangular-lattice drop", "triangular-lattice drop"),
    "pour-prep-mu0": ("pour, preparation μ = 0", "pour"),
}
# The paper's readings (fixtures/scenes/beds/paper-*.toml), tabulated beside the preset's pour.
READINGS = {
    "pour": "preset: 2050 discs of 1 mm, g",
    "paper-bed-1.5mm": "2050 discs of 1.5 mm",
    "paper-bed-1.5mm-985": "985 discs of 1.5 mm (fill 50 × 40 mm)",
    "paper-g0.8": "g_y = 0.8 g",
}
MARKERS = {"pour": "o", "polydisperse pour": "D", "square-lattice drop": "s", "triangular-lattice drop": "^"}


def load(out, name):
    paths = [f"{out}/{name}.{kind}.json" for kind in ("beds", "stats", "top")]
    if not all(os.path.exists(p) for p in paths):
        return None
    beds, column, top = (json.load(open(p)) for p in paths)
    structures = [b["structure"] for b in beds["beds"]]

    def spread(key):
        values = [s[key] for s in structures]
        return statistics.mean(values), statistics.stdev(values)

    def fit(stats):
        (group,) = stats["groups"]
        f = group["fit"]
        at35 = next(p for p in group["points"] if p["impact_speed_m_per_s"] == 35)
        not_arrested = sum(p["not_arrested"] for p in group["points"])
        runs = sum(p["runs"] for p in group["points"])
        return f["exponent"], exponent_ci95(f), at35["mean_max_depth_m"], ci95_half_width_max_depth_m(at35), runs, not_arrested

    return {
        "beds": len(structures),
        "phi": spread("packing_fraction"),
        "z": spread("coordination_number"),
        "psi6": spread("mean_psi6"),
        "crystalline": spread("crystalline_fraction"),
        "column": fit(column),
        "top": fit(top),
    }


def row(label, r):
    def b(f):
        exponent, (lo, hi), *_ = f
        return f"{exponent:.3f} [{lo:.3f}, {hi:.3f}] (±{(hi - lo) / 2:.3f})"

    def depth(f):
        return f"{f[2] * 1e3:.2f} ± {f[3] * 1e3:.2f}"

    pm = lambda m, digits: f"{m[0]:.{digits}f} ± {m[1]:.{digits}f}"  # noqa: E731
    runs, not_arrested = r["column"][4], r["column"][5]
    return (
        f"| {label} | {r['beds']} | {pm(r['phi'], 4)} | {pm(r['z'], 2)} | {pm(r['psi6'], 3)} | {pm(r['crystalline'], 2)} "
        f"| {b(r['column'])} | {b(r['top'])} | {depth(r['column'])} | {depth(r['top'])} | {runs} ({not_arrested}) |"
    )


HEADER = (
    "| beds | n | φ | Z | \\|ψ₆\\| | crystalline | b, column mean [95 % CI] | b, highest top [95 % CI] "
    "| depth at 35 m/s (mm), column mean | depth at 35 m/s (mm), highest top | arrested runs in fit (not arrested) |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def trend(points, surface):
    """Weighted straight line b(φ) and the φ where it crosses ½, with a 95 % interval."""
    phi = np.array([p["phi"][0] for p in points])
    b = np.array([p[surface][0] for p in points])
    sd = np.array([(p[surface][1][1] - p[surface][1][0]) / (2 * 1.96) for p in points])
    slope, intercept = np.polyfit(phi, b, 1, w=1 / sd)
    chi2 = float((((b - (slope * phi + intercept)) / sd) ** 2).sum())
    dof = len(points) - 2

    def interval(scale):
        rng = np.random.default_rng(25)
        crossings = []
        for _ in range(4000):
            s, i = np.polyfit(phi, b + rng.normal(0, scale * sd), 1, w=1 / sd)
            crossings.append((0.5 - i) / s)
        return tuple(np.percentile(crossings, [2.5, 97.5]))

    # The points scatter about the line more than their CIs allow (b is not a function of φ
    # alone): the second interval widens every CI by √(χ²/dof).
    return slope, intercept, (0.5 - intercept) / slope, interval(1.0), interval(max(1.0, np.sqrt(chi2 / dof))), chi2, dof


def figure(points, x_key, x_label, y_of, y_label, path, lines=None, half=False):
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    for surface, colour in (("column", "tab:blue"), ("top", "tab:red")):
        for family, marker in MARKERS.items():
            chosen = [p for p in points if p["family"] == family]
            if not chosen:
                continue
            x = [p[x_key][0] for p in chosen]
            y, err = zip(*(y_of(p, surface) for p in chosen))
            x_sd = [p[x_key][1] for p in chosen]  # bed-to-bed sd of the structure
            ax.errorbar(x, y, xerr=x_sd, yerr=np.array(err).T, fmt=marker, elinewidth=1, color=colour, capsize=3, ms=6,
                        label=f"{family}, {'column-mean' if surface == 'column' else 'highest-top'} surface")
            for xi, yi, p in zip(x, y, chosen):
                ax.annotate(f"n={p['beds']}", (xi, yi), textcoords="offset points", xytext=(6, -10), fontsize=8, color=colour)
        if lines and surface in lines:
            slope, intercept = lines[surface]
            xs = np.linspace(min(p[x_key][0] for p in points) - 0.005, max(p[x_key][0] for p in points) + 0.005, 2)
            ax.plot(xs, slope * xs + intercept, "--", color=colour, lw=1)
    if half:
        ax.axhline(0.5, color="grey", lw=1, ls=":")
        ax.text(ax.get_xlim()[0], 0.505, " b = ½ (the paper)", color="grey", fontsize=9, va="bottom")
    ax.set_xlabel(x_label, fontsize=11)
    ax.set_ylabel(y_label, fontsize=11)
    ax.tick_params(labelsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    fig.savefig(path.replace(".svg", ".png"), bbox_inches="tight")  # the picture to look at
    plt.close(fig)


def main():
    out, figures = sys.argv[1], sys.argv[2]
    os.makedirs(figures, exist_ok=True)
    study = []
    print("## The exponent against the bed (3 mm projectile, 20–65 m/s)\n")
    print(HEADER)
    for name, (label, family) in sorted(STUDY.items(), key=lambda kv: kv[0]):
        r = load(out, name)
        if r is None:
            continue
        r.update(name=name, label=label, family=family)
        study.append(r)
    study.sort(key=lambda r: r["phi"][0])
    for r in study:
        print(row(r["label"], r))
    lines = {}
    if len(study) >= 3:
        print()
        for surface in ("column", "top"):
            slope, intercept, crossing, (lo, hi), (wide_lo, wide_hi), chi2, dof = trend(study, surface)
            lines[surface] = (slope, intercept)
            name = "column-mean" if surface == "column" else "highest-top"
            print(
                f"- trend ({name} surface): b = {intercept:.2f} + {slope:.2f} φ, χ² = {chi2:.1f} for {dof} degrees of freedom; "
                f"b = ½ at φ = {crossing:.4f}: [{lo:.4f}, {hi:.4f}] from the points' CIs, "
                f"[{wide_lo:.4f}, {wide_hi:.4f}] with the scatter about the line"
            )
    print("\n## The paper's readings (pour, 3 mm projectile, 20–65 m/s)\n")
    print(HEADER.replace("| beds |", "| reading |", 1))
    for name, label in READINGS.items():
        r = load(out, name)
        if r is not None:
            print(row(label, r))
    if not study:
        return
    b_of = lambda p, s: (p[s][0], (p[s][0] - p[s][1][0], p[s][1][1] - p[s][0]))  # noqa: E731
    figure(study, "phi", "packing fraction φ (window mean over the beds)", b_of, "exponent b of depth ∝ v^b (20–65 m/s)",
           f"{figures}/b-vs-phi.svg", lines, half=True)
    figure(study, "psi6", "bond order |ψ₆| (window mean over the beds)", b_of, "exponent b of depth ∝ v^b (20–65 m/s)",
           f"{figures}/b-vs-psi6.svg", half=True)
    depth_of = lambda p, s: (p[s][2] * 1e3, (p[s][3] * 1e3, p[s][3] * 1e3))  # noqa: E731
    figure(study, "phi", "packing fraction φ (window mean over the beds)", depth_of, "mean max depth at 35 m/s (mm)",
           f"{figures}/depth35-vs-phi.svg")


if __name__ == "__main__":
    main()
