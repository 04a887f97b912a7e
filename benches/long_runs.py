#!/usr/bin/env python3
"""Where the sinking ends (docs/stiff-limit.md): for each run of a sweep folder recorded to a
long cap, the depth (column-mean surface, m → mm) at 10, 20, 30, 50, 75 and ~100 ms, the
maximum and its time, the verdict of the stop rule `rest` replayed on the samples
(`plunge-stats --stop-rule rest`), and v_y at the end; one Markdown row per run.

    benches/long_runs.py TOOLS_DIR SWEEP_DIR    # e.g. target/release stiff-pour-long
"""
import csv, io, json, subprocess, sys, glob, os
tools, folder = os.path.abspath(sys.argv[1]), sys.argv[2]
os.chdir(folder)
files = sorted(glob.glob("runs/*.mcap"))
stats = json.loads(subprocess.run([f"{tools}/plunge-stats", "--json", "--stop-rule", "rest", *files], capture_output=True, text=True).stdout)
byfile = {r["file"]: r for r in stats["runs"]}
print("| bed | v₀ (m/s) | depth at 10 / 20 / 30 / 50 / 75 / 100 ms (mm) | max (mm) at (ms) | rule `rest` | v_y at 100 ms (mm/s) |")
print("|---|---|---|---|---|---|")
for f in files:
    out = subprocess.run([f"{tools}/plunge-replay", f, "-y", "/projectile/state", "--format", "csv"], capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    t = [float(r["time_s"]) for r in rows]; d = [float(r["depth_m"]) for r in rows]; vy = [float(r["vy_m_per_s"]) for r in rows]
    def at(ts):
        k = min(range(len(t)), key=lambda i: abs(t[i] - ts)); return d[k]
    k = max(range(len(d)), key=lambda i: d[i])
    r = byfile[f]
    seed = f.split("seed")[1].split("-")[0]; v = f.split("-v")[1].split("mps")[0]
    print(f"| {seed} | {v} | " + " / ".join(f"{at(x)*1e3:.2f}" for x in [0.01, 0.02, 0.03, 0.05, 0.075, 0.0999]) + f" | {d[k]*1e3:.2f} at {t[k]*1e3:.1f} | {r['stop_reason']} | {vy[-1]*1e3:.1f} |")
