//! The steady response of a structure (or a spring) under harmonic excitation, per mode
//! (docs/physics.md 10): the container's fundamental at the forcing frequency fitted from
//! /wall, the grains' force on it from the walls' exact cumulative impulse, and each mode's
//! response from its modal equation driven by the force, the ground and the grains (the modes
//! are linear: a mode's first harmonic is its receptance times its force's). Steadiness is
//! measured: the fit over the last forcing periods against the fits over their two halves.

use faer::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::load::Recording;

/// Forcing periods fitted at the end of the log (at most half of it).
pub const RESPONSE_PERIODS: u32 = 10;
/// Largest relative change of an amplitude between the window's halves for a steady response.
pub const STEADY_CHANGE: f64 = 0.005;

/// One mode's steady response.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModeResponse {
    /// Amplitude of the modal coordinate, m, and its lag behind the excitation, degrees.
    pub amplitude: f64,
    pub phase_lag_deg: f64,
    /// The same for the empty structure (no grains), analytic.
    pub amplitude_empty: f64,
    pub phase_lag_empty_deg: f64,
    /// Relative change of the amplitude between the window's halves.
    pub amplitude_change: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyResponse {
    pub forcing_frequency: f64,
    /// Forcing frequency over the first mode's natural frequency.
    pub frequency_ratio: f64,
    pub force: f64,
    pub base_amplitude: f64,
    /// The container's absolute displacement amplitude (fitted), m, its lag behind the
    /// excitation, degrees, and the empty structure's analytic values.
    pub amplitude: f64,
    pub phase_lag_deg: f64,
    pub amplitude_empty: f64,
    pub phase_lag_empty_deg: f64,
    pub modes: Vec<ModeResponse>,
    /// The grains' force on the container at the forcing frequency: amplitude, N, and the
    /// equivalent viscous coefficient and mass it amounts to against the container's motion,
    /// c_eq = -Im(G/X)/w (N s/m), m_eq = Re(G/X)/w^2 (kg): E_diss per cycle = pi c_eq w X^2.
    pub grains_force: f64,
    pub equivalent_damping: f64,
    pub equivalent_mass: f64,
    /// c_eq as a damping ratio of the first mode, c_eq / (2 m_1 w_1) per unit mounting
    /// (the ratio it adds to the mode), at the container's amplitude.
    pub equivalent_damping_ratio: f64,
    /// c_eq's relative change between the window's halves (its noise, or a drift).
    #[serde(default)]
    pub equivalent_damping_change: f64,
    /// |X_fitted - X_modes| / |X|: the modes rebuilt from the force against the container's
    /// own fit (small: the force harmonic is right).
    pub container_mismatch: f64,
    pub periods_fitted: u32,
    /// Largest change of an amplitude (container or mode) between the window's halves.
    pub amplitude_change: f64,
    pub steady: bool,
}

/// A harmonic with a linear drift, u = a + b t + C sin(w t + phi): the phasor C e^{i phi}.
fn phasor_with_drift(t: &[f64], u: &[f64], w: f64) -> Option<(f64, f64)> {
    let n = t.len().min(u.len());
    if n < 8 || u.iter().chain(t).any(|v| !v.is_finite()) {
        return None;
    }
    let t0 = t[0];
    let a = Mat::<f64>::from_fn(n, 4, |i, j| match j {
        0 => 1.0,
        1 => t[i] - t0,
        2 => (w * t[i]).sin(),
        _ => (w * t[i]).cos(),
    });
    let b = Mat::<f64>::from_fn(n, 1, |i, _| u[i]);
    let x = a.qr().solve_lstsq(&b);
    let (s, c) = (x[(2, 0)], x[(3, 0)]);
    (s.is_finite() && c.is_finite()).then_some((s, c))
}

/// Complex product and quotient of phasors (re, im).
pub(crate) fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

