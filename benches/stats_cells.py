"""The cells of a plunge-stats ensemble (one `groups` entry of `plunge-stats --json`) as the
benches' markdown tables print them: projectile diameter (mm), arrested runs (not arrested),
the mean max depth at 20, 35 and 65 m/s (mm) and the fitted exponent b with its 95 % CI."""

from stats_layout import exponent_ci95


def group_cells(group, lowest_speed_m_per_s=0.0):
    points = {p["impact_speed_m_per_s"]: p for p in group["points"] if p["impact_speed_m_per_s"] >= lowest_speed_m_per_s}
    n = sum(p["runs"] for p in points.values())
    not_arrested = sum(p["not_arrested"] for p in points.values())

    def depth(v):
        mean = points.get(v, {}).get("mean_max_depth_m")
        return "n/a" if mean is None else f"{mean * 1e3:.2f}"

    f = group["fit"]
    ci = None if f is None else exponent_ci95(f)
    b = "n/a" if f is None else f"{f['exponent']:.3f}" + ("" if ci is None else f" [{ci[0]:.3f}, {ci[1]:.3f}]")
    return [f"{float(group['group']) * 1e3:g}", f"{n} ({not_arrested})", depth(20.0), depth(35.0), depth(65.0), b]
