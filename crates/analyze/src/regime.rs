//! Regime of a run (PHYSICS.md 7) from measured features of its steady periods:
//!
//! - `collect-and-collide`: the centre of mass swings across the gap (swing ~ 1), locked to the
//!   drive (the harmonic fit explains most of its motion), and the wall impulse arrives at fixed
//!   drive phases (two impacts a period);
//! - `clumped`: the granulate barely touches the walls (few wall samples with contacts) and
//!   eta is near zero;
//! - `gaseous`: neither: the centre of mass stays near the box centre or moves irregularly,
//!   and the wall impulse comes in many small impacts.
//!
//! A log without one whole period is `undetermined` (confidence 0). Each criterion is a logistic of its margin over a threshold; a regime's score is its
//! weakest criterion (gaseous: one minus the stronger of the other two), and the confidence is
//! the winner's score.

use serde::Serialize;

/// Thresholds and widths of the criteria (value at which a criterion is half met, and the
/// margin that moves it from 27% to 73%).
pub const SWING_MIN: (f64, f64) = (0.5, 0.1);
pub const LOCK_MIN: (f64, f64) = (0.6, 0.1);
pub const IMPULSE_LOCK_MIN: (f64, f64) = (0.5, 0.1);
pub const CLUMP_ETA_MAX: (f64, f64) = (0.05, 0.01);
pub const CLUMP_CONTACT_MAX: (f64, f64) = (0.3, 0.05);

/// What the classification is made from (means over the steady periods).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Features {
    /// Range of the centre of mass relative to the box, over the gap a packed layer (solid
    /// fraction 0.60) would leave.
    pub com_swing: f64,
    /// R^2 of the harmonic fit of the centre of mass over all steady frames.
    pub phase_lock: f64,
    /// Phase of the fundamental against the box displacement, degrees.
    pub com_phase_deg: Option<f64>,
    /// Fraction of the drive-axis impulse in the two largest impacts of a period.
    pub impulse_top2: f64,
    /// Phase lock of the wall impulse (0: spread over the period, 1: at fixed drive phases),
    /// see [`crate::analysis::impulse_phase_lock`].
    pub impulse_phase_lock: f64,
    pub impacts_per_period: f64,
    /// Fraction of wall samples with a particle-wall contact.
    pub wall_contact_fraction: f64,
    pub eta_mean: f64,
    /// std / mean of eta.
    pub eta_cv: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Classification {
    pub regime: String,
    pub confidence: f64,
    pub scores: Scores,
    /// The criteria, each with its value, threshold and how well it is met.
    pub criteria: Vec<Criterion>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scores {
    pub collect_and_collide: f64,
    pub gaseous: f64,
    pub clumped: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Criterion {
    pub regime: &'static str,
    pub feature: &'static str,
    /// ">" or "<".
    pub test: &'static str,
    pub value: f64,
    pub threshold: f64,
    /// 0..1: how well the value meets the test.
    pub met: f64,
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

fn above(regime: &'static str, feature: &'static str, value: f64, (t, w): (f64, f64)) -> Criterion {
    let met = if value.is_finite() {
        logistic((value - t) / w)
    } else {
        0.0
    };
    Criterion {
        regime,
        feature,
        test: ">",
        value,
        threshold: t,
        met,
    }
}

fn below(regime: &'static str, feature: &'static str, value: f64, (t, w): (f64, f64)) -> Criterion {
    let met = if value.is_finite() {
        logistic((t - value) / w)
    } else {
        0.0
    };
    Criterion {
        regime,
        feature,
        test: "<",
        value,
        threshold: t,
        met,
    }
}

/// The regime of a log without one whole period.
pub const UNDETERMINED: &str = "undetermined";

pub fn classify(f: &Features) -> Classification {
    const CC: &str = "collect-and-collide";
    const CL: &str = "clumped";
    let criteria = vec![
        above(CC, "com_swing", f.com_swing, SWING_MIN),
        above(CC, "phase_lock", f.phase_lock, LOCK_MIN),
        above(
            CC,
            "impulse_phase_lock",
            f.impulse_phase_lock,
            IMPULSE_LOCK_MIN,
        ),
        below(CL, "eta_mean", f.eta_mean, CLUMP_ETA_MAX),
        below(
            CL,
            "wall_contact_fraction",
            f.wall_contact_fraction,
            CLUMP_CONTACT_MAX,
        ),
    ];
    if !f.eta_mean.is_finite() {
        // no whole period: nothing to classify
        let scores = Scores {
            collect_and_collide: 0.0,
            gaseous: 0.0,
            clumped: 0.0,
        };
        return Classification {
            regime: UNDETERMINED.to_string(),
            confidence: 0.0,
            scores,
            criteria,
        };
    }
    let score = |r: &str| {
        criteria
            .iter()
            .filter(|c| c.regime == r)
            .map(|c| c.met)
            .fold(1.0, f64::min)
    };
    let cc = score(CC);
    let cl = score(CL);
    let gas = 1.0 - cc.max(cl);
    let scores = Scores {
        collect_and_collide: cc,
        gaseous: gas,
        clumped: cl,
    };
    let (regime, confidence) = [(CC, cc), ("gaseous", gas), (CL, cl)].into_iter().fold(
        ("gaseous", f64::NEG_INFINITY),
        |best, r| if r.1 > best.1 { r } else { best },
    );
    Classification {
        regime: regime.to_string(),
        confidence,
        scores,
        criteria,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn features() -> Features {
        Features {
            com_swing: 0.95,
            phase_lock: 0.97,
            com_phase_deg: Some(170.0),
            impulse_top2: 0.9,
            impulse_phase_lock: 0.8,
            impacts_per_period: 2.0,
            wall_contact_fraction: 0.6,
            eta_mean: 0.5,
            eta_cv: 0.02,
        }
    }

    #[test]
    fn clear_cases_get_their_regime_with_high_confidence() {
        let c = classify(&features());
        assert_eq!(c.regime, "collect-and-collide");
        assert!(c.confidence > 0.95, "{c:?}");
        let gas = Features {
            com_swing: 0.1,
            phase_lock: 0.3,
            impulse_top2: 0.1,
            impulse_phase_lock: 0.2,
            eta_mean: 0.08,
            eta_cv: 0.3,
            ..features()
        };
        let c = classify(&gas);
        assert_eq!(c.regime, "gaseous");
        assert!(c.confidence > 0.9, "{c:?}");
        let clump = Features {
            eta_mean: 0.001,
            wall_contact_fraction: 0.02,
            ..gas
        };
        assert_eq!(classify(&clump).regime, "clumped");
    }

    #[test]
    fn a_borderline_case_has_low_confidence() {
        let edge = Features {
            com_swing: 0.5,
            ..features()
        };
        let c = classify(&edge);
        assert!(c.confidence < 0.6, "{c:?}");
        let nan = Features {
            phase_lock: f64::NAN,
            ..features()
        };
        assert_ne!(classify(&nan).regime, "collect-and-collide");
    }
}
