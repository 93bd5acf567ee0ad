//! The messages of a gdamp log, as prost structs. `proto/gdamp.proto` is their reference text,
//! [`crate::schema`] their descriptor; the tests there check all three agree.
//!
//! Vectors are packed row-major (`[x0, y0, z0, x1, ...]`); [`rows`] views them as `&[[T; 3]]`.

use std::collections::BTreeMap;

/// Topic names, one per kind of message.
pub mod topic {
    pub const WALL: &str = "/wall";
    pub const PARTICLES: &str = "/particles";
    pub const ENERGY: &str = "/energy";
    pub const PERIOD: &str = "/period";
    pub const SNAPSHOT: &str = "/snapshot";
    pub const SCENE: &str = "/foxglove/scene";
    pub const TF: &str = "/tf";
}

/// Name of the MCAP metadata record that describes the run.
pub const METADATA_NAME: &str = "gdamp";

/// A message type of the gdamp schema, with the topic it is written on.
pub trait GdampMessage: prost::Message + Default + Sized {
    /// Fully qualified protobuf name, e.g. `gdamp.WallSample`.
    const SCHEMA_NAME: &'static str;
    /// The topic of this message type.
    const TOPIC: &'static str;
    /// Simulation time of the message, s (its log time is this in ns).
    fn time(&self) -> f64;
}

/// Topic /wall: the container's side of the contact at one step.
#[derive(Clone, PartialEq, prost::Message)]
pub struct WallSample {
    /// s
    #[prost(double, tag = "1")]
    pub time: f64,
    #[prost(uint64, tag = "2")]
    pub step: u64,
    /// Box displacement along the drive axis, m.
    #[prost(double, tag = "3")]
    pub position: f64,
    /// Box velocity along the drive axis, m/s.
    #[prost(double, tag = "4")]
    pub velocity: f64,
    /// Total force of the walls on the granulate, N (3 components).
    #[prost(double, repeated, tag = "5")]
    pub force: Vec<f64>,
    /// Force of each wall, 3 values per wall in wall-id order (the log's `walls` metadata
    /// names them). Logs written before walls had ids hold six: -x, +x, -y, +y, -z, +z.
    #[prost(double, repeated, tag = "6")]
    pub wall_force: Vec<f64>,
    /// Exact cumulative work of the walls on the granulate since t = 0, J.
    #[prost(double, tag = "7")]
    pub work: f64,
    /// Cumulative impulse since t = 0, N s (3 components).
    #[prost(double, repeated, tag = "8")]
    pub impulse: Vec<f64>,
    /// Particle-wall contacts at this step.
    #[prost(uint32, tag = "9")]
    pub contacts: u32,
    /// Each wall's exact cumulative work since t = 0, J, by wall id (empty in logs from before
    /// per-wall books).
    #[prost(double, repeated, tag = "10")]
    pub wall_work: Vec<f64>,
    /// Each wall's cumulative impulse since t = 0, N s, 3 per wall by wall id.
    #[prost(double, repeated, tag = "11")]
    pub wall_impulse: Vec<f64>,
    /// Each wall's contacts at this step, by wall id.
    #[prost(uint32, repeated, tag = "12")]
    pub wall_contacts: Vec<u32>,
}

/// Topic /particles: positions, velocities and spins in single precision, for viewing and
/// centre-of-mass analysis (the exact state is in [`Snapshot`]).
#[derive(Clone, PartialEq, prost::Message)]
pub struct ParticleFrame {
    #[prost(double, tag = "1")]
    pub time: f64,
    #[prost(uint64, tag = "2")]
    pub step: u64,
    #[prost(uint32, tag = "3")]
    pub count: u32,
    /// Common radius, m (see `radii`).
    #[prost(float, tag = "4")]
    pub radius: f32,
    /// World frame, m, 3 x count.
    #[prost(float, repeated, tag = "5")]
    pub positions: Vec<f32>,
    /// m/s, 3 x count.
    #[prost(float, repeated, tag = "6")]
    pub velocities: Vec<f32>,
    /// rad/s, 3 x count.
    #[prost(float, repeated, tag = "7")]
    pub angular_velocities: Vec<f32>,
    /// One radius per particle; empty when all equal `radius`.
    #[prost(float, repeated, tag = "8")]
    pub radii: Vec<f32>,
    /// World position of the box centre at `time`, m (3). [`crate::LogWriter::write_frame`]
    /// fills it from its argument when empty.
    #[prost(double, repeated, tag = "9")]
    pub box_centre: Vec<f64>,
}

