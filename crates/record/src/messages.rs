//! The messages of a gdamp log: prost structs generated from `proto/gdamp.proto`, their topics,
//! and helpers to view packed vectors.
//!
//! Vectors are packed row-major (`[x0, y0, z0, x1, ...]`); [`rows`] views them as `&[[T; 3]]`.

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
/// The metadata record a finished run writes last: what it cost (steps, wall time).
pub const COST_METADATA_NAME: &str = "gdamp.cost";
/// The metadata record a finished run whose grains differ writes before its cost: the energy
/// dissipated by contact type ("a-b", "a-wall", J) and their whole ("total": the energy
/// books' dissipated sum at the run's end).
pub const CONTACTS_METADATA_NAME: &str = "gdamp.contacts";

/// A message type of the gdamp schema, with the topic it is written on.
pub trait GdampMessage: prost::Message + Default + Sized {
    /// Fully qualified protobuf name, e.g. `gdamp.WallSample`.
    const SCHEMA_NAME: &'static str;
    /// The topic of this message type.
    const TOPIC: &'static str;
    /// Simulation time of the message, s (its log time is this in ns).
    fn time(&self) -> f64;
}

// The message structs, generated at build time from `proto/gdamp.proto` (see `build.rs`): the
// schema has that one source; its comments are the structs' docs.
include!(concat!(env!("OUT_DIR"), "/gdamp.rs"));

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
