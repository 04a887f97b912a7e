#!/usr/bin/env python3
"""Issue 28's step study from `plunge accuracy`'s run journal (benches/step_study.sh runs it).

Reads OUT/runs.jsonl (one line per finished run; accuracy.json's `runs` works too). A bed
counts for a setting when it has that setting's and the reference's runs in every cell (size ×
speed), so a study stopped mid-bed, or one that ran some settings on more beds than others,
is analysed on whole beds, each setting on its own count. Twice: for the arrested runs (a
pair counts where both runs arrested: the depth plunge-stats fits), then for every run (a run
still sinking at the time cap counts with its depth there). Prints, per setting, cell by cell:
the paired bias against the paper's dt with its 95 % CI (t interval over beds), whether the CI
shows |bias| < 1 %, its paired SD and the beds a CI of ±0.5 % would need ((1.96·SD / 0.5 %)²,
the issue's target); the bias pooled over the cells (per bed, the mean of its cells' paired
differences); first- against second-order fits of the pooled bias in dt; the exponent b of
depth = A·v^b (least squares on the log of the ensemble means over the study's speeds) at each
setting beside the reference's, the difference paired by bed with a bootstrap CI; what else
moves with N (max overlap, energy balance error, runs not arrested); and draws bias against N
with CIs, one panel per size (PNG and SVG).

    benches/step_study.py OUT/runs.jsonl FIGURE_STEM     # FIGURE_STEM-arrested.png, -every-run.png (and .svg)
"""
import json
import math
import sys
from collections import defaultdict

import matplotlib
import numpy as np
from scipy import stats

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

BOOTSTRAP_RESAMPLES = 2000


def read_runs(path):
    """The study's runs: a JSON-lines journal, or accuracy.json's `runs`."""
    if path.endswith(".jsonl"):
        with open(path) as f:
            return [json.loads(line) for line in f if line.strip()]
    with open(path) as f:
        return json.load(f)["runs"]


def mean_ci(x):
    """Mean, 95 % t-interval half-width and SD of a sample."""
    x = np.asarray(x)
    sd = x.std(ddof=1)
    return x.mean(), stats.t.ppf(0.975, len(x) - 1) * sd / math.sqrt(len(x)), sd


def exponent(means_by_speed):
    """b of depth = A·v^b, least squares on log depth against log speed."""
    v = np.log(list(means_by_speed.keys()))
    d = np.log(list(means_by_speed.values()))
    return np.polyfit(v, d, 1)[0]


class Study:
    """The journal's runs indexed by (setting, size, speed, seed); with `arrested_only`, a pair
    of runs counts only where both arrested."""

    def __init__(self, runs, arrested_only):
        self.run = {(r["setting"], r["projectile_diameter_m"], r["impact_speed_m_per_s"], r["seed"]): r for r in runs}
        self.arrested_only = arrested_only
        self.n_of = {r["setting"]: r["steps_per_contact"] for r in runs}
        self.reference = next(s for s in self.n_of if s.startswith("reference"))
        self.settings = sorted((s for s in self.n_of if s != self.reference), key=lambda s: -self.n_of[s])
        self.sizes = sorted({r["projectile_diameter_m"] for r in runs})
        self.speeds = sorted({r["impact_speed_m_per_s"] for r in runs})
        self.cells = [(d, v) for d in self.sizes for v in self.speeds]
        seeds = sorted({r["seed"] for r in runs})
        self.beds = {s: [b for b in seeds if all((x, *c, b) in self.run for x in (s, self.reference) for c in self.cells)] for s in self.settings}

    def counted(self, setting, cell, bed):
        """Whether the pair (setting, reference) of `cell` on `bed` counts."""
        return not self.arrested_only or all(self.run[(x, *cell, bed)]["arrested"] for x in (setting, self.reference))

    def depth(self, which, setting, cell, bed):
        """The max depth (m) of `which` (the setting or the reference) in its pair with
        `setting`; NaN where the pair does not count."""
        run = self.run[(which, *cell, bed)]
        return run["max_depth_m"] if self.counted(setting, cell, bed) else math.nan

    def paired(self, setting, cell):
        """Bed → the relative same-bed difference from the reference (over the reference mean)."""
        beds = [b for b in self.beds[setting] if self.counted(setting, cell, b)]
        ref = np.array([self.depth(self.reference, setting, cell, b) for b in beds])
        own = np.array([self.depth(setting, setting, cell, b) for b in beds])
        return dict(zip(beds, (own - ref) / ref.mean()))

