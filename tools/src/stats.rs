//! Ensembles over bed seeds: mean ± 95 % confidence interval of the max depth per impact
//! speed, a power-law fit depth = A·v^b in log space with a bootstrap CI on b, and local
//! slopes d ln(depth) / d ln(v) between neighbouring speeds (crossovers show as changes).
//!
//! A run stopped by the time cap or the floor has a depth that is a lower bound, not a
//! measurement (a censored run). A speed with censored runs is never presented as a measured
//! mean: its mean is over every run, each censored one at its depth when it stopped, and is
//! flagged as a lower bound of the cell's mean (the censored runs would only have gone deeper);
//! it stays out of the power-law fit and its local slopes are flagged. With
//! [`FitOptions::include_not_arrested`] the bounds are averaged and fitted as depths (the old
//! meaning, for studies that accept it). Every point says how many runs arrested and how many
//! did not.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use plunge_format::descent::StopReason;
use crate::analysis::RunStats;

/// Bootstrap resamples for the CI on b.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Which runs and speeds the ensembles and the power-law fit use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FitOptions {
    /// Lowest impact speed in the fit (m/s; `None`: no bound).
    pub min_speed_m_per_s: Option<f64>,
    /// Highest impact speed in the fit (m/s; `None`: no bound).
    pub max_speed_m_per_s: Option<f64>,
    /// Average and fit runs that were not arrested (time cap, bottomed out) as if their depth
    /// were measured.
    pub include_not_arrested: bool,
}

impl FitOptions {
    fn in_range(&self, speed_m_per_s: f64) -> bool {
        self.min_speed_m_per_s.is_none_or(|lo| speed_m_per_s >= lo) && self.max_speed_m_per_s.is_none_or(|hi| speed_m_per_s <= hi)
    }
}

/// The ensemble at one impact speed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpeedPoint {
    /// Impact speed (m/s).
    pub impact_speed_m_per_s: f64,
    /// Runs (bed seeds) in the mean: every run at this speed but interrupted ones.
    pub runs: usize,
    /// Runs at this speed whose depth is measured ([`StopReason::depth_is_measured`]: arrested
    /// by the first descent's end, at rest, or out of the bed).
    pub arrested: usize,
    /// Runs at this speed that were not arrested (time cap, floor: censored, their depth a
    /// lower bound; interrupted: left out of the mean).
    pub not_arrested: usize,
    /// Whether the mean is a lower bound of the cell's mean: some runs are censored (and
    /// `include_not_arrested` is off).
    pub mean_is_lower_bound: bool,
    /// Mean max depth over every run (m; `None` without runs); a lower bound when
    /// `mean_is_lower_bound`.
    pub mean_max_depth_m: Option<f64>,
    /// Sample standard deviation (m; `None` below two runs).
    pub std_max_depth_m: Option<f64>,
    /// Half-width of the 95 % CI of the mean, Student t (m; `None` below two runs).
    pub ci95_half_width_max_depth_m: Option<f64>,
    /// Whether the point is in the power-law fit (it has runs, is in the speed range and its
    /// mean is not a bound).
    pub in_fit: bool,
}

/// depth = A·v^b, fitted by least squares on (ln v, ln depth) of the ensemble means.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PowerLaw {
    /// Prefactor A (m·(s/m)^b).
    pub prefactor: f64,
    /// Exponent b.
    pub exponent: f64,
    /// 95 % bootstrap CI of b over beds (2.5 and 97.5 percentiles); `None` with one bed.
    pub exponent_ci95: Option<Interval>,
    /// R² of the log-log fit.
    pub r_squared: f64,
    /// Speeds in the fit; with two the line passes through both (R² = 1 says nothing).
    pub points: usize,
    /// Lowest and highest speed in the fit (m/s).
    pub speed_range_m_per_s: (f64, f64),
}

/// A group of runs (one projectile size, say) and what its ensemble says.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupStats {
    /// The group's label (its key's value).
    pub group: String,
    /// One point per impact speed, ascending.
    pub points: Vec<SpeedPoint>,
    /// The power-law fit, with two fitted speeds or more.
    pub fit: Option<PowerLaw>,
    /// The local exponent between each pair of neighbouring speeds.
    pub local_slopes: Vec<LocalSlope>,
}

/// A confidence interval: its lower and upper ends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

/// d ln(depth) / d ln(v) between two neighbouring speeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LocalSlope {
    /// Geometric mean of the two speeds (m/s).
    pub geometric_mean_speed_m_per_s: f64,
    /// ln(d₂/d₁) / ln(v₂/v₁).
    pub exponent: f64,
    /// Whether either mean is a lower bound (censored runs): the slope is not a measurement.
    pub censored: bool,
}

