//! The structure's response with the damper as an amplitude-dependent viscous damper, by
//! harmonic balance, without simulating the grains (docs/physics.md 10): from a prescribed-drive
//! eta(A) table, c_eq(A) = E_d / (pi w A^2) = 4 eta(A) M w / pi, and at each forcing frequency
//! every root of |X| = |X_0| / |1 + i w c_eq(|X|) D(w)|, X_0 the empty structure's response at
//! the container and D = sum_k phi_k^2 H_k its driving-point receptance (one mode:
//! |X| = F / sqrt((k - m w^2)^2 + (w (c + c_eq))^2)). Several roots are the jump phenomenon.

use serde::Serialize;
use std::f64::consts::PI;

use crate::decay::PrescribedPoint;
use crate::response::{div, mul};
use gdamp_scene::structure::StructureDrive;

/// One root of the balance at one frequency.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Root {
    /// The container's amplitude, m, and its lag behind the excitation, degrees.
    pub amplitude: f64,
    pub phase_lag_deg: f64,
    /// The damper's eta and c_eq (N s/m) there.
    pub eta: f64,
    pub equivalent_damping: f64,
    /// Whether eta came from outside the table (linear to 0 below it, its last value above).
    pub extrapolated: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Balance {
    pub forcing_frequency: f64,
    /// The empty structure's amplitude at the container, m.
    pub amplitude_empty: f64,
    /// Every root, smallest amplitude first (more than one: the jump phenomenon).
    pub roots: Vec<Root>,
}

/// eta at amplitude `a` from the table (sorted by amplitude): linear between points, to 0 at
/// A = 0 below the first, the last value above; and whether it was extrapolated.
pub fn eta_at(points: &[PrescribedPoint], a: f64) -> (f64, bool) {
    let (first, last) = (&points[0], &points[points.len() - 1]);
    if a < first.amplitude {
        return (first.eta * a / first.amplitude, true);
    }
    if a > last.amplitude {
        return (last.eta, true);
    }
    (
        crate::decay::interpolate(points, a).unwrap_or(last.eta),
        false,
    )
}

type C = (f64, f64);

/// The balance at angular frequency w for grains of mass `grains_mass` with table `eta`.
pub fn balance(
    d: &StructureDrive,
    grains_mass: f64,
    points: &[PrescribedPoint],
    w: f64,
) -> Balance {
    let empty = d.empty_response(w).container;
    let x0: C = (
        empty.0 * empty.1.to_radians().cos(),
        -empty.0 * empty.1.to_radians().sin(),
    );
    // driving-point receptance sum phi^2 H
    let dp = d.modes.iter().fold((0.0, 0.0), |acc, m| {
        let (gain, lag) = m.receptance(w);
        let h = (gain * lag.cos(), -gain * lag.sin());
        (
            acc.0 + m.mounting * m.mounting * h.0,
            acc.1 + m.mounting * m.mounting * h.1,
        )
    });
    let c_eq = |a: f64| 4.0 * eta_at(points, a).0 * grains_mass * w / PI;
    let response = |a: f64| div(x0, add1(mul((0.0, w * c_eq(a)), dp)));
    let g = |a: f64| {
        let x = response(a);
        x.0.hypot(x.1) - a
    };
    // scan from a tenth of a micrometre to past the empty amplitude for sign changes
    let (lo, hi) = (1e-7_f64, 1.5 * empty.0.max(1e-7));
    let n = 600;
    let at = |i: usize| lo * (hi / lo).powf(i as f64 / n as f64);
    let mut roots = Vec::new();
    let mut prev = (at(0), g(at(0)));
    for i in 1..=n {
        let a = at(i);
        let ga = g(a);
        if prev.1 == 0.0 || (prev.1 > 0.0) != (ga > 0.0) {
            let (mut l, mut r) = (prev.0, a);
            for _ in 0..80 {
                let m = 0.5 * (l + r);
                if (g(m) > 0.0) == (g(l) > 0.0) {
                    l = m
                } else {
                    r = m
                }
            }
            let amplitude = 0.5 * (l + r);
            let x = response(amplitude);
            let (eta, extrapolated) = eta_at(points, amplitude);
            roots.push(Root {
                amplitude,
                phase_lag_deg: (-x.1.atan2(x.0)).to_degrees().rem_euclid(360.0),
                eta,
                equivalent_damping: c_eq(amplitude),
                extrapolated,
            });
        }
        prev = (a, ga);
    }
    Balance {
        forcing_frequency: w / (2.0 * PI),
        amplitude_empty: empty.0,
        roots,
    }
}

fn add1(z: C) -> C {
    (1.0 + z.0, z.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gdamp_scene::structure::Mode;

    fn point(amplitude: f64, eta: f64) -> PrescribedPoint {
        PrescribedPoint {
            amplitude,
            eta,
            eta_stderr: 0.0,
            regime: String::new(),
        }
    }

    #[test]
    fn a_constant_eta_is_a_viscous_damper_of_c_eq_and_gives_the_textbook_peak() {
        let (m, f, zeta, force, grains) = (13.252, 5.0, 0.02, 10.0, 0.13252);
        let w0 = 2.0 * PI * f;
        let d = StructureDrive {
            modes: vec![Mode {
                mass: m,
                stiffness: m * w0 * w0,
                damping: 2.0 * zeta * m * w0,
                mounting: 1.0,
                participation: 0.0,
            }],
            force,
            forcing_omega: w0,
            base_amplitude: 0.0,
        };
        let table = [point(0.001, 0.5), point(1.0, 0.5)];
        let b = balance(&d, grains, &table, w0);
        assert_eq!(b.roots.len(), 1, "{b:?}");
        let c = 2.0 * zeta * m * w0 + 4.0 * 0.5 * grains * w0 / PI;
        let want = force / (c * w0);
        assert!(
            (b.roots[0].amplitude / want - 1.0).abs() < 1e-9,
            "{b:?} {want}"
        );
        assert!((b.roots[0].phase_lag_deg - 90.0).abs() < 1e-6);
    }
}
