//! Restitution of the viscoelastic Hertz law as a function of the scaled impact speed v* (docs/physics.md 3).
//!
//! Dimensionless collision: x'' = -x^(3/2) - v*^2 sqrt(x) x', x(0) = 0, x'(0) = 1, ends when the
//! force reaches zero.

/// Pade [3/6] approximant of e(v*) (Mueller and Poeschel 2011).
pub fn pade_3_6(v_star: f64) -> f64 {
    const NUM: [f64; 4] = [1.0, 1.07232, 0.574198, 0.141552];
    const DEN: [f64; 7] = [1.0, 1.07232, 1.72765, 1.37842, 1.19449, 0.467273, 0.235585];
    horner(&NUM, v_star) / horner(&DEN, v_star)
}

/// Pade [1/4] approximant (thesis table 2.1), kept to show how much worse it is.
pub fn pade_1_4(v_star: f64) -> f64 {
    const NUM: [f64; 2] = [1.0, 0.501086];
    const DEN: [f64; 5] = [1.0, 0.501086, 1.15345, 0.577977, 0.532178];
    horner(&NUM, v_star) / horner(&DEN, v_star)
}

fn horner(coeffs: &[f64], x: f64) -> f64 {
    coeffs.iter().rev().fold(0.0, |acc, c| acc * x + c)
}

/// v* at which the [3/6] approximant gives restitution `e`. It decreases monotonically on [0, 10].
pub fn v_star_for(e: f64) -> f64 {
    assert!(e > 0.0 && e <= 1.0, "restitution {e} outside (0, 1]");
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 10.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if pade_3_6(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Result of the dimensionless collision integrated to high accuracy.
#[derive(Clone, Copy, Debug)]
pub struct ExactCollision {
    pub restitution: f64,
    /// Contact duration in units of (m*/rho_h)^(2/5) v^(-1/5); 3.21807 for v* = 0.
    pub duration: f64,
}

/// Integrates the dimensionless collision with classical RK4 at a fine step: the reference
/// the engine and the approximants are tested against.
pub fn exact_collision(v_star: f64) -> ExactCollision {
    let c = v_star * v_star;
    let accel = |x: f64, v: f64| {
        let s = x.max(0.0).sqrt();
        -(x.max(0.0) * s) - c * s * v
    };
    let h = 2e-5;
    let (mut x, mut v, mut t) = (0.0_f64, 1.0_f64, 0.0_f64);
    // an overdamped contact creeps to rest without ever letting go: after a hundred contact
    // times it has stuck (restitution 0)
    while t < 100.0 * HERTZ_TIME {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (
            v + 0.5 * h * k1v,
            accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * h * k2v,
            accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v),
        );
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        let nx = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let nv = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        // force f = x^(3/2) + c sqrt(x) v; the contact ends where f crosses zero (or x does)
        let force = |x: f64, v: f64| {
            if x <= 0.0 {
                0.0
            } else {
                x.sqrt() * (x + c * v)
            }
        };
        if t > h && (force(nx, nv) <= 0.0 || nx <= 0.0) {
            // linear interpolation of the crossing for the duration and exit speed
            let f0 = force(x, v);
            let f1 = if nx <= 0.0 { nx } else { force(nx, nv) };
            let frac = if f0 - f1 != 0.0 { f0 / (f0 - f1) } else { 1.0 };
            let v_end = v + frac * (nv - v);
            return ExactCollision {
                restitution: -v_end,
                duration: t + frac * h,
            };
        }
        x = nx;
        v = nv;
        t += h;
    }
    ExactCollision {
        restitution: 0.0,
        duration: t,
    }
}

/// Constant of the Hertz contact time: tau_H = HERTZ_TIME * (m*/rho_h)^(2/5) v^(-1/5).
pub const HERTZ_TIME: f64 = 3.21807;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_integration_matches_physics_table() {
        for (vs, e) in [
            (0.3, 0.902852),
            (0.5, 0.760037),
            (1.0, 0.393931),
            (2.0, 0.09300),
        ] {
            let got = exact_collision(vs).restitution;
            assert!((got - e).abs() < 2e-5, "v*={vs}: {got} vs {e}");
        }
        let elastic = exact_collision(0.0);
        assert!((elastic.restitution - 1.0).abs() < 1e-6);
        assert!(
            (elastic.duration - HERTZ_TIME).abs() < 1e-4,
            "{}",
            elastic.duration
        );
    }

    #[test]
    fn pade_matches_physics_table() {
        for (vs, p14, p36) in [
            (0.3, 0.902887, 0.902852),
            (1.0, 0.398728, 0.394032),
            (2.0, 0.10135, 0.09361),
        ] {
            // the table is rounded to its last digit
            assert!((pade_1_4(vs) - p14).abs() < 5e-6);
            assert!((pade_3_6(vs) - p36).abs() < 5e-6);
        }
    }

    #[test]
    fn inversion_matches_physics_table() {
        for (e, vs) in [
            (0.95, 0.21163),
            (0.9, 0.30469),
            (0.8, 0.44848),
            (0.6, 0.70099),
            (0.5, 0.83549),
        ] {
            assert!(
                (v_star_for(e) - vs).abs() < 2e-4,
                "e={e}: {}",
                v_star_for(e)
            );
        }
    }

    #[test]
    fn viscoelastic_contact_is_shorter_than_hertz() {
        let r03 = exact_collision(0.3).duration / HERTZ_TIME;
        let r10 = exact_collision(1.0).duration / HERTZ_TIME;
        assert!(
            (r03 - 0.983).abs() < 2e-3 && (r10 - 0.855).abs() < 2e-3,
            "{r03} {r10}"
        );
    }
}