/// Two-sided 95 % Student-t quantile for `dof` degrees of freedom (the 0.975 quantile, from
/// statrs); NaN for 0.
pub fn t95(dof: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    match StudentsT::new(0.0, 1.0, dof as f64) {
        Ok(t) if dof > 0 => t.inverse_cdf(0.975),
        _ => f64::NAN,
    }
}

/// Least-squares line y = a + b x; returns (a, b, R²).
fn line_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = x.len() as f64;
    if x.len() < 2 {
        return None;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(x, y)| (x - mx) * (y - my)).sum();
    let syy: f64 = y.iter().map(|y| (y - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let r2 = if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 };
    Some((my - b * mx, b, r2))
}

/// Power-law fit depth = A·v^b of (speed, mean depth) points with positive depths (log-space
/// least squares); returns (A, b, R²).
pub fn power_law(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let kept: Vec<&(f64, f64)> = points.iter().filter(|(v, d)| *v > 0.0 && *d > 0.0).collect();
    let x: Vec<f64> = kept.iter().map(|(v, _)| v.ln()).collect();
    let y: Vec<f64> = kept.iter().map(|(_, d)| d.ln()).collect();
    line_fit(&x, &y).map(|(a, b, r2)| (a.exp(), b, r2))
}

/// The ensemble of a group's runs at each speed, and the runs each fitted speed averages
/// (by speed, ascending).
type Ensemble<'a> = (Vec<SpeedPoint>, Vec<(f64, Vec<&'a RunStats>)>);

