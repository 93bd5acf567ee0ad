//! A host structure of several modes carrying the container (`drive.kind = "structure"`,
//! docs/physics.md 10): its scene keys, their checks, and the constants and analytic response
//! derived from them. A spring is the one-mode structure with the container at its antinode.
//!
//! Mode k: m_k q_k'' + c_k q_k' + k_k q_k = phi_k (F_ext + F_grains) - Gamma_k m_k x_b'', in
//! coordinates relative to the ground; the container sits at x = x_b + sum_k phi_k q_k. The
//! modes are not mass-normalised: `mounting` is each mode shape's value at the mounting point,
//! in the scaling that `masses` are the modal masses of.

use serde::{Deserialize, Serialize};

use crate::error::SceneError;

/// `[structure]`: one entry per mode in each list.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Structure {
    /// Modal masses, kg (the container's own mass included where it rides the mode).
    pub masses: Vec<f64>,
    /// Natural frequencies, Hz; the first is the one the run counts its periods at.
    pub frequencies: Vec<f64>,
    /// Viscous damping of each mode as a fraction of critical (absent: none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub damping_ratios: Vec<f64>,
    /// Each mode's displacement at the mounting point per unit of its modal coordinate.
    pub mounting: Vec<f64>,
    /// Base excitation: each mode's participation factor Gamma_k = phi_k^T M r / m_k (a single
    /// spring on shaken ground: 1).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub participation: Vec<f64>,
    /// The ground's displacement amplitude, m, at `drive.forcing_frequency` (absent: fixed ground).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_amplitude: Option<f64>,
}

/// One mode's constants, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Modal mass, kg.
    pub mass: f64,
    /// Modal stiffness m w^2, N/m.
    pub stiffness: f64,
    /// Modal viscous coefficient 2 zeta m w, N s/m.
    pub damping: f64,
    /// Displacement at the mounting point per unit modal coordinate.
    pub mounting: f64,
    /// Participation in base excitation.
    pub participation: f64,
}

impl Mode {
    pub fn omega(&self) -> f64 {
        (self.stiffness / self.mass).sqrt()
    }

    pub fn damping_ratio(&self) -> f64 {
        self.damping / (2.0 * self.mass * self.omega())
    }

    /// The mode's receptance q / Q at angular frequency w for a generalised force Q e^{iwt}:
    /// (amplitude per N, lag behind the force in radians, atan2(c w, k - m w^2)).
    pub fn receptance(&self, w: f64) -> (f64, f64) {
        let (re, im) = (self.stiffness - self.mass * w * w, self.damping * w);
        (1.0 / re.hypot(im), im.atan2(re))
    }
}

/// The structure's constants, resolved from `[drive]` and `[structure]` (or from a spring).
#[derive(Clone, Debug, PartialEq)]
pub struct StructureDrive {
    pub modes: Vec<Mode>,
    /// Forcing amplitude at the mounting point (N) and its angular frequency (rad/s).
    pub force: f64,
    pub forcing_omega: f64,
    /// Ground displacement amplitude, m, at `forcing_omega` (0: fixed ground).
    pub base_amplitude: f64,
}

/// The empty structure's steady response at w (docs/physics.md 10): per mode, and the container's.
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    /// Each mode's amplitude, m (of its modal coordinate) and lag behind the force, degrees.
    pub modes: Vec<(f64, f64)>,
    /// The container's absolute amplitude, m, and lag behind the excitation, degrees.
    pub container: (f64, f64),
}

impl StructureDrive {
    /// The first harmonic of each mode's generalised force per unit of the grains' force
    /// harmonic `grains` (complex, N, as e^{iwt} amplitude with sin's phase convention):
    /// phi_k (F + F_g) + Gamma_k m_k A_b w^2.
    pub fn modal_forces(&self, w: f64, grains: (f64, f64)) -> Vec<(f64, f64)> {
        let base = self.base_amplitude * w * w;
        self.modes
            .iter()
            .map(|m| {
                (
                    m.mounting * (self.force + grains.0) + m.participation * m.mass * base,
                    m.mounting * grains.1,
                )
            })
            .collect()
    }

    /// The steady response at w with the grains' force harmonic `grains` on the container
    /// (zero: the empty structure's analytic FRF), each mode's and the container's, as phasors
    /// relative to sin(w t) of the excitation.
    pub fn response_with(&self, w: f64, grains: (f64, f64)) -> Response {
        let mut container = (self.base_amplitude, 0.0);
        let modes = self
            .modes
            .iter()
            .zip(self.modal_forces(w, grains))
            .map(|(m, q)| {
                let (gain, lag) = m.receptance(w);
                // q = Q H, H = gain e^{-i lag}
                let (c, s) = (lag.cos(), -lag.sin());
                let z = (gain * (q.0 * c - q.1 * s), gain * (q.0 * s + q.1 * c));
                container.0 += m.mounting * z.0;
                container.1 += m.mounting * z.1;
                polar(z)
            })
            .collect();
        Response {
            modes,
            container: polar(container),
        }
    }

