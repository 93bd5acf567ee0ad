//! No tangential force: with friction 0 the engine skips rotation and contact histories.

use super::{History, NormalForce, Slip, TangentialLaw, TangentialOutcome};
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
        _: &NormalForce,
        _: &Vec3,
        _: &Slip,
        _: &mut History,
    ) -> TangentialOutcome {
        TangentialOutcome::default()
    }
}