pub(crate) fn div(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

fn modulus(z: (f64, f64)) -> f64 {
    z.0.hypot(z.1)
}

fn lag_deg(z: (f64, f64)) -> f64 {
    (-z.1.atan2(z.0)).to_degrees().rem_euclid(360.0)
}

/// The container's and the grains' force phasors over [from, to].
fn phasors(rec: &Recording, from: f64, to: f64, w: f64) -> Option<((f64, f64), (f64, f64))> {
    let wall = &rec.wall;
    let idx: Vec<usize> = (0..wall.len())
        .filter(|&i| wall.time[i] >= from && wall.time[i] <= to)
        .collect();
    let t: Vec<f64> = idx.iter().map(|&i| wall.time[i]).collect();
    let x: Vec<f64> = idx.iter().map(|&i| wall.position[i]).collect();
    let j: Vec<f64> = idx.iter().map(|&i| wall.impulse[i]).collect();
    let container = phasor_with_drift(&t, &x, w)?;
    // the walls' force on the grains W = dJ/dt: W = i w J; the grains' on the container is -W
    let impulse = phasor_with_drift(&t, &j, w)?;
    let grains = mul((0.0, -w), impulse);
    Some((container, grains))
}

/// The steady response of a forced or base-excited spring or structure log; None otherwise or
/// when the log holds fewer than two forcing periods.
pub fn steady_response(rec: &Recording) -> Option<SteadyResponse> {
    let s = &rec.params.scene;
    let d = s.structure()?;
    if d.forcing_omega <= 0.0 || (d.force == 0.0 && d.base_amplitude == 0.0) {
        return None;
    }
    let w = d.forcing_omega;
    let period = 2.0 * PI / w;
    let wall = &rec.wall;
    let (&t_first, &t_last) = (wall.time.first()?, wall.time.last()?);
    let periods = (((t_last - t_first) / 2.0 / period).floor() as u32).min(RESPONSE_PERIODS);
    if periods < 2 {
        return None;
    }
    let t0 = t_last - periods as f64 * period;
    let mid = t0 + (periods / 2) as f64 * period;
    let (container, grains) = phasors(rec, t0, t_last, w)?;
    let rebuilt = d.response_with(w, grains);
    let halves = [phasors(rec, t0, mid, w), phasors(rec, mid, t_last, w)];
    let change = |of: &dyn Fn((f64, f64), (f64, f64)) -> f64| match halves {
        [Some(a), Some(b)] => {
            let (x, y) = (of(a.0, a.1), of(b.0, b.1));
            if x > 0.0 {
                (y - x) / x
            } else {
                0.0
            }
        }
        _ => f64::NAN,
    };
    let empty = d.empty_response(w);
    let modes: Vec<ModeResponse> = (0..d.modes.len())
        .map(|k| ModeResponse {
            amplitude: rebuilt.modes[k].0,
            phase_lag_deg: rebuilt.modes[k].1,
            amplitude_empty: empty.modes[k].0,
            phase_lag_empty_deg: empty.modes[k].1,
            amplitude_change: change(&|_, g| d.response_with(w, g).modes[k].0),
        })
        .collect();
    let container_change = change(&|x, _| modulus(x));
    let amplitude_change =
        modes
            .iter()
            .map(|m| m.amplitude_change)
            .fold(container_change, |a, b| {
                if b.abs() > a.abs() || b.is_nan() {
                    b
                } else {
                    a
                }
            });
    // the grains' force against the container's absolute motion, which is what they feel
    let ratio = div(grains, container);
    let first = d.modes[0];
    let c_eq = -ratio.1 / w;
    let c_eq_change = change(&|x, g| -div(g, x).1 / w);
    Some(SteadyResponse {
        forcing_frequency: w / (2.0 * PI),
        frequency_ratio: w / first.omega(),
        force: d.force,
        base_amplitude: d.base_amplitude,
        amplitude: modulus(container),
        phase_lag_deg: lag_deg(container),
        amplitude_empty: empty.container.0,
        phase_lag_empty_deg: empty.container.1,
        modes,
        grains_force: modulus(grains),
        equivalent_damping: c_eq,
        equivalent_mass: ratio.0 / (w * w),
        equivalent_damping_ratio: c_eq * first.mounting * first.mounting
            / (2.0 * first.mass * first.omega()),
        equivalent_damping_change: c_eq_change,
        container_mismatch: modulus((
            container.0 - rebuilt.container.0 * rebuilt.container.1.to_radians().cos(),
            container.1 + rebuilt.container.0 * rebuilt.container.1.to_radians().sin(),
        )) / modulus(container).max(f64::MIN_POSITIVE),
        periods_fitted: periods,
        amplitude_change,
        steady: amplitude_change.abs() < STEADY_CHANGE,
    })
}