def cell_table(study):
    print("per cell: bias = mean paired (same-bed) difference / reference mean, 95 % CI; beds for a CI of ±0.5 %")
    print("| N | pairs | d (mm) | v0 (m/s) | bias ± 95 % CI | shown within ±1 % | paired SD | pairs for ±0.5 % |")
    print("|---|---|---|---|---|---|---|---|")
    table = {}
    for s in study.settings:
        for c in study.cells:
            diffs = list(study.paired(s, c).values())
            m, ci, sd = mean_ci(diffs)
            table[(s, c)] = (m, ci, sd, len(diffs))
            need = math.ceil((1.96 * sd / 0.005) ** 2)
            shown = "yes" if abs(m) + ci < 0.01 else "no"
            print(f"| {study.n_of[s]:.0f} | {len(diffs)} | {c[0] * 1e3:.0f} | {c[1]:.0f} | {m * 100:+.2f} % ± {ci * 100:.2f} % | {shown} | {sd * 100:.2f} % | {need} |")
    return table


def pooled_table(study, table):
    print("\npooled over the cells (a bed's mean paired difference), and the issue's rule (every cell's CI inside ±1 %):")
    print("| N | beds | pooled bias ± 95 % CI | largest cell \\|bias\\| + CI | cells shown within ±1 % |")
    print("|---|---|---|---|---|")
    pooled = {}
    for s in study.settings:
        by_cell = [study.paired(s, c) for c in study.cells]
        per_bed = [np.mean([d[b] for d in by_cell if b in d]) for b in study.beds[s] if any(b in d for d in by_cell)]
        m, ci, _ = mean_ci(per_bed)
        pooled[s] = (m, ci)
        cells = [table[(s, c)] for c in study.cells]
        worst = max(abs(a) + b for a, b, _, _ in cells)
        shown = sum(1 for a, b, _, _ in cells if abs(a) + b < 0.01)
        print(f"| {study.n_of[s]:.0f} | {len(study.beds[s])} | {m * 100:+.3f} % ± {ci * 100:.3f} % | {worst * 100:.2f} % | {shown} of {len(cells)} |")
    passing = [s for s in study.settings if all(abs(table[(s, c)][0]) + table[(s, c)][1] < 0.01 for c in study.cells)]
    if passing:
        s = min(passing, key=lambda s: study.n_of[s])
        print(f"coarsest step whose CI shows |bias| < 1 % in every cell: N = {study.n_of[s]:.0f} ({len(study.beds[s])} beds)")
    else:
        print("no N shows |bias| < 1 % in every cell")
    print("\nper cell, the steps whose own CI shows |bias| < 1 % (the settings ran on different bed counts, so a finer N can fail for want of beds):")
    print("| d (mm) | v0 (m/s) | N shown within ±1 % | coarsest: bias ± 95 % CI (pairs) |")
    print("|---|---|---|---|")
    for c in study.cells:
        shown = [s for s in study.settings if abs(table[(s, c)][0]) + table[(s, c)][1] < 0.01]
        if not shown:
            print(f"| {c[0] * 1e3:.0f} | {c[1]:.0f} | none | — |")
            continue
        coarsest = min(shown, key=lambda s: study.n_of[s])
        m, ci, _, pairs = table[(coarsest, c)]
        names = ", ".join(f"{study.n_of[s]:.0f}" for s in shown)
        print(f"| {c[0] * 1e3:.0f} | {c[1]:.0f} | {names} | N = {study.n_of[coarsest]:.0f}: {m * 100:+.2f} % ± {ci * 100:.2f} % ({pairs}) |")
    return pooled


def order_fits(study, pooled):
    print("\norder of the pooled bias in dt (bias = C·N^-p, weighted by 1/SE²):")
    ns = np.array([study.n_of[s] for s in study.settings])
    ys = np.array([pooled[s][0] for s in study.settings])
    ws = np.array([1 / max(pooled[s][1] / 1.96, 1e-12) ** 2 for s in study.settings])
    for p in (1, 2):
        xs = ns ** -float(p)
        c = (ws * xs * ys).sum() / (ws * xs * xs).sum()
        se = 1 / math.sqrt((ws * xs * xs).sum())
        chi2 = (ws * (ys - c * xs) ** 2).sum()
        print(f"  p = {p}: C = {c:+.4g} ± {1.96 * se:.2g} (95 %), χ² = {chi2:.2f} on {len(ns) - 1} dof")
    print(f"  no bias at all (C = 0): χ² = {(ws * ys ** 2).sum():.2f} on {len(ns)} dof")


