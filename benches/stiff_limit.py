#!/usr/bin/env python3
"""Issue 37's stiff-limit study from its sweep folders (fixtures/sweeps/stiff-limit/*.toml).

Each run of the study records its whole trajectory to a time cap with the first-descent stop
rule off (fixtures/scenes/stiff-limit/*.toml), so what happened is read from the trajectory
here, not from a rule that calls a turning point an arrest. Per run (`plunge-replay` of
/projectile/state, `plunge-stats --json` for the two surfaces and the overlap):

- the end state at the cap: `left` (the projectile's lowest point above the column-mean
  surface, rising: the bed threw it out; with the upward speed at which it crossed the
  surface), `rest` (its depth moved less than REST_DEPTH_M over the last REST_WINDOW_S),
  `rising` (going up inside the bed), `sinking` (still going down: its maximum depth is a lower
  bound, a censored run) or `bottomed` (it reached the floor);
- the maximum depth over [0, T] for growing windows T (to show where it stops changing), the
  first descent's maximum (to the first turning point after contact), the depth the default
  stop rule would have reported (v_y ≥ −1 % v₀ for 0.2 ms) and when.

Per preparation, rung (stiffness factor f) and speed: n, the end states, the mean maximum depth
from both surfaces with its 95 % t-interval over the runs whose maximum is final (every state
but `sinking`; with sinking runs the cell reports the lower bound "≥ mean over all runs at the
cap" and stays out of fits), the max overlap, the time of the maximum. Per rung: b of
depth = A·v^b (least squares on the log of the cell means over the uncensored speeds ≥ 10 m/s)
with a bootstrap CI over beds, the local slopes between neighbouring speeds, and the
curvature (quadratic term of the log-log fit, bootstrap CI): a curvature CI that excludes 0
says no single power law holds. Between rungs: the depth ratio D(4f)/D(f) per speed with a
bootstrap CI. Writes docs/stiff-limit/summary.json (layout stiff-limit/1, the issue's), a
Markdown report and figures.

    benches/stiff_limit.py --tools target/release --out docs/stiff-limit pour=SWEEP_DIR[,DIR…] [NAME=DIR …]

Per-run results are cached in SWEEP_DIR/stiff-limit-runs.jsonl (by file, size and mtime).
"""
import argparse
import csv
import io
import json
import math
import os
import re
import subprocess
import sys
from collections import defaultdict

import matplotlib
import numpy as np
from scipy import stats

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

BOOTSTRAP_RESAMPLES = 2000
REST_WINDOW_S = 2e-3
REST_DEPTH_M = 1e-5  # 1 % of a grain diameter
WINDOWS_S = [1e-3, 2e-3, 5e-3, 10e-3, 15e-3, 20e-3, 30e-3, 50e-3]
FIT_MIN_SPEED = 10.0


def tool_json(tools, args):
    out = subprocess.run([os.path.join(tools, "plunge-stats"), "--json", *args], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"plunge-stats {' '.join(args)}: {out.stderr.strip()}")
    return json.loads(out.stdout)


def trajectory(tools, path):
    out = subprocess.run([os.path.join(tools, "plunge-replay"), path, "-y", "^/projectile/state$", "--format", "csv"], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"plunge-replay {path}: {out.stderr.strip()}")
    rows = csv.DictReader(io.StringIO(out.stdout))
    t, depth, vy, contacts = [], [], [], []
    for r in rows:
        t.append(float(r["time_s"]))
        depth.append(float(r["depth_m"]))
        vy.append(float(r["vy_m_per_s"]))
        contacts.append(int(r["contact_count"]))
    return np.array(t), np.array(depth), np.array(vy), np.array(contacts)


