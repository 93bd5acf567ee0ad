//! The complete f64 state of a run: enough to resume bit-identically.

use serde::{Deserialize, Serialize};

use crate::contact::History;
use crate::energy::Accumulators;
use crate::Vec3;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub step: u64,
    pub time: f64,
    pub dt: f64,
    pub positions: Vec<[f64; 3]>,
    pub velocities: Vec<[f64; 3]>,
    pub angular_velocities: Vec<[f64; 3]>,
    /// What the leapfrog loop carries: velocities half a step before `time` (resume uses these).
    pub half_step_velocities: Vec<[f64; 3]>,
    pub half_step_angular_velocities: Vec<[f64; 3]>,
    pub forces: Vec<[f64; 3]>,
    pub torques: Vec<[f64; 3]>,
    /// Neighbour-list reference positions and pairs, so the next rebuild happens when it would have.
    pub reference: Vec<[f64; 3]>,
    pub pairs: Vec<[u32; 2]>,
    /// Tangential history per pair: spring xyz, stored energy, excess over the Coulomb cap.
    pub pair_history: Vec<[f64; 5]>,
    /// Live particle-wall contacts as (particle, wall id), sorted, and the tangential history
    /// of each (empty without friction).
    pub wall_contact_ids: Vec<[u32; 2]>,
    pub wall_history: Vec<[f64; 5]>,
    pub accumulators: Accumulators,
    pub list_builds: u64,
    /// Bound on displacement since the last list build (decides the next rebuild).
    pub displacement_bound: f64,
    /// Box centre at the last list build.
    pub box_reference: [f64; 3],
    /// Wall-side results of the snapshot's step (force per wall id, contact counts, largest
    /// overlap since the last energy sample).
    pub wall_force: Vec<[f64; 3]>,
    /// Each wall's cumulative work and impulse since t = 0.
    pub wall_work: Vec<f64>,
    pub wall_impulse: Vec<[f64; 3]>,
    pub contacts: u32,
    pub wall_contacts: u32,
    pub max_overlap: f64,
    /// Where grains differ: the dissipated energy by contact type since t = 0 and its pending
    /// half step (empty otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dissipated_by_contact: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pending_by_contact: Vec<f64>,
    /// The container's state when a spring or a structure carries it (None for the prescribed
    /// drive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub container: Option<crate::drive::StructureState>,
}

pub(crate) fn pack(v: &[Vec3]) -> Vec<[f64; 3]> {
    v.iter().map(|x| [x[0], x[1], x[2]]).collect()
}

pub(crate) fn unpack(v: &[[f64; 3]]) -> Vec<Vec3> {
    v.iter().map(|x| Vec3::new(x[0], x[1], x[2])).collect()
}

pub(crate) fn pack_history(h: &[History]) -> Vec<[f64; 5]> {
    h.iter()
        .map(|h| [h.spring[0], h.spring[1], h.spring[2], h.energy, h.excess])
        .collect()
}

pub(crate) fn unpack_history(h: &[[f64; 5]]) -> Vec<History> {
    h.iter()
        .map(|x| History {
            spring: Vec3::new(x[0], x[1], x[2]),
            energy: x[3],
            excess: x[4],
        })
        .collect()
}