/// Each speed's point, and the fitted speeds with the runs their means take.
fn ensemble<'a>(runs: &[&'a RunStats], options: &FitOptions) -> Ensemble<'a> {
    let mut by_speed: BTreeMap<u64, Vec<&RunStats>> = BTreeMap::new();
    for r in runs {
        by_speed.entry(r.impact_speed_m_per_s.to_bits()).or_default().push(r);
    }
    let mut speeds: Vec<(f64, Vec<&RunStats>)> = by_speed.into_values().map(|v| (v[0].impact_speed_m_per_s, v)).collect();
    speeds.sort_by(|a, b| a.0.total_cmp(&b.0));
    // An interrupted run (stopped by its user) measured nothing, not even a bound.
    let measured = |r: &&&RunStats| r.stop_reason != StopReason::Interrupted;
    let points: Vec<SpeedPoint> = speeds
        .iter()
        .map(|(v, all)| {
            let depths: Vec<f64> = all.iter().filter(measured).map(|r| r.max_depth_m).collect();
            let n = depths.len();
            let arrested = all.iter().filter(|r| r.stop_reason.depth_is_measured()).count();
            let mean = (n > 0).then(|| depths.iter().sum::<f64>() / n as f64);
            let std = mean.filter(|_| n > 1).map(|m| (depths.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
            let censored = arrested < n && !options.include_not_arrested;
            SpeedPoint {
                impact_speed_m_per_s: *v,
                runs: n,
                arrested,
                not_arrested: all.len() - arrested,
                mean_is_lower_bound: censored,
                mean_max_depth_m: mean,
                std_max_depth_m: std,
                ci95_half_width_max_depth_m: std.map(|s| t95(n - 1) * s / (n as f64).sqrt()),
                in_fit: n > 0 && options.in_range(*v) && !censored,
            }
        })
        .collect();
    let fitted = speeds
        .iter()
        .zip(&points)
        .filter(|(_, p)| p.in_fit)
        .map(|((v, all), _)| (*v, all.iter().filter(measured).copied().collect()))
        .collect();
    (points, fitted)
}

/// The fitted points' (speed, mean depth) that log space can take (both positive).
fn fitted_means(points: &[SpeedPoint]) -> Vec<(f64, f64)> {
    points
        .iter()
        .filter(|p| p.in_fit)
        .filter_map(|p| Some((p.impact_speed_m_per_s, p.mean_max_depth_m?)))
        .filter(|(v, d)| *v > 0.0 && *d > 0.0)
        .collect()
}

/// The statistics of one group of runs. Runs are matched across speeds by bed for the
/// bootstrap (one resample draws beds, and every speed uses the runs on those beds).
pub fn group_stats(group: &str, runs: &[&RunStats], options: &FitOptions) -> GroupStats {
    let (points, fitted) = ensemble(runs, options);
    let means = fitted_means(&points);
    let fit = power_law(&means).map(|(prefactor, exponent, r_squared)| PowerLaw {
        prefactor,
        exponent,
        exponent_ci95: bootstrap_exponent(&fitted),
        r_squared,
        points: means.len(),
        speed_range_m_per_s: (means[0].0, means[means.len() - 1].0),
    });
    let all_means: Vec<(f64, f64, bool)> =
        points.iter().filter_map(|p| Some((p.impact_speed_m_per_s, p.mean_max_depth_m?, p.mean_is_lower_bound))).collect();
    let local_slopes = all_means
        .windows(2)
        .filter(|w| w[0].1 > 0.0 && w[1].1 > 0.0)
        .map(|w| LocalSlope {
            geometric_mean_speed_m_per_s: (w[0].0 * w[1].0).sqrt(),
            exponent: (w[1].1 / w[0].1).ln() / (w[1].0 / w[0].0).ln(),
            censored: w[0].2 || w[1].2,
        })
        .collect();
    GroupStats { group: group.to_string(), points, fit, local_slopes }
}

/// The depths of a group's fitted runs by resampling unit (a bed; a bed seed when two
/// groups are paired) and fitted speed: what one bootstrap draw of units averages.
struct DepthsByUnit {
    speeds: Vec<f64>,
    /// `depths[unit][speed]`: the depths of the unit's runs at that speed, in input order.
    depths: Vec<Vec<Vec<f64>>>,
}

impl DepthsByUnit {
    /// The table of `units`, a run belonging to the unit `is_of` says.
    fn new<K>(fitted: &[(f64, Vec<&RunStats>)], units: &[K], is_of: impl Fn(&RunStats, &K) -> bool) -> Self {
        let depths = units
            .iter()
            .map(|u| fitted.iter().map(|(_, rs)| rs.iter().filter(|r| is_of(r, u)).map(|r| r.max_depth_m).collect()).collect())
            .collect();
        Self { speeds: fitted.iter().map(|(v, _)| *v).collect(), depths }
    }

    /// The power-law exponent of the means over the drawn units; every run of a drawn unit
    /// counts (several runs of one bed, as `--allow-mixed` lets in, all count in the means).
    fn exponent(&self, draw: &[usize]) -> Option<f64> {
        let means: Vec<(f64, f64)> = self
            .speeds
            .iter()
            .enumerate()
            .filter_map(|(s, v)| {
                let depths: Vec<f64> = draw.iter().flat_map(|&u| self.depths[u][s].iter().copied()).collect();
                (!depths.is_empty()).then(|| (*v, depths.iter().sum::<f64>() / depths.len() as f64))
            })
            .collect();
        power_law(&means).map(|(_, b, _)| b)
    }
}

/// The beds of fitted runs, each once, in the order of their seeds (so that beds with one
/// seed each resample exactly as by seed).
fn beds_by_seed<'a>(fitted: &[(f64, Vec<&'a RunStats>)]) -> Vec<&'a str> {
    let mut by_seed: Vec<(u64, &str)> = fitted.iter().flat_map(|(_, rs)| rs.iter().map(|r| (r.seed, r.bed.as_str()))).collect();
    by_seed.sort_unstable();
    let mut beds: Vec<&str> = Vec::new();
    for (_, bed) in by_seed {
        if !beds.contains(&bed) {
            beds.push(bed);
        }
    }
    beds
}

/// `n` units drawn with replacement.
fn draw(rng: &mut ChaCha8Rng, n: usize) -> Vec<usize> {
    (0..n).map(|_| rng.random_range(0..n)).collect()
}

/// The 2.5 and 97.5 percentiles of `values`, NaNs and infinities left out (`None` without a
/// finite value).
pub fn percentile_interval(mut values: Vec<f64>) -> Option<Interval> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(|a, b| a.total_cmp(b));
    let at = |q: f64| values[((q * (values.len() - 1) as f64).round() as usize).min(values.len() - 1)];
    Some(Interval { low: at(0.025), high: at(0.975) })
}

/// 95 % CI of the exponent by resampling beds (by [`RunStats::bed`]) with replacement (fixed RNG seed, so
/// the same runs give the same interval).
fn bootstrap_exponent(fitted: &[(f64, Vec<&RunStats>)]) -> Option<Interval> {
    let beds = beds_by_seed(fitted);
    if beds.len() < 2 || fitted.len() < 2 {
        return None;
    }
    let table = DepthsByUnit::new(fitted, &beds, |r, bed| r.bed == *bed);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let exponents = (0..BOOTSTRAP_RESAMPLES).filter_map(|_| table.exponent(&draw(&mut rng, beds.len()))).collect();
    percentile_interval(exponents)
}