/// Topic /energy: the energy content and history of the granulate at one step.
#[derive(Clone, PartialEq, prost::Message)]
pub struct EnergySample {
    #[prost(double, tag = "1")]
    pub time: f64,
    #[prost(uint64, tag = "2")]
    pub step: u64,
    #[prost(double, tag = "3")]
    pub kinetic_translational: f64,
    #[prost(double, tag = "4")]
    pub kinetic_rotational: f64,
    #[prost(double, tag = "5")]
    pub elastic_normal: f64,
    #[prost(double, tag = "6")]
    pub elastic_tangential: f64,
    #[prost(double, tag = "7")]
    pub potential_gravity: f64,
    #[prost(double, tag = "8")]
    pub dissipated_normal: f64,
    #[prost(double, tag = "9")]
    pub dissipated_tangential: f64,
    #[prost(double, tag = "10")]
    pub dissipated_sliding: f64,
    #[prost(double, tag = "11")]
    pub wall_work: f64,
    #[prost(double, tag = "12")]
    pub initial_energy: f64,
    #[prost(uint32, tag = "13")]
    pub contacts: u32,
    #[prost(uint32, tag = "14")]
    pub wall_contacts: u32,
    /// Largest overlap since the previous sample, m.
    #[prost(double, tag = "15")]
    pub max_overlap: f64,
}

impl EnergySample {
    /// Kinetic + elastic + potential energy, J.
    pub fn stored(&self) -> f64 {
        self.kinetic_translational
            + self.kinetic_rotational
            + self.elastic_normal
            + self.elastic_tangential
            + self.potential_gravity
    }

    /// Total dissipated energy, J.
    pub fn dissipated(&self) -> f64 {
        self.dissipated_normal + self.dissipated_tangential + self.dissipated_sliding
    }
}

/// Topic /period: one drive period, written at its end.
#[derive(Clone, PartialEq, prost::Message)]
pub struct PeriodSummary {
    #[prost(uint32, tag = "1")]
    pub index: u32,
    #[prost(double, tag = "2")]
    pub t_start: f64,
    #[prost(double, tag = "3")]
    pub t_end: f64,
    #[prost(uint64, tag = "4")]
    pub step_start: u64,
    #[prost(uint64, tag = "5")]
    pub step_end: u64,
    /// Wall work over the period, J.
    #[prost(double, tag = "6")]
    pub work: f64,
    /// 4 M A^2 w^2, J.
    #[prost(double, tag = "7")]
    pub e_max: f64,
    /// work / e_max.
    #[prost(double, tag = "8")]
    pub efficiency: f64,
}

/// A table of f64 values, `width` per row.
#[derive(Clone, PartialEq, prost::Message)]
pub struct DoubleArray {
    #[prost(uint32, tag = "1")]
    pub width: u32,
    #[prost(double, repeated, tag = "2")]
    pub values: Vec<f64>,
}

/// A table of unsigned integers, `width` per row.
#[derive(Clone, PartialEq, prost::Message)]
pub struct UintArray {
    #[prost(uint32, tag = "1")]
    pub width: u32,
    #[prost(uint64, repeated, tag = "2")]
    pub values: Vec<u64>,
}

