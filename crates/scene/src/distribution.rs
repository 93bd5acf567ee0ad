//! Grain sizes: `particles.radius` (or a species' `radius`) as one value or a distribution
//! (uniform, truncated normal, truncated lognormal, discrete), its checks, and radii drawn
//! from it with a fixed seed.

use serde::{Deserialize, Serialize};

use crate::error::{invalid, SceneError};
use crate::random::Rng;

/// A radius as a scene gives it: one value, or a table naming a distribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RadiusText {
    One(f64),
    Distribution(Distribution),
}

/// How the weights of a discrete distribution count the grains.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WeightBy {
    /// Each value's share of the grains' mass (LIGGGHTS's `particledistribution/discrete`).
    #[default]
    Mass,
    /// Each value's share of the grains' number.
    Number,
}

/// Which law the radii follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// Uniform in radius between `min` and `max` (by number).
    Uniform,
    /// Normal of `mean` and `std` (m), truncated to [`min`, `max`] (default mean -/+ 3 std).
    Normal,
    /// ln r normal about ln `median` with `sigma`, truncated to [`min`, `max`] (default
    /// median exp(-/+ 3 sigma)).
    Lognormal,
    /// `values` with `weights` (by mass or by number).
    Discrete,
}

/// A size distribution: the keys its law reads; the others stay out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distribution {
    pub distribution: Law,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub median: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub weights: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub by: Option<WeightBy>,
}

/// Weights of a discrete distribution sum to 1 within this.
pub const WEIGHT_SUM_TOLERANCE: f64 = 1e-6;
/// Grid intervals of the truncated laws' moments (Simpson's rule; the density is smooth).
const MOMENT_INTERVALS: usize = 4000;

impl RadiusText {
    /// The largest radius a grain of it can have, m.
    pub fn largest(&self) -> f64 {
        match self {
            RadiusText::One(r) => *r,
            RadiusText::Distribution(d) => d.range().1,
        }
    }

    /// The mean of r^3 over grains by number, m^3 (a grain's volume is 4/3 pi of it).
    pub fn mean_cube(&self) -> f64 {
        match self {
            RadiusText::One(r) => r * r * r,
            RadiusText::Distribution(d) => d.mean_cube(),
        }
    }

    /// `n` radii drawn with `rng` (one value: n copies, no draw).
    pub fn draw(&self, n: usize, rng: &mut Rng) -> Vec<f64> {
        match self {
            RadiusText::One(r) => vec![*r; n],
            RadiusText::Distribution(d) => d.draw(n, rng),
        }
    }

    /// The distribution with its defaults spelled out, checked; `key` names it in errors.
    pub fn resolved(&self, key: &str) -> Result<RadiusText, SceneError> {
        match self {
            RadiusText::One(r) => Ok(RadiusText::One(*r)),
            RadiusText::Distribution(d) => d.resolved(key).map(RadiusText::Distribution),
        }
    }
}

impl Distribution {
    /// [min, max] once resolved (a discrete law's smallest and largest value).
    pub fn range(&self) -> (f64, f64) {
        if self.distribution == Law::Discrete {
            let lo = self.values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = self.values.iter().copied().fold(0.0, f64::max);
            return (lo, hi);
        }
        (self.min.unwrap_or(f64::NAN), self.max.unwrap_or(f64::NAN))
    }