/// How the bootstrap of an exponent difference draws beds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Resampling {
    /// Both groups have runs on the same bed seeds, one bed per seed in each: a draw takes
    /// the same seeds for both (what they share, a pour's random start say, cancels).
    PairedBySeed,
    /// Each group's beds drawn on their own.
    Independent,
}

/// The difference of two groups' power-law exponents, b(other) − b(baseline).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExponentDifference {
    /// b(other) − b(baseline), of the two fits.
    pub difference: f64,
    /// Its 95 % bootstrap CI over beds; `None` below two beds in either group.
    pub ci95: Option<Interval>,
    /// How beds were drawn.
    pub resampling: Resampling,
    /// Beds (resampling units) of the baseline and of the other group.
    pub beds: (usize, usize),
}

/// b(other) − b(baseline) with its bootstrap CI (paired by bed seed where both groups are on
/// the same seeds, independent otherwise); `None` when either group has no fit.
pub fn exponent_difference(baseline: &[&RunStats], other: &[&RunStats], options: &FitOptions) -> Option<ExponentDifference> {
    let (base_points, base_fitted) = ensemble(baseline, options);
    let (other_points, other_fitted) = ensemble(other, options);
    let (_, b_base, _) = power_law(&fitted_means(&base_points))?;
    let (_, b_other, _) = power_law(&fitted_means(&other_points))?;
    let (base_beds, other_beds) = (beds_by_seed(&base_fitted), beds_by_seed(&other_fitted));
    let seeds = |fitted: &[(f64, Vec<&RunStats>)], beds: usize| {
        let mut seeds: Vec<u64> = fitted.iter().flat_map(|(_, rs)| rs.iter().map(|r| r.seed)).collect();
        seeds.sort_unstable();
        seeds.dedup();
        // One bed per seed (a CSV bed's seed is a label several beds may share).
        (seeds.len() == beds).then_some(seeds)
    };
    let paired = match (seeds(&base_fitted, base_beds.len()), seeds(&other_fitted, other_beds.len())) {
        (Some(a), Some(b)) if a == b => Some(a),
        _ => None,
    };
    let enough = base_beds.len() >= 2 && other_beds.len() >= 2;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let differences: Vec<f64> = match &paired {
        _ if !enough => Vec::new(),
        Some(seeds) => {
            let base = DepthsByUnit::new(&base_fitted, seeds, |r, seed| r.seed == *seed);
            let other = DepthsByUnit::new(&other_fitted, seeds, |r, seed| r.seed == *seed);
            (0..BOOTSTRAP_RESAMPLES)
                .filter_map(|_| {
                    let units = draw(&mut rng, seeds.len());
                    Some(other.exponent(&units)? - base.exponent(&units)?)
                })
                .collect()
        }
        None => {
            let base = DepthsByUnit::new(&base_fitted, &base_beds, |r, bed| r.bed == *bed);
            let other = DepthsByUnit::new(&other_fitted, &other_beds, |r, bed| r.bed == *bed);
            (0..BOOTSTRAP_RESAMPLES)
                .filter_map(|_| {
                    let (b, o) = (draw(&mut rng, base_beds.len()), draw(&mut rng, other_beds.len()));
                    Some(other.exponent(&o)? - base.exponent(&b)?)
                })
                .collect()
        }
    };
    Some(ExponentDifference {
        difference: b_other - b_base,
        ci95: percentile_interval(differences),
        resampling: if paired.is_some() { Resampling::PairedBySeed } else { Resampling::Independent },
        beds: (base_beds.len(), other_beds.len()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_power_law_is_recovered() {
        let points: Vec<(f64, f64)> = [5.0, 10.0, 20.0, 40.0].iter().map(|v: &f64| (*v, 0.002 * v.powf(0.5))).collect();
        let (a, b, r2) = power_law(&points).expect("fit");
        assert!((a - 0.002).abs() < 1e-12 && (b - 0.5).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn t_quantiles_match_published_values() {
        // Two-sided 95 % quantiles t(0.975, dof) to 10 significant digits (as R's `qt` prints
        // them). The table this replaced was
        // off by up to 5e-4 (3 decimals, linear in 1/dof beyond 30).
        for (dof, t) in [(1, 12.70620474), (4, 2.776445105), (10, 2.228138852), (30, 2.042272456), (120, 1.979930405)] {
            assert!((t95(dof) - t).abs() < 1e-6, "t95({dof}) = {} against {t}", t95(dof));
        }
        // (statrs's inversion drifts beyond ~10^5 degrees of freedom: 1.95985 at 10^6, 1.2e-4
        // low; a CI here has beds − 1 of them.)
        assert!((t95(1000) - 1.962339081).abs() < 1e-6);
        assert!(t95(0).is_nan());
    }
}