def analyse_run(tools, path):
    """One run's end state, maxima and rule depths; depths below the column-mean surface (the
    recording's) and, shifted, below the highest top."""
    column = tool_json(tools, ["--include-not-arrested", path])["runs"][0]
    top = tool_json(tools, ["--include-not-arrested", "--surface", "highest-top", path])["runs"][0]
    shift = top["surface_height_m"] - column["surface_height_m"]  # depth_top = depth_column + shift
    t, depth, vy, contacts = trajectory(tools, path)
    v0 = column["impact_speed_m_per_s"]
    touched = np.nonzero(contacts > 0)[0]
    first = touched[0] if len(touched) else 0
    end = t[-1]
    # End state.
    last = t >= end - REST_WINDOW_S
    if column["stop_reason"] == "bottomed_out":
        state = "bottomed"
    elif depth[-1] < 0 and vy[-1] > 0:
        state = "left"
    elif depth[last].max() - depth[last].min() < REST_DEPTH_M:
        state = "rest"
    elif depth[-1] < depth[last].max() - REST_DEPTH_M and vy[-1] > 0:
        state = "rising"
    else:
        state = "sinking"
    leave_speed = None
    if state == "left":
        crossing = np.nonzero((depth[1:] < 0) & (depth[:-1] >= 0))[0]
        if len(crossing):
            leave_speed = float(vy[crossing[-1] + 1])
    k = int(np.argmax(depth))
    windows = {f"{w:g}": float(depth[t <= w].max()) for w in WINDOWS_S if w <= end + 1e-12}
    # First descent: to the first step after contact with v_y ≥ 0.
    turn = np.nonzero((np.arange(len(t)) > first) & (vy >= 0))[0]
    first_descent = float(depth[: turn[0] + 1].max()) if len(turn) else float(depth.max())
    # The default stop rule: v_y ≥ −1 % v₀ continuously for 0.2 ms after the first contact.
    rule_depth, rule_time = None, None
    slow = (vy >= -0.01 * v0) & (np.arange(len(t)) >= first)
    since = None
    for i in range(first, len(t)):
        if slow[i]:
            since = t[i] if since is None else since
            if t[i] - since >= 2e-4:
                rule_depth, rule_time = float(depth[: i + 1].max()), float(t[i])
                break
        else:
            since = None
    return {
        "seed": column["seed"],
        "impact_speed_m_per_s": v0,
        "projectile_diameter_m": column["projectile_diameter_m"],
        "state": state,
        "leave_speed_m_per_s": leave_speed,
        "end_time_s": float(end),
        "max_depth_column_mean_m": float(depth[k]),
        "max_depth_highest_top_m": float(depth[k] + shift),
        "time_of_max_depth_s": float(t[k]),
        "max_depth_within_window_column_mean_m": windows,
        "first_descent_max_depth_column_mean_m": first_descent,
        "default_rule_depth_column_mean_m": rule_depth,
        "default_rule_time_s": rule_time,
        "final_depth_column_mean_m": float(depth[-1]),
        "max_overlap_ratio": column["max_overlap_ratio"],
        "surface_shift_m": shift,
    }


def factor_of(folder):
    m = re.search(r"contact\.stiffness_factor=([0-9.e+-]+)", folder)
    return m.group(1) if m else "1"


def runs_of(tools, sweep):
    """Every finished run of a sweep folder, analysed (cached)."""
    cache_path = os.path.join(sweep, "stiff-limit-runs.jsonl")
    cache = {}
    if os.path.exists(cache_path):
        with open(cache_path) as f:
            for line in f:
                r = json.loads(line)
                cache[r["cache_key"]] = r
    manifest = [json.loads(l) for l in open(os.path.join(sweep, "manifest.jsonl"))]
    results = []
    with open(cache_path, "a") as journal:
        for job in manifest:
            path = job["output"]
            if not os.path.exists(path):
                continue
            st = os.stat(path)
            key = f"{path}|{st.st_size}|{st.st_mtime_ns}"
            if key not in cache:
                try:
                    r = analyse_run(tools, path)
                except RuntimeError as e:
                    print(f"skipped: {e}", file=sys.stderr)
                    continue
                r["cache_key"] = key
                r["file"] = path
                r["stiffness_factor"] = factor_of(os.path.relpath(path, sweep))
                journal.write(json.dumps(r) + "\n")
                journal.flush()
                cache[key] = r
            results.append(cache[key])
    return results


def mean_ci(x):
    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return float(x.mean()), None, None
    sd = x.std(ddof=1)
    return float(x.mean()), float(stats.t.ppf(0.975, len(x) - 1) * sd / math.sqrt(len(x))), float(sd)


def fit_loglog(speeds, depths, degree=1):
    return np.polyfit(np.log(speeds), np.log(depths), degree)


def cells_of(runs):
    cells = defaultdict(list)
    for r in runs:
        cells[(r["stiffness_factor"], r["projectile_diameter_m"], r["impact_speed_m_per_s"])].append(r)
    return cells