    /// Spells out the default truncation and weighting, and checks every value, naming
    /// `key.min` etc.
    pub fn resolved(&self, key: &str) -> Result<Distribution, SceneError> {
        let mut d = self.clone();
        let sub = |k: &str| format!("{key}.{k}");
        let law = self.law_name();
        let need = |v: Option<f64>, k: &str| {
            v.ok_or_else(|| invalid(sub(k), format!("a {law} distribution needs {k}")))
        };
        let unused = |given: bool, k: &str| -> Result<(), SceneError> {
            if given {
                return Err(invalid(
                    sub(k),
                    format!("is not read by the {law} distribution; leave it out"),
                ));
            }
            Ok(())
        };
        let positive = |v: f64, k: &str| -> Result<(), SceneError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    sub(k),
                    format!("{v} must be a positive length in m"),
                ))
            }
        };
        match d.distribution {
            Law::Uniform => {
                for (given, k) in [
                    (d.mean.is_some(), "mean"),
                    (d.std.is_some(), "std"),
                    (d.median.is_some(), "median"),
                    (d.sigma.is_some(), "sigma"),
                ] {
                    unused(given, k)?;
                }
                positive(need(d.min, "min")?, "min")?;
                positive(need(d.max, "max")?, "max")?;
            }
            Law::Normal => {
                unused(d.median.is_some(), "median")?;
                unused(d.sigma.is_some(), "sigma")?;
                let (mean, std) = (need(d.mean, "mean")?, need(d.std, "std")?);
                positive(mean, "mean")?;
                positive(std, "std")?;
                let lo = d.min.unwrap_or(mean - 3.0 * std);
                if lo <= 0.0 {
                    return Err(invalid(
                        sub("min"),
                        format!("mean - 3 std is {lo:e} m, not a radius: give min > 0 to truncate the normal law"),
                    ));
                }
                d.min = Some(lo);
                d.max = Some(d.max.unwrap_or(mean + 3.0 * std));
                // the window must hold a fair share of the law, or drawing never ends
                let (lo, hi) = (d.min.unwrap_or(0.0), d.max.unwrap_or(0.0));
                if lo > mean + 3.0 * std || hi < mean - 3.0 * std {
                    return Err(invalid(
                        sub("min"),
                        format!("[{lo:e}, {hi:e}] m lies beyond 3 std of the mean {mean:e} m: the law holds almost no grains there"),
                    ));
                }
            }
            Law::Lognormal => {
                unused(d.mean.is_some(), "mean")?;
                unused(d.std.is_some(), "std")?;
                let (median, sigma) = (need(d.median, "median")?, need(d.sigma, "sigma")?);
                positive(median, "median")?;
                if !(sigma.is_finite() && sigma > 0.0 && sigma <= 2.0) {
                    return Err(invalid(
                        sub("sigma"),
                        format!("{sigma} is outside (0, 2]: the standard deviation of ln r"),
                    ));
                }
                d.min = Some(d.min.unwrap_or(median * (-3.0 * sigma).exp()));
                d.max = Some(d.max.unwrap_or(median * (3.0 * sigma).exp()));
                let (lo, hi) = (d.min.unwrap_or(0.0), d.max.unwrap_or(0.0));
                positive(lo, "min")?;
                if lo > median * (3.0 * sigma).exp() || hi < median * (-3.0 * sigma).exp() {
                    return Err(invalid(
                        sub("min"),
                        format!("[{lo:e}, {hi:e}] m lies beyond 3 sigma of the median {median:e} m: the law holds almost no grains there"),
                    ));
                }
            }
            Law::Discrete => {
                for (given, k) in [
                    (d.min.is_some(), "min"),
                    (d.max.is_some(), "max"),
                    (d.mean.is_some(), "mean"),
                    (d.std.is_some(), "std"),
                    (d.median.is_some(), "median"),
                    (d.sigma.is_some(), "sigma"),
                ] {
                    unused(given, k)?;
                }
                if d.values.is_empty() {
                    return Err(invalid(
                        sub("values"),
                        "a discrete distribution needs values (radii, m)".into(),
                    ));
                }
                if d.weights.len() != d.values.len() {
                    return Err(invalid(
                        sub("weights"),
                        format!(
                            "{} weights for {} values: give one weight per value",
                            d.weights.len(),
                            d.values.len()
                        ),
                    ));
                }
                for (k, v) in d.values.iter().enumerate() {
                    positive(*v, &format!("values[{k}]"))?;
                }
                for (k, w) in d.weights.iter().enumerate() {
                    if !(w.is_finite() && *w >= 0.0) {
                        return Err(invalid(
                            sub(&format!("weights[{k}]")),
                            format!("{w} is not a weight >= 0"),
                        ));
                    }
                }
                let sum: f64 = d.weights.iter().sum();
                if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
                    return Err(invalid(
                        sub("weights"),
                        format!("sum to {sum}, not 1: weights are each value's fraction (of the mass, or with by = \"number\" of the count)"),
                    ));
                }
                d.by = Some(d.by.unwrap_or_default());
            }
        }
        if d.distribution != Law::Discrete {
            unused(!d.values.is_empty(), "values")?;
            unused(!d.weights.is_empty(), "weights")?;
            unused(d.by.is_some(), "by")?;
            let (lo, hi) = d.range();
            positive(lo, "min")?;
            positive(hi, "max")?;
            if lo >= hi {
                return Err(invalid(
                    sub("min"),
                    format!("min {lo:e} m is not below max {hi:e} m"),
                ));
            }
        }
        Ok(d)
    }

    fn law_name(&self) -> &'static str {
        match self.distribution {
            Law::Uniform => "uniform",
            Law::Normal => "normal",
            Law::Lognormal => "lognormal",
            Law::Discrete => "discrete",
        }
    }

    /// The number fraction of each discrete value (weights by mass turned into counts: a
    /// value's share of the number is its mass share over its grain's mass).
    pub fn number_fractions(&self) -> Vec<f64> {
        let raw: Vec<f64> = match self.by.unwrap_or_default() {
            WeightBy::Number => self.weights.clone(),
            WeightBy::Mass => self
                .values
                .iter()
                .zip(&self.weights)
                .map(|(r, w)| w / (r * r * r))
                .collect(),
        };
        let sum: f64 = raw.iter().sum();
        raw.iter().map(|w| w / sum).collect()
    }

    /// The (unnormalised) density of the continuous laws at radius r.
    fn density(&self, r: f64) -> f64 {
        match self.distribution {
            Law::Uniform => 1.0,
            Law::Normal => {
                let (m, s) = (self.mean.unwrap_or(0.0), self.std.unwrap_or(1.0));
                (-0.5 * ((r - m) / s).powi(2)).exp()
            }
            Law::Lognormal => {
                let (m, s) = (self.median.unwrap_or(1.0), self.sigma.unwrap_or(1.0));
                (-0.5 * ((r / m).ln() / s).powi(2)).exp() / r
            }
            Law::Discrete => 0.0,
        }
    }

    /// The mean of r^3 by number, m^3.
    pub fn mean_cube(&self) -> f64 {
        if self.distribution == Law::Discrete {
            return self
                .values
                .iter()
                .zip(self.number_fractions())
                .map(|(r, p)| p * r * r * r)
                .sum();
        }
        let (lo, hi) = self.range();
        let h = (hi - lo) / MOMENT_INTERVALS as f64;
        let (mut mass, mut cube) = (0.0, 0.0);
        for k in 0..=MOMENT_INTERVALS {
            let r = lo + k as f64 * h;
            let w = if k == 0 || k == MOMENT_INTERVALS {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let p = w * self.density(r);
            mass += p;
            cube += p * r * r * r;
        }
        cube / mass
    }

    /// `n` radii: a discrete law's counts by largest remainder, value by value; the
    /// continuous laws drawn (the truncated ones by rejection).
    pub fn draw(&self, n: usize, rng: &mut Rng) -> Vec<f64> {
        if self.distribution == Law::Discrete {
            let counts = largest_remainder(n, &self.number_fractions());
            return self
                .values
                .iter()
                .zip(counts)
                .flat_map(|(r, c)| std::iter::repeat_n(*r, c))
                .collect();
        }
        let (lo, hi) = self.range();
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let r = match self.distribution {
                Law::Uniform => lo + (hi - lo) * rng.uniform(),
                Law::Normal => self.mean.unwrap_or(0.0) + self.std.unwrap_or(0.0) * rng.normal(),
                _ => self.median.unwrap_or(0.0) * (self.sigma.unwrap_or(0.0) * rng.normal()).exp(),
            };
            if r >= lo && r <= hi {
                out.push(r);
            }
        }
        out
    }
}

