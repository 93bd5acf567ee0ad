//! Where the transient ends: White's MSER rule on the per-period efficiencies. Truncating the
//! first d values, MSER(d) = sum_{i>=d} (x_i - mean_d)^2 / (n - d)^2 is the squared standard
//! error of the remaining mean (up to a constant); the d that minimises it, searched over the
//! first half of the run, ends the transient.

use serde::Serialize;

/// Fewest periods in which a transient can be told from the steady state.
pub const MIN_PERIODS: usize = 4;

/// The steady part of a series and its statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Steady {
    /// First steady period (index into the series).
    pub start: usize,
    pub count: usize,
    pub mean: f64,
    /// Sample standard deviation (n - 1), 0 for one value.
    pub std: f64,
    /// std / sqrt(count).
    pub stderr: f64,
    /// How `start` was chosen.
    pub method: String,
}

/// Mean and sample standard deviation.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let std = if n > 1 {
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    (mean, std)
}

/// The steady part of `x` (None if empty).
pub fn detect(x: &[f64]) -> Option<Steady> {
    let n = x.len();
    if n == 0 {
        return None;
    }
    let (start, method) = if n < MIN_PERIODS {
        (0, format!("none: {n} periods are too few to tell a transient (need {MIN_PERIODS}); all are used"))
    } else {
        let mut best = (f64::INFINITY, 0);
        for d in 0..=n / 2 {
            let tail = &x[d..];
            let m = tail.iter().sum::<f64>() / tail.len() as f64;
            let ss: f64 = tail.iter().map(|v| (v - m).powi(2)).sum();
            let score = ss / (tail.len() as f64).powi(2);
            if score < best.0 {
                best = (score, d);
            }
        }
        (best.1, "MSER (White 1997): the truncation that minimises the standard error of the remaining mean".into())
    };
    let tail = &x[start..];
    let (mean, std) = mean_std(tail);
    Some(Steady {
        start,
        count: tail.len(),
        mean,
        std,
        stderr: std / (tail.len() as f64).sqrt(),
        method,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_end_of_a_transient() {
        // three transient periods rising to a level that wobbles by +-0.01
        let mut x = vec![0.1, 0.3, 0.45];
        x.extend((0..12).map(|i| 0.6 + if i % 2 == 0 { 0.01 } else { -0.01 }));
        let s = detect(&x).unwrap();
        assert_eq!(s.start, 3, "{s:?}");
        assert_eq!(s.count, 12);
        assert!((s.mean - 0.6).abs() < 1e-12);
        assert!((s.std - 0.01 * (12.0f64 / 11.0).sqrt()).abs() < 1e-12);
        assert!((s.stderr - s.std / 12f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_steady_series_keeps_its_start_and_short_ones_are_said_to_be_short() {
        let x: Vec<f64> = (0..10)
            .map(|i| 0.5 + 0.01 * ((i * 7 % 5) as f64 - 2.0))
            .collect();
        assert!(detect(&x).unwrap().start <= 2);
        let s = detect(&[0.2, 0.4]).unwrap();
        assert_eq!(s.start, 0);
        assert!(s.method.contains("too few"));
        assert!(detect(&[]).is_none());
    }
}
