"""Fields of `plunge-stats --json` in any layout: `plunge-stats/3` averages every run of a speed
and flags a mean with censored runs (`mean_is_lower_bound`); `plunge-stats/2` (its `layout` field) names
the mean's CI half-width `ci95_half_width_max_depth_m` and gives intervals as {low, high};
layout 1 (no `layout` field, before 2026-12-24) had `ci95_max_depth_m` and [low, high] pairs.
The committed docs/bed-structure/*.json files are of layout 1."""


def exponent_ci95(fit):
    """The fit's 95 % bootstrap CI of b as (low, high), or None."""
    ci = fit["exponent_ci95"]
    if ci is None:
        return None
    return (ci["low"], ci["high"]) if isinstance(ci, dict) else (ci[0], ci[1])


def ci95_half_width_max_depth_m(point):
    """The half-width of the 95 % CI of a speed point's mean max depth (m), or None."""
    return point["ci95_half_width_max_depth_m"] if "ci95_half_width_max_depth_m" in point else point["ci95_max_depth_m"]