def cell_summary(rs):
    states = defaultdict(int)
    for r in rs:
        states[r["state"]] += 1
    final = [r for r in rs if r["state"] != "sinking"]
    out = {"n": len(rs), "states": dict(states), "censored": states["sinking"]}
    for surface in ["highest_top", "column_mean"]:
        key = f"max_depth_{surface}_m"
        if states["sinking"] == 0:
            m, h, sd = mean_ci([r[key] for r in rs])
            out[f"mean_{key}"], out[f"ci95_{key}"], out[f"sd_{key}"] = m, h, sd
        else:
            out[f"mean_{key}"], out[f"ci95_{key}"], out[f"sd_{key}"] = None, None, None
            out[f"lower_bound_{key}"] = float(np.mean([r[key] for r in rs]))
    out["max_overlap_ratio"] = float(max(r["max_overlap_ratio"] for r in rs))
    out["mean_time_of_max_depth_s"] = float(np.mean([r["time_of_max_depth_s"] for r in rs]))
    out["mean_first_descent_max_depth_column_mean_m"] = float(np.mean([r["first_descent_max_depth_column_mean_m"] for r in rs]))
    ruled = [r for r in rs if r["default_rule_depth_column_mean_m"] is not None]
    out["default_rule_arrested"] = len(ruled)
    if ruled:
        out["mean_default_rule_depth_column_mean_m"] = float(np.mean([r["default_rule_depth_column_mean_m"] for r in ruled]))
    leaves = [r["leave_speed_m_per_s"] for r in rs if r["leave_speed_m_per_s"] is not None]
    if leaves:
        out["mean_leave_speed_m_per_s"] = float(np.mean(leaves))
    out["n_final"] = len(final)
    return out


def exponent(cells, f, d, surface="highest_top"):
    """b over the uncensored speeds ≥ FIT_MIN_SPEED, with bootstrap CIs over beds for b and for
    the log-log curvature; None when fewer than three speeds qualify."""
    key = f"max_depth_{surface}_m"
    speeds = sorted(v for (ff, dd, v), rs in cells.items() if ff == f and dd == d and v >= FIT_MIN_SPEED and all(r["state"] != "sinking" for r in rs))
    if len(speeds) < 3:
        return None
    by_seed = defaultdict(dict)
    for v in speeds:
        for r in cells[(f, d, v)]:
            by_seed[r["seed"]][v] = r[key]
    seeds = sorted(s for s, row in by_seed.items() if len(row) == len(speeds))
    table = np.array([[by_seed[s][v] for v in speeds] for s in seeds])
    means = table.mean(axis=0)
    if np.any(means <= 0):
        return None
    b = fit_loglog(speeds, means)[0]
    curvature = fit_loglog(speeds, means, 2)[0]
    rng = np.random.default_rng(37)
    bs, cs = [], []
    for _ in range(BOOTSTRAP_RESAMPLES):
        sample = table[rng.integers(0, len(seeds), len(seeds))].mean(axis=0)
        if np.all(sample > 0):
            bs.append(fit_loglog(speeds, sample)[0])
            cs.append(fit_loglog(speeds, sample, 2)[0])
    local = [math.log(means[i + 1] / means[i]) / math.log(speeds[i + 1] / speeds[i]) for i in range(len(speeds) - 1)]
    residuals = np.log(means) - np.polyval(fit_loglog(speeds, means), np.log(speeds))
    c_low, c_high = np.percentile(cs, [2.5, 97.5])
    return {
        "value": float(b),
        "low": float(np.percentile(bs, 2.5)),
        "high": float(np.percentile(bs, 97.5)),
        "beds": len(seeds),
        "speeds_m_per_s": speeds,
        "local_slopes": [float(x) for x in local],
        "log_residuals": [float(x) for x in residuals],
        "curvature": {"value": float(curvature), "low": float(c_low), "high": float(c_high)},
        "power_law": bool(c_low <= 0 <= c_high),
    }


def ratio_ci(a, b):
    """Mean(b)/mean(a) with a bootstrap 95 % CI (independent resamples)."""
    a, b = np.asarray(a), np.asarray(b)
    rng = np.random.default_rng(4)
    rs = [b[rng.integers(0, len(b), len(b))].mean() / a[rng.integers(0, len(a), len(a))].mean() for _ in range(BOOTSTRAP_RESAMPLES)]
    return float(b.mean() / a.mean()), float(np.percentile(rs, 2.5)), float(np.percentile(rs, 97.5))


