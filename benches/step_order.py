#!/usr/bin/env python3
"""The order of the impact step's error before chaos hides it (issue 28 item 1).

One impact (the paper preset, 3 mm at 35 m/s, on BED) at the paper's dt and at N = t_c/dt of
the list, recorded for 0.6 ms; the projectile's height at a few early times is compared with
the reference's (a cubic spline through its samples every 5e-7 s), and the log-log slope of
the error against N is fitted over N = 400 … 25 (−1: first order, −2: second). Later in the
impact the difference is amplified by the packing's chaos and only ensembles say what a step
costs (benches/step_study.sh).

    benches/step_order.py PLUNGE PLUNGE_REPLAY BED OUT_DIR
"""
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

STEPS = [400, 200, 100, 50, 25]
TIMES_S = [5e-5, 1e-4, 1.5e-4, 2e-4]


def trajectory(plunge, replay, bed, out, name, steps_per_contact):
    """The projectile samples of one recorded impact."""
    scene = out / f"{name}.toml"
    scene.write_text('preset = "paper"\n' + (f"[time]\nsteps_per_contact = {steps_per_contact}\n" if steps_per_contact else ""))
    subprocess.run([plunge, "run", "--scene", scene, "--bed", bed, "--out-dir", out, "-o", f"{name}.mcap", "-v", "35",
                    "--time-cap-s", "6e-4", "--progress-interval-s", "0"], check=True, capture_output=True)
    csv = subprocess.run([replay, out / f"{name}.mcap", "-y", "^/projectile/state$", "--csv"], check=True, capture_output=True, text=True).stdout
    return pd.read_csv(io.StringIO(csv))


def main(plunge, replay, bed, out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ref = trajectory(plunge, replay, bed, out, "reference", None)
    height = CubicSpline(ref.time_s, ref.y_m)
    errors = {}
    for n in STEPS:
        run = trajectory(plunge, replay, bed, out, f"n{n}", n)
        row = []
        for t in TIMES_S:
            k = (run.time_s - t).abs().idxmin()
            row.append(abs(run.y_m[k] - height(run.time_s[k])))
        errors[n] = row
    print("| N | " + " | ".join(f"\\|Δy\\| at {t * 1e3:.2f} ms (m)" for t in TIMES_S) + " |")
    print("|---|" + "---|" * len(TIMES_S))
    for n in STEPS:
        print(f"| {n} | " + " | ".join(f"{e:.2e}" for e in errors[n]) + " |")
    slopes = [np.polyfit(np.log(STEPS), np.log([errors[n][k] for n in STEPS]), 1)[0] for k in range(len(TIMES_S))]
    print("| slope d log\\|Δy\\| / d log N | " + " | ".join(f"{s:+.2f}" for s in slopes) + " |")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(*sys.argv[1:])