    /// The empty structure's analytic response at w.
    pub fn empty_response(&self, w: f64) -> Response {
        self.response_with(w, (0.0, 0.0))
    }
}

/// A phasor as (amplitude, lag in degrees within [0, 360)).
fn polar(z: (f64, f64)) -> (f64, f64) {
    let lag = (-z.1.atan2(z.0)).to_degrees().rem_euclid(360.0);
    (z.0.hypot(z.1), lag)
}

impl Structure {
    pub fn count(&self) -> usize {
        self.frequencies.len()
    }

    /// Every list one entry per mode, every value in range, each fault named by its key.
    pub fn validate(&self, forced: bool) -> Result<(), SceneError> {
        let bad = |key: &str, why: String| {
            Err(SceneError::Invalid {
                key: key.to_string(),
                why,
            })
        };
        let n = self.frequencies.len();
        if n == 0 {
            return bad(
                "structure.frequencies",
                "a structure needs at least one mode: give its natural frequencies in Hz, e.g. [5.0, 12.0]".into(),
            );
        }
        let lists = [
            ("structure.masses", &self.masses, true),
            ("structure.mounting", &self.mounting, true),
            ("structure.damping_ratios", &self.damping_ratios, false),
            ("structure.participation", &self.participation, false),
        ];
        for (key, list, required) in lists {
            if (required || !list.is_empty()) && list.len() != n {
                return bad(
                    key,
                    format!(
                        "has {} entries but structure.frequencies has {n} modes: give one per mode",
                        list.len()
                    ),
                );
            }
        }
        for (i, &f) in self.frequencies.iter().enumerate() {
            if !(f.is_finite() && f > 0.0) {
                return bad(
                    "structure.frequencies",
                    format!(
                        "mode {} has {f}: a natural frequency must be a positive number of Hz",
                        i + 1
                    ),
                );
            }
        }
        for (i, &m) in self.masses.iter().enumerate() {
            if !(m.is_finite() && m > 0.0) {
                return bad(
                    "structure.masses",
                    format!(
                        "mode {} has {m}: a modal mass must be a positive number of kg",
                        i + 1
                    ),
                );
            }
        }
        for (i, &z) in self.damping_ratios.iter().enumerate() {
            if !(z.is_finite() && z >= 0.0) {
                return bad(
                    "structure.damping_ratios",
                    format!(
                        "mode {} has {z}: a damping ratio is a fraction of critical >= 0",
                        i + 1
                    ),
                );
            }
        }
        for (key, list) in [
            ("structure.mounting", &self.mounting),
            ("structure.participation", &self.participation),
        ] {
            if let Some((i, v)) = list.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return bad(key, format!("mode {} has {v}: give a finite number", i + 1));
            }
        }
        if self.mounting.iter().all(|&p| p == 0.0) {
            return bad(
                "structure.mounting",
                "the container sits at a node of every mode, so nothing would carry it: give at least one mode a non-zero displacement there".into(),
            );
        }
        if let Some(a) = self.base_amplitude {
            if !(a.is_finite() && a > 0.0) {
                return bad(
                    "structure.base_amplitude",
                    format!("{a} must be a positive ground amplitude in m (leave it out for a fixed ground)"),
                );
            }
            if self.participation.is_empty() {
                return bad(
                    "structure.participation",
                    "base excitation needs each mode's participation factor (1 for a single spring on shaken ground)".into(),
                );
            }
            if !forced {
                return bad(
                    "drive.forcing_frequency",
                    "structure.base_amplitude needs the frequency the ground moves at, in Hz"
                        .into(),
                );
            }
        } else if !self.participation.is_empty() {
            return bad(
                "structure.participation",
                "is for base excitation: give structure.base_amplitude too, or leave it out".into(),
            );
        }
        Ok(())
    }

    /// The modes' constants.
    pub fn modes(&self) -> Vec<Mode> {
        (0..self.count())
            .map(|i| {
                let (m, w) = (
                    self.masses[i],
                    2.0 * std::f64::consts::PI * self.frequencies[i],
                );
                Mode {
                    mass: m,
                    stiffness: m * w * w,
                    damping: 2.0 * self.damping_ratios.get(i).copied().unwrap_or(0.0) * m * w,
                    mounting: self.mounting[i],
                    participation: self.participation.get(i).copied().unwrap_or(0.0),
                }
            })
            .collect()
    }
}
