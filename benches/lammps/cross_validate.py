#!/usr/bin/env python3
"""plunge against LAMMPS at trajectory level, conventions matched, on one bed.

Usage: benches/lammps/cross_validate.py [--speeds 35,65] [--mu 0,0.1] [--clamp 1,0]
                                        [--time-s 2e-3] [--lever-arm contact_point|radius]
                                        [--stiffness-factor F] [--svg DIR] [--keep DIR]

--stiffness-factor F runs both codes with every law's stiffnesses × F and normal dampings × √F
(plunge's `contact.stiffness_factor`, on a bed prepared under those contacts; LAMMPS gets the
scaled laws from `plunge scene --json`).

Prepares the paper preset's seed-1 bed with plunge (`plunge prepare -o bed.csv`), then for
every case (friction μ, clamp, impact speed) runs
  - plunge on that bed with the LAMMPS recipe scene (fixtures/scenes/lammps-granular.toml
    for clamp 0, lammps-granular-limit-damping.toml for clamp 1; μ = 0 sets both laws'
    friction to 0), recording the projectile at every step, and
  - LAMMPS (benches/lammps/impact.in, `pair granular` + `fix wall/gran granular`, with
    limit_damping for clamp 1) on the same bed through bed_to_lammps.py, with the laws,
    step and gravity that `plunge scene --json` reports for that scene, printing the
    projectile at every step,
and compares the two trajectories step by step over the first descent.

One depth definition for both: the reference surface is the top of the highest bed disc
under the projectile's footprint at launch (the placement rule of both codes: the
projectile starts `start_gap_m` above it), the depth is that height minus the projectile's
lowest point, and the first descent ends at the first step with v_y ≥ 0. Printed per case:
both first-descent depths, their relative difference, and the largest |y_plunge − y_LAMMPS|
over the common first descent (also relative to the depth).

Needs: `lmp` (Debian `lammps`), cargo. Python 3.11 standard library only.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
RECIPES = {1: "lammps-granular-limit-damping.toml", 0: "lammps-granular.toml"}


def run(cmd, **kw):
    """Runs a command, failing with its output when it fails."""
    out = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed ({out.returncode}):\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    return out.stdout


def scene_file(work, clamp, mu, lever_arm):
    """The recipe scene with the case's friction coefficient (both laws) and lever arm."""
    text = (ROOT / "fixtures/scenes" / RECIPES[clamp]).read_text()
    text = text.replace('lever_arm = "contact_point"', f'lever_arm = "{lever_arm}"')
    text += f"\n[contact.bed_bed]\nfriction_coefficient = {mu!r}\n\n[contact.wall]\nfriction_coefficient = {mu!r}\n"
    path = work / f"scene-clamp{clamp}-mu{mu}-{lever_arm}.toml"
    path.write_text(text)
    return path


SETTINGS = []  # `--set` arguments of every plunge command (main() fills them)


def plunge_trajectory(bins, work, scene, bed, speed, time_s):
    """(steps, y, vy) of the projectile at every step of a plunge run, and the scene JSON."""
    info = json.loads(run([bins / "plunge", "scene", "--scene", scene, *SETTINGS, "--json"]))["scene"]
    dt = info["time"]["dt_s"]
    out = work / f"plunge-{scene.stem}-{speed}.mcap"
    run([bins / "plunge", "run", "--scene", scene, *SETTINGS, "--bed", bed, "-v", str(speed),
         "--time-cap-s", repr(time_s), "--sample-interval-s", repr(dt), "--frame-interval-s", "1",
         "--viewer-interval-s", "1", "--contact-events", "false", "--out-dir", work, "-o", out.name])
    lines = run([bins / "plunge-replay", out, "-y", "^/projectile/state$"]).splitlines()
    rows = [json.loads(line)["data"] for line in lines]  # `mcap cat --json`'s envelope
    out.unlink()
    return [r["step"] for r in rows], [r["y_m"] for r in rows], [r["vy_m_per_s"] for r in rows], info