/// `total` in whole parts in proportion to `weights`: each its floor, and what is left one each
/// to the largest remainders (ties to the first).
pub fn largest_remainder(total: usize, weights: &[f64]) -> Vec<usize> {
    let sum: f64 = weights.iter().sum();
    let exact: Vec<f64> = weights.iter().map(|w| total as f64 * w / sum).collect();
    let mut counts: Vec<usize> = exact.iter().map(|x| x.floor() as usize).collect();
    let mut order: Vec<usize> = (0..counts.len()).collect();
    order.sort_by(|&a, &b| {
        (exact[b] - exact[b].floor())
            .total_cmp(&(exact[a] - exact[a].floor()))
            .then(a.cmp(&b))
    });
    let short = total - counts.iter().sum::<usize>();
    for &k in order.iter().take(short) {
        counts[k] += 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Distribution {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn discrete_weights_by_mass_become_number_fractions_by_the_grains_volume() {
        let d =
            table("distribution = \"discrete\"\nvalues = [0.0015, 0.003]\nweights = [0.5, 0.5]")
                .resolved("particles.radius")
                .unwrap();
        assert_eq!(d.by, Some(WeightBy::Mass));
        let p = d.number_fractions();
        // equal masses: eight small grains for each large one
        assert!((p[0] / p[1] - 8.0).abs() < 1e-12, "{p:?}");
        let radii = d.draw(900, &mut Rng::new(1));
        assert_eq!(radii.iter().filter(|r| **r == 0.0015).count(), 800);
        let by_number = table("distribution = \"discrete\"\nvalues = [0.0015, 0.003]\nweights = [0.5, 0.5]\nby = \"number\"");
        assert_eq!(
            by_number.resolved("k").unwrap().number_fractions(),
            vec![0.5, 0.5]
        );
    }

    #[test]
    fn truncated_laws_stay_in_their_window_and_a_seed_gives_the_same_radii() {
        let d = table(
            "distribution = \"lognormal\"\nmedian = 0.002\nsigma = 0.3\nmin = 0.0015\nmax = 0.003",
        )
        .resolved("particles.radius")
        .unwrap();
        let a = d.draw(2000, &mut Rng::new(7));
        assert!(a.iter().all(|r| (0.0015..=0.003).contains(r)));
        assert_eq!(a, d.draw(2000, &mut Rng::new(7)));
        // the sample's mean cube is the integrated one within its standard error
        let m = a.iter().map(|r| r * r * r).sum::<f64>() / a.len() as f64;
        let sd = (a.iter().map(|r| (r * r * r - m).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        assert!((m - d.mean_cube()).abs() < 4.0 * sd / (a.len() as f64).sqrt());
        let n = table("distribution = \"normal\"\nmean = 0.002\nstd = 0.0002")
            .resolved("k")
            .unwrap();
        assert_eq!(n.range(), (0.002 - 3.0 * 0.0002, 0.002 + 3.0 * 0.0002));
    }

    #[test]
    fn bad_distributions_are_named_by_key() {
        let err = |t: &str| {
            table(t)
                .resolved("particles.radius")
                .unwrap_err()
                .to_string()
        };
        let e = err("distribution = \"uniform\"\nmin = 0.003\nmax = 0.002");
        assert!(
            e.contains("particles.radius.min") && e.contains("not below max"),
            "{e}"
        );
        let e = err("distribution = \"discrete\"\nvalues = [0.001, 0.002]\nweights = [0.5, 0.4]");
        assert!(
            e.contains("particles.radius.weights") && e.contains("sum to 0.9"),
            "{e}"
        );
        let e = err("distribution = \"discrete\"\nvalues = [0.001, 0.002]\nweights = [1.0]");
        assert!(e.contains("particles.radius.weights"), "{e}");
        let e = err("distribution = \"normal\"\nmean = 0.001\nstd = 0.001");
        assert!(e.contains("particles.radius.min"), "{e}");
        let e = err("distribution = \"lognormal\"\nmedian = 0.002");
        assert!(e.contains("particles.radius.sigma"), "{e}");
        let e = err("distribution = \"uniform\"\nmin = 0.001\nmax = 0.002\nmean = 0.0015");
        assert!(
            e.contains("particles.radius.mean") && e.contains("leave it out"),
            "{e}"
        );
    }
}
