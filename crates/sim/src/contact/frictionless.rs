//! No tangential force: with friction 0 the engine skips rotation and contact histories.

use super::{History, TangentialLaw, TangentialOutcome};
use crate::material::PairConstants;
use crate::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct Frictionless;

impl TangentialLaw for Frictionless {
    const ENABLED: bool = false;

    fn new(_: &PairConstants) -> Self {
        Frictionless
    }

    #[inline(always)]
    fn force(
        &self,
        _: f64,
        _: f64,
        _: &Vec3,
        _: &Vec3,
        _: f64,
        _: &mut History,
    ) -> TangentialOutcome {
        TangentialOutcome::default()
    }
}
