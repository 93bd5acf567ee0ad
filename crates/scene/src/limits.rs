//! The ranges a scene's values must lie in, and the checks that name a value outside them.

use crate::error::SceneError;

/// Grain radii gdamp's dry, non-cohesive contact laws describe, m.
pub const RADIUS_RANGE: (f64, f64) = (1e-5, 1.0);
/// Densities of solids, kg/m^3.
pub const DENSITY_RANGE: (f64, f64) = (10.0, 3e4);
/// Young's moduli of solids, Pa.
pub const YOUNGS_RANGE: (f64, f64) = (1e3, 2e12);
/// A friction coefficient above which no impact slides.
pub const MAX_FRICTION: f64 = 10.0;
/// The container's largest extent in grain radii that positions resolve a contact at.
pub const MAX_SIZE_IN_RADII: f64 = 1e7;
/// Characters a scene's description may have.
pub const MAX_DESCRIPTION: usize = 4000;

pub(crate) fn within(
    key: &str,
    v: f64,
    (lo, hi): (f64, f64),
    unit: &str,
    why: &str,
) -> Result<(), SceneError> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(SceneError::Invalid {
            key: key.into(),
            why: format!("{v:e} {unit} is outside [{lo:e}, {hi:e}] {unit}: {why}"),
        })
    }
}

pub(crate) fn positive(key: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SceneError::Invalid {
            key: key.into(),
            why: format!("{v} must be a positive number"),
        })
    }
}