def mm(x):
    return "—" if x is None else f"{x * 1e3:.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tools", default="target/release")
    ap.add_argument("--out", default="docs/stiff-limit")
    ap.add_argument("sweeps", nargs="+", help="NAME=SWEEP_DIR[,SWEEP_DIR…] (the sweeps of one preparation)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    summary = {"layout": "stiff-limit/1", "preparations": {}}
    report = ["# Stiff-limit study: the numbers (benches/stiff_limit.py)", ""]
    for spec in args.sweeps:
        name, folders = spec.split("=", 1)
        # One preparation may come from several sweeps (a ladder and its top rung): DIR,DIR.
        sweep = folders.split(",")[0]
        runs = [r for folder in folders.split(",") for r in runs_of(args.tools, folder)]
        cells = cells_of(runs)
        factors = sorted({f for f, _, _ in cells}, key=float)
        diameters = sorted({d for _, d, _ in cells})
        prep = {"scene": None, "stiffness_factors": {}}
        manifest = [json.loads(l) for l in open(os.path.join(sweep, "manifest.jsonl"))]
        if manifest and manifest[0].get("scene"):
            prep["scene"] = os.path.relpath(manifest[0]["scene"], os.getcwd())
        report += [f"## {name} ({len(runs)} runs)", ""]
        for d in diameters:
            report += [f"### {d * 1e3:g} mm projectile", "",
                       "| f | v₀ (m/s) | n | end states | max depth, highest top (mm) | column mean (mm) | first descent (mm) | default rule: arrested, depth (mm) | t of max (ms) | max overlap / r |",
                       "|---|---|---|---|---|---|---|---|---|---|"]
            for f in factors:
                speeds = sorted(v for ff, dd, v in cells if ff == f and dd == d)
                entry = prep["stiffness_factors"].setdefault(f, {"seeds": [], "speeds_m_per_s": {}})
                seeds = set()
                for v in speeds:
                    rs = cells[(f, d, v)]
                    seeds |= {r["seed"] for r in rs}
                    c = cell_summary(rs)
                    states = ", ".join(f"{k} {n}" for k, n in sorted(c["states"].items()))
                    def show(surface):
                        key = f"max_depth_{surface}_m"
                        if c[f"mean_{key}"] is None:
                            return f"≥ {mm(c[f'lower_bound_{key}'])} (censored)"
                        return f"{mm(c[f'mean_{key}'])} ± {mm(c[f'ci95_{key}'])}"
                    rule = f"{c['default_rule_arrested']}, {mm(c.get('mean_default_rule_depth_column_mean_m'))}"
                    report.append(f"| {f} | {v:g} | {c['n']} | {states} | {show('highest_top')} | {show('column_mean')} | {mm(c['mean_first_descent_max_depth_column_mean_m'])} | {rule} | {c['mean_time_of_max_depth_s'] * 1e3:.2f} | {c['max_overlap_ratio']:.3f} |")
                    if d == 0.003:
                        entry["speeds_m_per_s"][f"{v:g}"] = {
                            "n": c["n"] - c["censored"],
                            "not_arrested": c["censored"],
                            "mean_max_depth_highest_top_m": c["mean_max_depth_highest_top_m"],
                            "ci95_half_width_highest_top_m": c["ci95_max_depth_highest_top_m"],
                            "mean_max_depth_column_mean_m": c["mean_max_depth_column_mean_m"],
                            "ci95_half_width_column_mean_m": c["ci95_max_depth_column_mean_m"],
                            "end_states": c["states"],
                            "max_overlap_ratio": c["max_overlap_ratio"],
                            "mean_time_of_max_depth_s": c["mean_time_of_max_depth_s"],
                        }
                if d == 0.003:
                    entry["seeds"] = sorted(seeds)
                    fit = exponent(cells, f, d)
                    entry["b_highest_top"] = None if fit is None else {k: fit[k] for k in ["value", "low", "high"]}
                    entry["b_highest_top_evidence"] = fit
            report.append("")
            report += ["| f | b, highest top [95 % CI] | beds | local slopes | curvature [95 % CI] | one power law? |", "|---|---|---|---|---|---|"]
            for f in factors:
                fit = exponent(cells, f, d)
                if fit is None:
                    report.append(f"| {f} | — (fewer than 3 uncensored speeds ≥ {FIT_MIN_SPEED:g} m/s) | | | | |")
                    continue
                slopes = ", ".join(f"{x:.2f}" for x in fit["local_slopes"])
                c = fit["curvature"]
                report.append(f"| {f} | {fit['value']:.3f} [{fit['low']:.3f}, {fit['high']:.3f}] | {fit['beds']} | {slopes} | {c['value']:+.3f} [{c['low']:+.3f}, {c['high']:+.3f}] | {'consistent' if fit['power_law'] else 'no: curved'} |")
            report.append("")
            report += ["Depth ratio between rungs, D(f₂)/D(f₁), highest top [95 % CI] (uncensored cells):", "", "| f₁ → f₂ | " + " | ".join(f"{v:g} m/s" for v in sorted({v for _, dd, v in cells if dd == d})) + " |", "|---|" + "---|" * len({v for _, dd, v in cells if dd == d})]
            for f1, f2 in zip(factors, factors[1:]):
                row = []
                for v in sorted({v for _, dd, v in cells if dd == d}):
                    a, b = cells.get((f1, d, v)), cells.get((f2, d, v))
                    if not a or not b or any(r["state"] == "sinking" for r in a + b):
                        row.append("—")
                        continue
                    r, lo, hi = ratio_ci([x["max_depth_highest_top_m"] for x in a], [x["max_depth_highest_top_m"] for x in b])
                    row.append(f"{r:.3f} [{lo:.3f}, {hi:.3f}]")
                report.append(f"| {f1} → {f2} | " + " | ".join(row) + " |")
            report.append("")
        summary["preparations"][name] = prep
        figures(name, cells, factors, args.out)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1, sort_keys=True)
    with open(os.path.join(args.out, "numbers.md"), "w") as f:
        f.write("\n".join(report) + "\n")
    print("\n".join(report))