def exponent_table(study):
    print("\nexponent b (depth = A·v^b over the study's speeds, ensemble means of the counted runs); b − b_ref paired by bed, 95 % bootstrap CI:")
    print("| N | beds | d (mm) | b | b_ref (same beds) | b − b_ref |")
    print("|---|---|---|---|---|---|")
    rng = np.random.default_rng(28)
    for s in study.settings:
        beds = study.beds[s]
        draws = rng.integers(0, len(beds), size=(BOOTSTRAP_RESAMPLES, len(beds)))
        for d in study.sizes:
            depth = {x: {v: np.array([study.depth(x, s, (d, v), bed) for bed in beds]) for v in study.speeds} for x in (s, study.reference)}
            b = exponent({v: np.nanmean(depth[s][v]) for v in study.speeds})
            b_ref = exponent({v: np.nanmean(depth[study.reference][v]) for v in study.speeds})
            with np.errstate(all="ignore"):
                diffs = [exponent({v: np.nanmean(depth[s][v][k]) for v in study.speeds}) - exponent({v: np.nanmean(depth[study.reference][v][k]) for v in study.speeds}) for k in draws]
            lo, hi = np.percentile(diffs, [2.5, 97.5])
            print(f"| {study.n_of[s]:.0f} | {len(beds)} | {d * 1e3:.0f} | {b:.3f} | {b_ref:.3f} | {b - b_ref:+.3f} [{lo:+.3f}, {hi:+.3f}] |")


def side_effects(study):
    print("\nwhat else moves with N (means over each setting's whole beds, the reference over the most; not arrested: runs at the time cap):")
    print("| setting | beds | d (mm) | v0 (m/s) | max overlap / r | energy balance error | not arrested |")
    print("|---|---|---|---|---|---|---|")
    for s in [study.reference] + study.settings:
        beds = study.beds[s] if s != study.reference else max(study.beds.values(), key=len)
        for c in study.cells:
            runs = [study.run[(s, *c, b)] for b in beds]
            overlap = np.mean([r["max_overlap_ratio"] for r in runs])
            balance = np.mean([r["energy_balance_error"] for r in runs])
            stuck = sum(1 for r in runs if not r["arrested"])
            print(f"| {'paper dt' if s == study.reference else 'N = %.0f' % study.n_of[s]} | {len(beds)} | {c[0] * 1e3:.0f} | {c[1]:.0f} | {overlap:.3f} | {balance * 100:.2f} % | {stuck} |")


def figure(study, table, stem):
    fig, axes = plt.subplots(1, len(study.sizes), figsize=(4.2 * len(study.sizes), 4.0), sharey=True)
    colours = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a"]
    ns = [study.n_of[s] for s in study.settings]
    for ax, d in zip(np.atleast_1d(axes), study.sizes):
        for k, v in enumerate(study.speeds):
            ms = [table[(s, (d, v))][0] * 100 for s in study.settings]
            cis = [table[(s, (d, v))][1] * 100 for s in study.settings]
            shift = [n * (1 + 0.04 * (k - 1.5)) for n in ns]
            ax.errorbar(shift, ms, yerr=cis, fmt="o-", ms=4, lw=1, capsize=2, color=colours[k % 4], label=f"{v:.0f} m/s")
        ax.axhspan(-1, 1, color="0.9", zorder=0)
        ax.axhline(0, color="0.4", lw=0.8)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks(ns)
        ax.set_xticklabels([f"{n:.0f}\n({len(study.beds[s])} beds)" for n, s in zip(ns, study.settings)], fontsize=8)
        ax.set_title(f"D = {d * 1e3:.0f} mm", fontsize=11)
        ax.set_xlabel("N = t_c / dt", fontsize=11)
        ax.tick_params(axis="y", labelsize=10)
    axes[0].set_ylabel("max-depth bias vs paper dt (%), 95 % CI", fontsize=11)
    axes[0].set_ylim(-6, 8)
    axes[-1].legend(fontsize=9, loc="upper right")
    fig.suptitle("arrested runs (pairs where both arrested)" if study.arrested_only else "every run (a run still sinking at the time cap: its depth there)", fontsize=11)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{stem}.{ext}", dpi=130)
    print(f"\nwrote {stem}.png, {stem}.svg")


def main(path, stem):
    runs = read_runs(path)
    for arrested_only, suffix in ((True, "arrested"), (False, "every-run")):
        study = Study(runs, arrested_only)
        counts = ", ".join(f"N = {study.n_of[s]:.0f}: {len(study.beds[s])}" for s in study.settings)
        print(f"# {'arrested runs' if arrested_only else 'every run'}\n")
        print(f"reference {study.reference}, N = {study.n_of[study.reference]:.1f}; whole beds per setting: {counts}\n")
        table = cell_table(study)
        pooled = pooled_table(study, table)
        order_fits(study, pooled)
        exponent_table(study)
        if not arrested_only:
            side_effects(study)
        figure(study, table, f"{stem}-{suffix}")
        print()


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