def lammps_trajectory(work, bed, speed, info, clamp, steps):
    """(steps, y, vy) of the projectile at every step of the LAMMPS run, and the start y."""
    data = work / "impact.data"
    conv = run([sys.executable, HERE / "bed_to_lammps.py", bed, data, "--impact-speed-m-per-s", str(speed)])
    start_y = float(dict(kv.split("=") for kv in conv.split())["projectile_y_m"])
    laws = info["contact"]
    bb, wall = laws["bed_bed"], laws["wall"]
    if laws["projectile_bed"] != bb:
        sys.exit("impact.in uses one law for every pair: the scene's projectile law must be the bed's")
    g = info["gravity_m_per_s2"]
    if g[0] != 0.0:
        sys.exit("impact.in has vertical gravity only")
    var = {
        "data": data, "steps": steps, "clamp": clamp, "traj": 1,
        "kn": bb["normal_stiffness_n_per_m"], "cn": bb["normal_damping_n_s_per_m"],
        "kt": bb["tangential_stiffness_n_per_m"], "mu": bb["friction_coefficient"],
        "kn_wall": wall["normal_stiffness_n_per_m"], "cn_wall": wall["normal_damping_n_s_per_m"],
        "kt_wall": wall["tangential_stiffness_n_per_m"], "mu_wall": wall["friction_coefficient"],
        "dt": info["time"]["dt_s"], "g": -g[1],
    }
    args = [os.environ.get("LMP", "lmp"), "-in", HERE / "impact.in", "-log", "none", "-nocite"]
    for k, v in var.items():
        args += ["-var", k, repr(v) if isinstance(v, float) else str(v)]
    run(args, cwd=work, env={**os.environ, "OMP_NUM_THREADS": "1"})
    rows = [line.split() for line in (work / "traj.txt").read_text().splitlines() if line[:1].isdigit()]
    (work / "traj.txt").unlink()
    return [int(r[0]) for r in rows], [float(r[1]) for r in rows], [float(r[2]) for r in rows], start_y


def first_descent(steps, y, vy):
    """The samples up to (excluding) the first with v_y ≥ 0, as {step: y}."""
    out = {}
    for s, yy, v in zip(steps, y, vy):
        if s > 0 and v >= 0.0:
            break
        out[s] = yy
    return out


def nice_ticks(lo, hi, count=6):
    """Round ticks within lo..hi: the multiples of a step of 1, 2 or 5 × 10^k that gives about
    `count` of them."""
    raw = (hi - lo) / count
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if raw / power <= m * 1.5 or m == 10)
    first, last = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
    return [k * step for k in range(first, last + 1)]