def figures(name, cells, factors, out):
    d = 0.003
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for f in factors:
        speeds = sorted(v for ff, dd, v in cells if ff == f and dd == d)
        xs, ys, es, cens = [], [], [], []
        for v in speeds:
            c = cell_summary(cells[(f, d, v)])
            if c["mean_max_depth_highest_top_m"] is not None:
                xs.append(v), ys.append(c["mean_max_depth_highest_top_m"] * 1e3), es.append((c["ci95_max_depth_highest_top_m"] or 0) * 1e3)
            else:
                cens.append((v, c["lower_bound_max_depth_highest_top_m"] * 1e3))
        line = axes[0].errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=f"f = {f}")
        if cens:
            axes[0].plot([c[0] for c in cens], [c[1] for c in cens], marker="^", linestyle="none", color=line[0].get_color(), markerfacecolor="none")
    axes[0].set_xscale("log"), axes[0].set_yscale("log")
    all_speeds = sorted({v for _, dd, v in cells if dd == d})
    axes[0].set_xticks(all_speeds, [f"{v:g}" for v in all_speeds])
    axes[0].xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    low, high = axes[0].get_ylim()
    ticks = [t for t in (1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30, 40) if low <= t <= high]
    axes[0].set_yticks(ticks, [f"{t:g}" for t in ticks])
    axes[0].yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    axes[0].set_xlabel("impact speed (m/s)"), axes[0].set_ylabel("mean max depth below the highest top (mm)")
    axes[0].set_title(f"{name}: 3 mm projectile (open triangles: censored, lower bounds)")
    axes[0].legend(fontsize=8)
    speeds = sorted({v for _, dd, v in cells if dd == d})
    for v in speeds:
        xs, ys, es, cens = [], [], [], []
        for f in factors:
            rs = cells.get((f, d, v))
            if rs:
                c = cell_summary(rs)
                if c["mean_max_depth_highest_top_m"] is not None:
                    xs.append(float(f)), ys.append(c["mean_max_depth_highest_top_m"] * 1e3), es.append((c["ci95_max_depth_highest_top_m"] or 0) * 1e3)
                else:
                    cens.append((float(f), c["lower_bound_max_depth_highest_top_m"] * 1e3))
        line = axes[1].errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=f"{v:g} m/s")
        if cens:
            axes[1].plot([c[0] for c in cens], [c[1] for c in cens], marker="^", linestyle="none", color=line[0].get_color(), markerfacecolor="none")
    axes[1].set_xscale("log")
    axes[1].set_xticks([float(f) for f in factors], factors)
    axes[1].xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    axes[1].set_xlabel("stiffness factor f (k × f, c_n × √f)"), axes[1].set_ylabel("mean max depth below the highest top (mm)")
    axes[1].set_title("depth against stiffness (open triangles: lower bounds)")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    for ext in ["png", "svg"]:
        fig.savefig(os.path.join(out, f"{name}-depth.{ext}"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
