//! Whether a force stage's grains are alike (the kernel's constants hold for every contact) or
//! each its own (`PerGrain`), chosen once per evaluation at compile time, so the alike path
//! carries no per-contact test for grains that differ.

use super::grains::PerGrain;

/// The grains a force stage sees: `Alike` or `&PerGrain`.
pub(crate) trait Sizes<'g>: Copy + Sync {
    /// None where every grain is alike; inlined to a constant either way.
    fn grains(self) -> Option<&'g PerGrain>;
}

/// Every grain the scene's one radius, mass and material.
#[derive(Clone, Copy)]
pub(crate) struct Alike;

impl Sizes<'static> for Alike {
    #[inline(always)]
    fn grains(self) -> Option<&'static PerGrain> {
        None
    }
}

impl<'g> Sizes<'g> for &'g PerGrain {
    #[inline(always)]
    fn grains(self) -> Option<&'g PerGrain> {
        Some(self)
    }
}
