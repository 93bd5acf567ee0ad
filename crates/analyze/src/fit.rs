//! Least-squares fits (faer's QR): harmonics u(t) = c0 + sum_n C_n sin(n w t + phi_n), the
//! phase measured against the drive x(t) = A sin(w t); and weighted straight lines.

use faer::prelude::*;
use serde::Serialize;

/// One harmonic of a fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Harmonic {
    /// 1 = the drive frequency.
    pub order: usize,
    /// C_n, same unit as the data.
    pub amplitude: f64,
    /// phi_n in degrees, (-180, 180]: 0 = in phase with the box displacement, 180 = opposite.
    pub phase_deg: f64,
}

/// A fit of data sampled at times t.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HarmonicFit {
    pub mean: f64,
    pub harmonics: Vec<Harmonic>,
    /// Fraction of the variance the fit explains (1 - SS_res / SS_tot; 1 for constant data).
    pub r2: f64,
    /// Root-mean-square residual.
    pub rms_residual: f64,
    pub samples: usize,
}

/// Fits `orders` harmonics of angular frequency `omega` to (t, u); None with fewer samples than
/// 2 * orders + 2 or non-finite data.
pub fn fit_harmonics(t: &[f64], u: &[f64], omega: f64, orders: usize) -> Option<HarmonicFit> {
    let n = t.len().min(u.len());
    let p = 1 + 2 * orders;
    if n < p + 1 || u.iter().chain(t).any(|v| !v.is_finite()) {
        return None;
    }
    let a = Mat::<f64>::from_fn(n, p, |i, j| {
        if j == 0 {
            1.0
        } else {
            let k = j.div_ceil(2);
            let x = k as f64 * omega * t[i];
            if j % 2 == 1 {
                x.cos()
            } else {
                x.sin()
            }
        }
    });
    let b = Mat::<f64>::from_fn(n, 1, |i, _| u[i]);
    let x = a.qr().solve_lstsq(&b);
    let coef: Vec<f64> = (0..p).map(|j| x[(j, 0)]).collect();
    if coef.iter().any(|c| !c.is_finite()) {
        return None;
    }
    let mean_u = u[..n].iter().sum::<f64>() / n as f64;
    let (mut ss_res, mut ss_tot) = (0.0, 0.0);
    for i in 0..n {
        let fitted: f64 = (0..p).map(|j| a[(i, j)] * coef[j]).sum();
        ss_res += (u[i] - fitted).powi(2);
        ss_tot += (u[i] - mean_u).powi(2);
    }
    let harmonics = (1..=orders)
        .map(|k| {
            let (ca, sb) = (coef[2 * k - 1], coef[2 * k]);
            Harmonic {
                order: k,
                amplitude: ca.hypot(sb),
                phase_deg: wrap_deg(ca.atan2(sb).to_degrees()),
            }
        })
        .collect();
    Some(HarmonicFit {
        mean: coef[0],
        harmonics,
        r2: if ss_tot > 0.0 {
            (1.0 - ss_res / ss_tot).max(0.0)
        } else {
            1.0
        },
        rms_residual: (ss_res / n as f64).sqrt(),
        samples: n,
    })
}

/// y = intercept + slope x, with standard errors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LineFit {
    pub intercept: f64,
    pub slope: f64,
    pub intercept_se: f64,
    pub slope_se: f64,
}

