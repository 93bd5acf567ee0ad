//! Regime of a run (docs/physics.md 7) from measured features of its steady periods:
//!
//! - `collect-and-collide`: the centre of mass swings across the gap (swing ~ 1), locked to the
//!   drive (the harmonic fit explains most of its motion), the wall impulse arrives at fixed
//!   drive phases (two impacts a period), and the swing lags the box's displacement by clearly
//!   less than half a period (|phase| < 165 deg; the lump is thrown and travels in the lab);
//! - `clumped`: the granulate sits still while the box moves round it, by one of two routes:
//!   out of the walls' reach (few wall samples with contacts, eta near zero), or swept round
//!   (the box's travel spans most of the gap and the centre of mass relative to the box moves
//!   in anti-phase with it, |phase| > 165 deg: the walls graze a granulate at rest at their
//!   turning points, so eta stays far below a lump's);
//! - `gaseous`: neither: the centre of mass stays near the box centre or moves irregularly,
//!   and the wall impulse comes in many small impacts.
//!
//! A log without one whole period is `undetermined` (confidence 0). Each criterion is a logistic
//! of its margin over a threshold; a regime's score is its weakest criterion (clumped: the better
//! of its two routes; gaseous: one minus the stronger of the other two), and the confidence is
//! the winner's score.
//!
//! Why the phase: in steady state the walls' work per period is pi M w^2 A times the quadrature
//! part of the centre of mass's fundamental (F = M a, and only the fundamental works against
//! the sine drive), so eta = (pi/4) (C/A) |sin phase|, C the fundamental's amplitude relative to
//! the box (within 1% on the fixtures and the seed runs at e = 0.1 and 0.9). A quasi-particle
//! lump travelling the gap has C ~ L_g/2, so |sin phase| ~ 8 eta (A/A_0) / pi^2, about 0.8 to 1
//! (|phase| 55-125 deg; the seed studies measure 58-160 deg); grains at rest in the lab have
//! C = A at 180 deg. The seed scene at e = 0.1 (A = 12.8 mm, dt = tau_H/30) settles into that
//! state: |phase| 174.6 deg, C/A 1.10, eta 0.08, its centre of mass moving 1.8 mm in the lab
//! against the box's 25.6 mm, yet swing 0.72, phase lock 0.98 and impulse lock 0.93, which the
//! first three criteria alone call collect-and-collide (0.90).

use serde::Serialize;

use crate::load::Recording;

/// Phase lock of the wall impulse: |sum dJ_i exp(i phi_i)| / sum |dJ_i| over the sample
/// intervals in `steps`, dJ_i the exact drive-axis impulse of interval i and phi_i the drive phase
/// of its middle. A lump's impacts on the two walls come half a period apart with opposite
/// signs, so they add up: near 1 when the impulse arrives at fixed phases, near 0 when it is
/// spread over the period (a gas).
pub fn impulse_phase_lock(rec: &Recording, from_step: u64, to_step: u64) -> f64 {
    impulse_phase_lock_at(rec, from_step, to_step, rec.params.scene.omega())
}

/// The same at angular frequency `omega` (a spring's cycle has its own).
pub fn impulse_phase_lock_at(rec: &Recording, from_step: u64, to_step: u64, omega: f64) -> f64 {
    let w = &rec.wall;
    let lo = w.step.partition_point(|&s| s < from_step);
    let hi = w.step.partition_point(|&s| s <= to_step);
    let (mut re, mut im, mut total) = (0.0f64, 0.0f64, 0.0f64);
    for i in lo..hi.saturating_sub(1) {
        let d = w.impulse[i + 1] - w.impulse[i];
        let phase = omega * 0.5 * (w.time[i] + w.time[i + 1]);
        re += d * phase.cos();
        im += d * phase.sin();
        total += d.abs();
    }
    if total > 0.0 {
        re.hypot(im) / total
    } else {
        f64::NAN
    }
}

/// Thresholds and widths of the criteria (value at which a criterion is half met, and the
/// margin that moves it from 27% to 73%).
pub const SWING_MIN: (f64, f64) = (0.5, 0.1);
pub const LOCK_MIN: (f64, f64) = (0.6, 0.1);
pub const IMPULSE_LOCK_MIN: (f64, f64) = (0.5, 0.1);
/// |com_phase_deg| below which the centre of mass lags the box like a thrown lump, above which
/// it is in anti-phase like a granulate at rest (see the module notes).
pub const ANTIPHASE: (f64, f64) = (165.0, 3.0);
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
    /// see [`impulse_phase_lock`].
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
    /// For a regime with more than one route (clumped: "out-of-reach" or "swept-round"): the
    /// route the criterion belongs to; the regime scores its best route.
    pub route: Option<&'static str>,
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
        route: None,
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
        route: None,
        feature,
        test: "<",
        value,
        threshold: t,
        met,
    }
}

impl Criterion {
    fn on(self, route: &'static str) -> Criterion {
        Criterion {
            route: Some(route),
            ..self
        }
    }
}

/// The regime of a log without one whole period.
pub const UNDETERMINED: &str = "undetermined";