/// Topic /snapshot: the complete state as named tables and values, enough to resume
/// bit-identically (f64 values are stored exactly). The engine chooses and documents the names.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Snapshot {
    #[prost(double, tag = "1")]
    pub time: f64,
    #[prost(uint64, tag = "2")]
    pub step: u64,
    #[prost(btree_map = "string, message", tag = "3")]
    pub arrays: BTreeMap<String, DoubleArray>,
    #[prost(btree_map = "string, message", tag = "4")]
    pub uint_arrays: BTreeMap<String, UintArray>,
    #[prost(btree_map = "string, double", tag = "5")]
    pub scalars: BTreeMap<String, f64>,
    #[prost(btree_map = "string, uint64", tag = "6")]
    pub counters: BTreeMap<String, u64>,
    #[prost(bytes = "vec", tag = "7")]
    pub extra: Vec<u8>,
}

impl Snapshot {
    /// An empty snapshot at `time`, `step`.
    pub fn new(time: f64, step: u64) -> Self {
        Snapshot {
            time,
            step,
            ..Default::default()
        }
    }

    /// Stores rows of `N` f64 values under `name` (e.g. xyz vectors with `N = 3`).
    pub fn put_rows<const N: usize>(&mut self, name: &str, rows: &[[f64; N]]) {
        self.arrays.insert(
            name.to_string(),
            DoubleArray {
                width: N as u32,
                values: rows.as_flattened().to_vec(),
            },
        );
    }

    /// The rows stored under `name`, if present with width `N`.
    pub fn rows<const N: usize>(&self, name: &str) -> Option<&[[f64; N]]> {
        let a = self.arrays.get(name)?;
        (a.width as usize == N && a.values.len() % N == 0).then(|| rows(&a.values))
    }

    /// Stores rows of `N` unsigned integers under `name` (e.g. index pairs with `N = 2`).
    pub fn put_uint_rows<const N: usize>(&mut self, name: &str, rows: &[[u64; N]]) {
        self.uint_arrays.insert(
            name.to_string(),
            UintArray {
                width: N as u32,
                values: rows.as_flattened().to_vec(),
            },
        );
    }

    /// The integer rows stored under `name`, if present with width `N`.
    pub fn uint_rows<const N: usize>(&self, name: &str) -> Option<&[[u64; N]]> {
        let a = self.uint_arrays.get(name)?;
        (a.width as usize == N && a.values.len() % N == 0).then(|| rows(&a.values))
    }
}

/// Views packed values as rows of `N` (a trailing partial row is left out).
pub fn rows<T, const N: usize>(packed: &[T]) -> &[[T; N]] {
    packed.as_chunks::<N>().0
}

/// Packs f64 xyz vectors into the f32 layout of [`ParticleFrame`].
pub fn pack_f32(vectors: impl IntoIterator<Item = [f64; 3]>) -> Vec<f32> {
    vectors
        .into_iter()
        .flat_map(|v| v.map(|x| x as f32))
        .collect()
}

impl ParticleFrame {
    /// Positions as xyz rows.
    pub fn positions(&self) -> &[[f32; 3]] {
        rows(&self.positions)
    }
    /// Velocities as xyz rows.
    pub fn velocities(&self) -> &[[f32; 3]] {
        rows(&self.velocities)
    }
    /// Angular velocities as xyz rows.
    pub fn angular_velocities(&self) -> &[[f32; 3]] {
        rows(&self.angular_velocities)
    }
    /// Radius of particle `k`.
    pub fn radius_of(&self, k: usize) -> f32 {
        self.radii.get(k).copied().unwrap_or(self.radius)
    }
}

macro_rules! gdamp_message {
    ($ty:ident, $topic:expr, |$s:ident| $time:expr) => {
        impl GdampMessage for $ty {
            const SCHEMA_NAME: &'static str = concat!("gdamp.", stringify!($ty));
            const TOPIC: &'static str = $topic;
            fn time(&self) -> f64 {
                let $s = self;
                $time
            }
        }
    };
}

gdamp_message!(WallSample, topic::WALL, |s| s.time);
gdamp_message!(ParticleFrame, topic::PARTICLES, |s| s.time);
gdamp_message!(EnergySample, topic::ENERGY, |s| s.time);
gdamp_message!(PeriodSummary, topic::PERIOD, |s| s.t_end);
gdamp_message!(Snapshot, topic::SNAPSHOT, |s| s.time);