def tick_text(x):
    """A tick's label: no trailing zeros, no rounding noise (`0.4`, `2`, `-0.5`)."""
    text = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def svg_plot(path, title, series, dt):
    """A small SVG of depth (mm) against time (ms) for a few named series, on round ticks."""
    w, h, m = 640, 400, 60
    xs = [s * dt * 1e3 for _, d in series for s in d]
    ys = [v * 1e3 for _, d in series for v in d.values()]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    x_ticks, y_ticks = nice_ticks(x0, x1), nice_ticks(y0, y1)
    px = lambda x: m + (x - x0) / (x1 - x0) * (w - 2 * m)
    py = lambda v: h - m - (v - y0) / (y1 - y0) * (h - 2 * m)
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e"]
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="13">',
             f'<rect width="{w}" height="{h}" fill="white"/>',
             f'<text x="{w / 2}" y="22" text-anchor="middle" font-size="15">{title}</text>',
             f'<line x1="{m}" y1="{h - m}" x2="{w - m}" y2="{h - m}" stroke="black"/>',
             f'<line x1="{m}" y1="{m}" x2="{m}" y2="{h - m}" stroke="black"/>',
             f'<text x="{w / 2}" y="{h - 15}" text-anchor="middle">time after launch (ms)</text>',
             f'<text x="18" y="{h / 2}" text-anchor="middle" transform="rotate(-90 18 {h / 2})">depth of the lowest point (mm)</text>']
    for tx in x_ticks:
        parts.append(f'<line x1="{px(tx):.1f}" y1="{h - m}" x2="{px(tx):.1f}" y2="{h - m + 5}" stroke="black"/>')
        parts.append(f'<text x="{px(tx):.1f}" y="{h - m + 19}" text-anchor="middle">{tick_text(tx)}</text>')
    for ty in y_ticks:
        parts.append(f'<line x1="{m}" y1="{py(ty):.1f}" x2="{w - m}" y2="{py(ty):.1f}" stroke="#dddddd"/>')
        parts.append(f'<text x="{m - 6}" y="{py(ty) + 4:.1f}" text-anchor="end">{tick_text(ty)}</text>')
    for c, (name, d) in enumerate(series):
        samples = sorted(d.items())
        pts = " ".join(f"{px(s * dt * 1e3):.1f},{py(v * 1e3):.1f}" for s, v in samples[:: max(1, len(samples) // 600)])
        dash = ' stroke-dasharray="6 4"' if c == 1 else ""
        parts.append(f'<polyline fill="none" stroke="{colours[c % 4]}" stroke-width="1.6"{dash} points="{pts}"/>')
        parts.append(f'<text x="{w - m - 210}" y="{h - m - 20 - 18 * c}" fill="{colours[c % 4]}">{name}</text>')
    parts.append("</svg>")
    Path(path).write_text("\n".join(parts) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="35,65", help="impact speeds (m/s), comma-separated")
    ap.add_argument("--mu", default="0,0.1", help="friction coefficients of both laws, comma-separated")
    ap.add_argument("--clamp", default="1,0", help="1 = limit_damping (clamped normal force), 0 = not")
    ap.add_argument("--time-s", type=float, default=2e-3, help="simulated time of each run (s)")
    ap.add_argument("--lever-arm", default="contact_point", choices=["contact_point", "radius"],
                    help="plunge's lever arm: the recipe's contact_point (LAMMPS), or radius to see what it changes")
    ap.add_argument("--svg", help="folder for a depth(t) SVG of each case")
    ap.add_argument("--keep", help="keep the work folder here (bed, scenes, data file)")
    ap.add_argument("--stiffness-factor", type=float, default=1.0,
                    help="every law's stiffnesses × F, normal dampings × √F, in both codes (dimensionless)")
    args = ap.parse_args()
    if args.stiffness_factor != 1.0:
        SETTINGS.extend(["--set", f"contact.stiffness_factor={args.stiffness_factor!r}"])

    run(["cargo", "build", "--release", "--quiet", "--workspace", "--manifest-path", ROOT / "Cargo.toml"])
    bins = ROOT / "target/release"
    work = Path(args.keep or tempfile.mkdtemp(prefix="plunge-xval-"))
    work.mkdir(parents=True, exist_ok=True)
    bed = work / ("bed.csv" if args.stiffness_factor == 1.0 else f"bed-f{args.stiffness_factor:g}.csv")
    if not bed.exists():
        run([bins / "plunge", "prepare", *SETTINGS, "-o", bed])

    print(f"stiffness factor {args.stiffness_factor:g}")
    print("| μ | clamp | v (m/s) | depth plunge (mm) | depth LAMMPS (mm) | difference | max abs. Δy over the first descent (m) | of the depth | descent steps plunge / LAMMPS |")
    print("|---|---|---|---|---|---|---|---|---|")
    for mu in map(float, args.mu.split(",")):
        for clamp in map(int, args.clamp.split(",")):
            scene = scene_file(work, clamp, mu, args.lever_arm)
            for speed in map(float, args.speeds.split(",")):
                ps, py_, pv, info = plunge_trajectory(bins, work, scene, bed, speed, args.time_s)
                dt = info["time"]["dt_s"]
                steps = max(ps)
                ls, ly, lv, start_y = lammps_trajectory(work, bed, speed, info, clamp, steps)
                # LAMMPS's run setup moves the projectile's y by a few ulps (read_data itself
                # keeps it exact); anything more means the two codes start from different states.
                if py_[0] != start_y or abs(ly[0] - start_y) > 1e-14 * start_y:
                    sys.exit(f"start heights differ: plunge {py_[0]!r}, LAMMPS {ly[0]!r}, converter {start_y!r}")
                radius = info["projectile"]["radius_m"]
                surface = start_y - radius - info["projectile"]["start_gap_m"]
                depth = lambda d: {s: surface - (y - radius) for s, y in d.items()}
                dp, dl = depth(first_descent(ps, py_, pv)), depth(first_descent(ls, ly, lv))
                common = sorted(set(dp) & set(dl))
                worst = max(abs(dp[s] - dl[s]) for s in common)
                a, b = max(dp.values()), max(dl.values())
                print(f"| {mu:g} | {clamp} | {speed:g} | {a * 1e3:.6f} | {b * 1e3:.6f} | {(a - b) / b * 100:+.2e} % "
                      f"| {worst:.2e} | {worst / b * 100:.2e} % | {len(dp)} / {len(dl)} |", flush=True)
                if args.svg:
                    # Beside the two codes: plunge with the other lever arm, to show what it changes.
                    other = "radius" if args.lever_arm == "contact_point" else "contact_point"
                    os_, oy, ov, _ = plunge_trajectory(bins, work, scene_file(work, clamp, mu, other), bed, speed, args.time_s)
                    Path(args.svg).mkdir(parents=True, exist_ok=True)
                    svg_plot(Path(args.svg) / f"xval-mu{mu:g}-clamp{clamp}-{speed:g}mps.svg",
                             f"μ = {mu:g}, clamp {clamp}, {speed:g} m/s: plunge vs LAMMPS pair granular",
                             [(f"plunge, lever arm {args.lever_arm}", dp), ("LAMMPS", dl),
                              (f"plunge, lever arm {other}", depth(first_descent(os_, oy, ov)))], dt)


if __name__ == "__main__":
    main()