pub fn classify(f: &Features) -> Classification {
    const CC: &str = "collect-and-collide";
    const CL: &str = "clumped";
    const REACH: &str = "out-of-reach";
    const SWEPT: &str = "swept-round";
    let phase = f.com_phase_deg.map_or(f64::NAN, f64::abs);
    let criteria = vec![
        above(CC, "com_swing", f.com_swing, SWING_MIN),
        above(CC, "phase_lock", f.phase_lock, LOCK_MIN),
        above(
            CC,
            "impulse_phase_lock",
            f.impulse_phase_lock,
            IMPULSE_LOCK_MIN,
        ),
        // a thrown lump lags the box (|phase| 58-160 deg measured); grains at rest in the lab sit at 180
        below(CC, "abs_com_phase_deg", phase, ANTIPHASE),
        below(CL, "eta_mean", f.eta_mean, CLUMP_ETA_MAX).on(REACH),
        below(
            CL,
            "wall_contact_fraction",
            f.wall_contact_fraction,
            CLUMP_CONTACT_MAX,
        )
        .on(REACH),
        // anti-phase over half the gap: the box slides round grains at rest, grazing them as it turns
        above(CL, "abs_com_phase_deg", phase, ANTIPHASE).on(SWEPT),
        above(CL, "com_swing", f.com_swing, SWING_MIN).on(SWEPT),
        above(CL, "phase_lock", f.phase_lock, LOCK_MIN).on(SWEPT),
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
    // a route's score is its weakest criterion, a regime's its best route
    let score = |r: &str| {
        let mut routes: Vec<Option<&str>> = Vec::new();
        for c in criteria.iter().filter(|c| c.regime == r) {
            if !routes.contains(&c.route) {
                routes.push(c.route);
            }
        }
        routes
            .into_iter()
            .map(|route| {
                criteria
                    .iter()
                    .filter(|c| c.regime == r && c.route == route)
                    .map(|c| c.met)
                    .fold(1.0, f64::min)
            })
            .fold(0.0, f64::max)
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
            // a thrown lump lags the box: the seed measures -112 deg (170 would be grains at rest)
            com_phase_deg: Some(-120.0),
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

    /// Features measured by `gdamp analyze --json` on real runs (steady periods).
    fn measured(v: [f64; 9]) -> Features {
        Features {
            com_swing: v[0],
            phase_lock: v[1],
            com_phase_deg: Some(v[2]),
            impulse_top2: v[3],
            impulse_phase_lock: v[4],
            impacts_per_period: v[5],
            wall_contact_fraction: v[6],
            eta_mean: v[7],
            eta_cv: v[8],
        }
    }

    /// The seed scene at e = 0.1, A = 12.8 mm, dt = tau_H/30, 22 periods (the restitution study's
    /// run): the grains sit still in the lab (centre of mass moving 1.8 mm against the box's
    /// 25.6 mm) while the box slides round them; eta 0.08, the quasi-particle model 0.86-1.0.
    const SEED_E01: [f64; 9] = [
        0.7224, 0.9844, -174.6, 0.4778, 0.9328, 83.93, 0.4608, 0.08161, 0.3486,
    ];

    #[test]
    fn the_seed_at_e_0_1_is_a_clump_the_box_sweeps_round() {
        let c = classify(&measured(SEED_E01));
        assert_eq!(c.regime, "clumped", "{c:?}");
        assert!(c.confidence > 0.85, "{c:?}");
        // the swing, phase lock and impulse lock alone (the classifier before the phase test)
        // call it collect-and-collide: it is the anti-phase that tells it apart
        let old_cc = c
            .criteria
            .iter()
            .filter(|k| k.regime == "collect-and-collide" && k.feature != "abs_com_phase_deg")
            .map(|k| k.met)
            .fold(1.0, f64::min);
        assert!(old_cc > 0.85, "{c:?}");
        assert!(c.scores.collect_and_collide < 0.05, "{c:?}");
        let route = c
            .criteria
            .iter()
            .find(|k| k.regime == "clumped" && k.feature == "com_swing")
            .and_then(|k| k.route);
        assert_eq!(route, Some("swept-round"));
    }

    #[test]
    fn measured_runs_keep_their_regimes() {
        for (what, v, regime) in [
            // the same scene at dt = 0.0333 tau_H (0.1% smaller): the lump forms, eta 0.95
            (
                "seed e = 0.1, dt 0.0333 tau_H",
                [
                    0.9419, 0.9993, -125.9, 0.8426, 0.9844, 57.55, 0.5463, 0.9482, 0.0186,
                ],
                "collect-and-collide",
            ),
            (
                "seed e = 0.9",
                [
                    0.7754, 0.9999, -111.8, 0.1936, 0.9047, 209.0, 0.2241, 0.894, 0.00801,
                ],
                "collect-and-collide",
            ),
            // the amplitude study's collect-and-collide run nearest anti-phase
            (
                "seed A = 10.6 mm, mu = 0.4",
                [
                    0.6728, 0.9989, -159.5, 0.3112, 0.8743, 177.0, 0.1289, 0.3445, 0.06486,
                ],
                "collect-and-collide",
            ),
            (
                "seed A = 4 mm, e = 0.9",
                [
                    0.1916, 0.878, -175.8, 0.448, 0.7895, 56.5, 0.0495, 0.08052, 0.1348,
                ],
                "gaseous",
            ),
            (
                "seed A = 4 mm, e = 0.1",
                [
                    0.2131, 0.9924, -179.1, 0.7758, 0.9425, 13.33, 0.06233, 0.01267, 1.699,
                ],
                "clumped",
            ),
            ("seed e = 0.1", SEED_E01, "clumped"),
        ] {
            let c = classify(&measured(v));
            assert_eq!(c.regime, regime, "{what}: {c:?}");
            assert!(c.confidence > 0.8, "{what}: {c:?}");
        }
    }
}