/// Weighted least squares of y on x, each point weighted by 1 / sigma^2. The standard errors
/// come from the sigmas, scaled up by the reduced chi-square when the points scatter more than
/// their sigmas say. None with fewer than two distinct x, a sigma <= 0, or non-finite data.
pub fn fit_line(x: &[f64], y: &[f64], sigma: &[f64]) -> Option<LineFit> {
    let n = x.len().min(y.len()).min(sigma.len());
    let finite = x.iter().chain(y).chain(sigma).all(|v| v.is_finite());
    if n < 2 || !finite || sigma[..n].iter().any(|s| *s <= 0.0) {
        return None;
    }
    let a = Mat::<f64>::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { x[i] } / sigma[i]);
    let b = Mat::<f64>::from_fn(n, 1, |i, _| y[i] / sigma[i]);
    let c = a.qr().solve_lstsq(&b);
    let (intercept, slope) = (c[(0, 0)], c[(1, 0)]);
    // (A^T A)^-1 of the weighted design is the covariance for correct sigmas
    let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let w = sigma[i].powi(-2);
        (s0, s1, s2) = (s0 + w, s1 + w * x[i], s2 + w * x[i] * x[i]);
    }
    let det = s0 * s2 - s1 * s1;
    // a NaN determinant fails too
    if det.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        || !intercept.is_finite()
        || !slope.is_finite()
    {
        return None;
    }
    let chi2: f64 = (0..n)
        .map(|i| ((y[i] - intercept - slope * x[i]) / sigma[i]).powi(2))
        .sum();
    let scale = if n > 2 {
        (chi2 / (n - 2) as f64).max(1.0)
    } else {
        1.0
    };
    Some(LineFit {
        intercept,
        slope,
        intercept_se: (scale * s2 / det).sqrt(),
        slope_se: (scale * s0 / det).sqrt(),
    })
}

/// An angle in degrees into (-180, 180].
pub fn wrap_deg(d: f64) -> f64 {
    let w = d.rem_euclid(360.0);
    if w > 180.0 {
        w - 360.0
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_known_harmonics() {
        let w = 2.0 * std::f64::consts::PI * 5.0;
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.002).collect();
        // 3 mm fundamental opposite to the drive, 1 mm second harmonic at +30 deg, 0.5 mm offset
        let u: Vec<f64> = t
            .iter()
            .map(|&t| {
                0.0005
                    + 0.003 * (w * t + std::f64::consts::PI).sin()
                    + 0.001 * (2.0 * w * t + 30f64.to_radians()).sin()
            })
            .collect();
        let f = fit_harmonics(&t, &u, w, 3).unwrap();
        assert!((f.mean - 0.0005).abs() < 1e-12);
        assert!((f.harmonics[0].amplitude - 0.003).abs() < 1e-12);
        assert!(
            (f.harmonics[0].phase_deg.abs() - 180.0).abs() < 1e-6,
            "{:?}",
            f.harmonics[0]
        );
        assert!((f.harmonics[1].amplitude - 0.001).abs() < 1e-12);
        assert!((f.harmonics[1].phase_deg - 30.0).abs() < 1e-6);
        assert!(f.harmonics[2].amplitude < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn weighted_line_recovers_its_coefficients_and_errors() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|x| 0.9 + 0.1 * x).collect();
        let f = fit_line(&x, &y, &[0.01; 4]).unwrap();
        assert!((f.intercept - 0.9).abs() < 1e-12 && (f.slope - 0.1).abs() < 1e-12);
        // exact data: the errors are the sigmas' (unweighted line, sigma 0.01, x = 0..3)
        assert!((f.intercept_se - 0.01 * (14.0f64 / 20.0).sqrt()).abs() < 1e-12);
        assert!((f.slope_se - 0.01 * (4.0f64 / 20.0).sqrt()).abs() < 1e-12);
        // a point with a huge sigma barely moves the line
        let mut y2 = y.clone();
        y2[3] += 1.0;
        let g = fit_line(&x, &y2, &[0.01, 0.01, 0.01, 1e3]).unwrap();
        assert!((g.intercept - 0.9).abs() < 1e-6, "{g:?}");
        assert!(fit_line(&[1.0, 1.0], &[0.0, 1.0], &[1.0, 1.0]).is_none());
        assert!(fit_line(&x, &y, &[0.0; 4]).is_none());
    }

    #[test]
    fn noise_lowers_r2_and_short_data_gives_none() {
        let w = 1.0;
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
        // a deterministic pseudo-random sequence, uncorrelated with the harmonics
        let mut s = 12345u64;
        let u: Vec<f64> = t
            .iter()
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let f = fit_harmonics(&t, &u, w, 3).unwrap();
        assert!(f.r2 < 0.2, "{}", f.r2);
        assert!(fit_harmonics(&t[..7], &u[..7], w, 3).is_none());
        assert!(fit_harmonics(
            &[0.0, 1.0, 2.0, f64::NAN, 4.0, 5.0, 6.0, 7.0],
            &[0.0; 8],
            w,
            3
        )
        .is_none());
    }
}
