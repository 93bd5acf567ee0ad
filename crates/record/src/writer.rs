//! The log writer: protobuf messages into zstd chunks of an MCAP file, flushed often enough that
//! a killed process loses little.
//!
//! Crash safety: chunks are assembled in memory and written whole (the MCAP writer runs with
//! seeking disabled), so the file on disk is always a valid MCAP prefix followed by at most one
//! torn chunk. [`LogWriter::flush`] ends the current chunk and hands it to the OS: a kill after
//! it loses nothing written before it. [`LogReader`](crate::LogReader) reads such a prefix up to
//! its last complete chunk.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use foxglove::schemas::{
    line_primitive, Color, CubePrimitive, FrameTransform, LinePrimitive, Point3, Pose, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, TriangleListPrimitive, Vector3,
};
use foxglove::Encode as _;
use prost::Message as _;

use crate::error::{Error, Result};
use crate::file_thread::{FileThread, McapWriter};
use crate::messages::*;
use crate::schema::{file_descriptor_set_bytes, MESSAGE_ENCODING, SCHEMA_ENCODING};

/// The MCAP header profile of gdamp logs; the reader refuses other profiles.
pub const PROFILE: &str = "gdamp";

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// Uncompressed chunks (fastest to write, about 2x larger).
    None,
    /// zstd at the given level (1 to 19; 0 means zstd's default, 3).
    Zstd(u32),
}

/// How a [`LogWriter`] chunks, compresses and flushes. Build with the methods, like
/// `WriterOptions::new().chunk_size(4 << 20)`.
#[derive(Clone, Debug)]
pub struct WriterOptions {
    chunk_size: u64,
    compression: Compression,
    flush_every: Option<f64>,
    sync_on_flush: bool,
    scene_every: u32,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            chunk_size: Self::DEFAULT_CHUNK_SIZE,
            // level 1: on gdamp logs as small as level 3 (within 1%) at 1.6x its speed
            compression: Compression::Zstd(1),
            flush_every: None,
            sync_on_flush: false,
            scene_every: 1,
        }
    }
}

impl WriterOptions {
    /// Default uncompressed chunk size: 2 MiB, about a fifth of a seed-scene period at default
    /// rates, and large enough for zstd to reach nearly its full ratio.
    pub const DEFAULT_CHUNK_SIZE: u64 = 2 << 20;
    /// Largest chunk size accepted (the reader refuses larger chunks as corrupt).
    pub const MAX_CHUNK_SIZE: u64 = 64 << 20;

    /// The defaults: zstd level 1, 2 MiB chunks, no time-based flush, a scene for every frame.
    pub fn new() -> Self {
        Self::default()
    }

    /// Target uncompressed chunk size in bytes: a chunk is ended once it holds this much, so a
    /// kill loses at most about this much data (plus what came after the last flush).
    pub fn chunk_size(mut self, bytes: u64) -> Self {
        self.chunk_size = bytes;
        self
    }

    /// Chunk compression (default zstd, level 1).
    pub fn compression(mut self, compression: Compression) -> Self {
        self.compression = compression;
        self
    }

    /// Also end the current chunk whenever a message is written more than `seconds` of
    /// simulation time after the last flush (None: only on size and [`LogWriter::flush`]).
    pub fn flush_every(mut self, seconds: Option<f64>) -> Self {
        self.flush_every = seconds;
        self
    }

    /// fsync the file at every flush, so that even a power loss keeps what was flushed
    /// (a killed process keeps it without this).
    pub fn sync_on_flush(mut self, sync: bool) -> Self {
        self.sync_on_flush = sync;
        self
    }

    /// Write the Foxglove scene (`/foxglove/scene`) for every n-th frame only (0: never).
    /// `/particles` and `/tf` are written for every frame.
    pub fn scene_every(mut self, n: u32) -> Self {
        self.scene_every = n;
        self
    }

    fn validate(&self) -> Result<()> {
        if self.chunk_size == 0 || self.chunk_size > Self::MAX_CHUNK_SIZE {
            return Err(Error::InvalidOption(format!(
                "chunk size {} bytes is outside 1..={}",
                self.chunk_size,
                Self::MAX_CHUNK_SIZE
            )));
        }
        if let Compression::Zstd(level) = self.compression {
            if level > 19 {
                return Err(Error::InvalidOption(format!(
                    "zstd level {level} is above 19"
                )));
            }
        }
        if let Some(s) = self.flush_every {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::InvalidOption(format!(
                    "flush interval {s} s must be finite and positive"
                )));
            }
        }
        Ok(())
    }
}

/// What a finished log holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LogStats {
    pub path: PathBuf,
    /// File size, bytes.
    pub bytes: u64,
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
    /// Uncompressed size of the messages written, bytes.
    pub payload_bytes: u64,
    pub chunks: u32,
    /// Simulation time of the first and last message, s.
    pub start_time: Option<f64>,
    pub end_time: Option<f64>,
}

/// Channel slots, in the order they are registered.
#[derive(Clone, Copy)]
enum Slot {
    Wall = 0,
    Particles,
    Energy,
    Period,
    Snapshot,
    Scene,
    Tf,
}
const SLOTS: usize = 7;
const TOPICS: [&str; SLOTS] = [
    topic::WALL,
    topic::PARTICLES,
    topic::ENERGY,
    topic::PERIOD,
    topic::SNAPSHOT,
    topic::SCENE,
    topic::TF,
];

/// Writes a gdamp log. Call [`finish`](Self::finish) at the end: it writes the summary and
/// index that make the log complete. A writer dropped without `finish` ends its last chunk,
/// leaves the log readable as a truncated one and says so on stderr.
///
/// Messages are encoded on the caller's thread; chunking, compression and the file's writes
/// run on a thread of the writer's own (`file_thread`), in order, so they overlap the run. A
/// write that fails there is the error of the next call.
pub struct LogWriter {
    path: PathBuf,
    file: FileThread,
    options: WriterOptions,
    channel_ids: [u16; SLOTS],
    sequence: [u32; SLOTS],
    counts: [u64; SLOTS],
    buf: Vec<u8>,
    scene: SceneCache,
    frames: u64,
    payload_bytes: u64,
    last_flush_time: f64,
    first_time: Option<f64>,
    last_time: Option<f64>,
}

impl LogWriter {
    /// Creates (or truncates) the log at `path` and registers every channel.
    pub fn create(path: impl AsRef<Path>, options: WriterOptions) -> Result<LogWriter> {
        options.validate()?;
        let path = path.as_ref().to_path_buf();
        let io_err = |action, source| Error::Io {
            action,
            path: path.clone(),
            source,
        };
        let file = File::create(&path).map_err(|e| io_err("create", e))?;
        let sync_file = if options.sync_on_flush {
            Some(file.try_clone().map_err(|e| io_err("open", e))?)
        } else {
            None
        };
        let compression = match options.compression {
            Compression::None => None,
            Compression::Zstd(_) => Some(mcap::Compression::Zstd),
        };
        let mut opts = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(format!(
                "gdamp-record/{} mcap-rust/{}",
                env!("CARGO_PKG_VERSION"),
                mcap::VERSION
            ))
            .compression(compression)
            .chunk_size(Some(options.chunk_size))
            // Chunks are built in memory and written whole: no half-written chunk headers.
            .disable_seeking(true)
            .compression_threads(0);
        if let Compression::Zstd(level) = options.compression {
            opts = opts.compression_level(level);
        }
        let write_err = |source| Error::Write {
            path: path.clone(),
            source,
        };
        let mut writer: McapWriter = opts
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(write_err)?;

        let fds = file_descriptor_set_bytes();
        let mut channel_ids = [0u16; SLOTS];
        let gdamp_schemas = [
            WallSample::SCHEMA_NAME,
            ParticleFrame::SCHEMA_NAME,
            EnergySample::SCHEMA_NAME,
            PeriodSummary::SCHEMA_NAME,
            Snapshot::SCHEMA_NAME,
        ];
        let no_metadata = BTreeMap::new();
        for (slot, name) in gdamp_schemas.iter().enumerate() {
            let schema = writer
                .add_schema(name, SCHEMA_ENCODING, fds)
                .map_err(write_err)?;
            channel_ids[slot] = writer
                .add_channel(schema, TOPICS[slot], MESSAGE_ENCODING, &no_metadata)
                .map_err(write_err)?;
        }
        for (slot, schema) in [
            (Slot::Scene, SceneUpdate::get_schema()),
            (Slot::Tf, FrameTransform::get_schema()),
        ] {
            // The foxglove crate always has a schema for its own types.
            let schema =
                schema.ok_or_else(|| Error::InvalidOption("foxglove schema missing".into()))?;
            let id = writer
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .map_err(write_err)?;
            channel_ids[slot as usize] = writer
                .add_channel(
                    id,
                    TOPICS[slot as usize],
                    &SceneUpdate::get_message_encoding(),
                    &no_metadata,
                )
                .map_err(write_err)?;
        }
        let file = FileThread::start(writer, sync_file, path.clone())?;
        Ok(LogWriter {
            path,
            file,
            options,
            channel_ids,
            sequence: [0; SLOTS],
            counts: [0; SLOTS],
            buf: Vec::with_capacity(64 << 10),
            scene: SceneCache::default(),
            frames: 0,
            payload_bytes: 0,
            last_flush_time: 0.0,
            first_time: None,
            last_time: None,
        })
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the run's description as the MCAP metadata record `gdamp` (program version,
    /// scene TOML, seed, dt, model, derived constants: whatever the caller puts in).
    pub fn write_metadata(&mut self, metadata: &BTreeMap<String, String>) -> Result<()> {
        self.write_metadata_named(METADATA_NAME, metadata)
    }

    /// Writes a metadata record of another name (`COST_METADATA_NAME` at a run's end).
    pub fn write_metadata_named(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<()> {
        self.file.metadata(mcap::records::Metadata {
            name: name.to_string(),
            metadata: metadata.clone(),
        })
    }

    /// Writes one encoded message (in `self.buf`) at `time`.
    fn put(&mut self, slot: Slot, time: f64) -> Result<()> {
        let log_time = log_time(TOPICS[slot as usize], time)?;
        let s = slot as usize;
        let header = mcap::records::MessageHeader {
            channel_id: self.channel_ids[s],
            sequence: self.sequence[s],
            log_time,
            publish_time: log_time,
        };
        let data = std::mem::replace(&mut self.buf, self.file.buffer());
        let len = data.len() as u64;
        self.file.message(header, data)?;
        self.sequence[s] = self.sequence[s].wrapping_add(1);
        self.counts[s] += 1;
        self.payload_bytes += len;
        self.first_time = Some(self.first_time.map_or(time, |t| t.min(time)));
        self.last_time = Some(self.last_time.map_or(time, |t| t.max(time)));
        Ok(())
    }

    /// Flushes first if the time-based policy says so.
    fn maybe_flush(&mut self, time: f64) -> Result<()> {
        if let Some(every) = self.options.flush_every {
            if time - self.last_flush_time >= every {
                self.flush()?;
                self.last_flush_time = time;
            }
        }
        Ok(())
    }

    fn encode<M: prost::Message>(&mut self, msg: &M) {
        self.buf.clear();
        msg.encode_raw(&mut self.buf);
    }

    fn write_typed<M: GdampMessage>(&mut self, slot: Slot, msg: &M) -> Result<()> {
        let time = msg.time();
        log_time(M::TOPIC, time)?;
        self.maybe_flush(time)?;
        self.encode(msg);
        self.put(slot, time)
    }

    /// Writes a /wall sample.
    pub fn write_wall(&mut self, sample: &WallSample) -> Result<()> {
        self.write_typed(Slot::Wall, sample)
    }

    /// Writes a /energy sample.
    pub fn write_energy(&mut self, sample: &EnergySample) -> Result<()> {
        self.write_typed(Slot::Energy, sample)
    }

    /// Writes a /period summary (log time = its `t_end`).
    pub fn write_period(&mut self, summary: &PeriodSummary) -> Result<()> {
        self.write_typed(Slot::Period, summary)
    }

    /// Writes a /snapshot.
    pub fn write_snapshot(&mut self, snapshot: &Snapshot) -> Result<()> {
        self.write_typed(Slot::Snapshot, snapshot)
    }

    /// Writes a /particles frame, the box transform on /tf and (see
    /// [`WriterOptions::scene_every`]) the Foxglove scene: particles as spheres of their true
    /// diameter in frame `world`, the container's boxes (one per cavity) as translucent cubes
    /// with edges in frame `box`. `boxes` are their centres and inner sizes in that frame,
    /// `box_centre` the world position of the frame's origin at the frame's time; the frame's
    /// `box_centre` is filled from it when empty.
    pub fn write_frame(
        &mut self,
        frame: &ParticleFrame,
        boxes: &[BoxShape],
        box_centre: [f64; 3],
    ) -> Result<()> {
        let time = frame.time;
        let log_ns = log_time(topic::PARTICLES, time)?;
        self.maybe_flush(time)?;
        let stamp = Some(Timestamp::new(
            (log_ns / 1_000_000_000) as u32,
            (log_ns % 1_000_000_000) as u32,
        ));

        let tf = FrameTransform {
            timestamp: stamp,
            parent_frame_id: "world".into(),
            child_frame_id: "box".into(),
            translation: Some(vec3(box_centre)),
            rotation: Some(identity()),
        };
        self.encode(&tf);
        self.put(Slot::Tf, time)?;

        self.encode(frame);
        if frame.box_centre.is_empty() {
            // Append field 9 (packed double, 24 bytes): protobuf allows fields in any order.
            self.buf.extend_from_slice(&[(9 << 3) | 2, 24]);
            for v in box_centre {
                self.buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        self.put(Slot::Particles, time)?;

        let n = self.options.scene_every as u64;
        if n > 0 && self.frames.is_multiple_of(n) {
            self.scene.update(frame, stamp, boxes);
            self.buf.clear();
            self.scene.update.encode_raw(&mut self.buf);
            self.put(Slot::Scene, time)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Each grain's species (an index of the scene's species), so the Foxglove scene draws
    /// each species in a colour of its own (`SPECIES_COLOURS`, in turn).
    pub fn set_species(&mut self, species: &[u16]) {
        self.scene.species = species.to_vec();
        self.scene.update.entities.clear();
    }

    /// Mesh walls (corner triples in frame `box`, m) that every later scene update draws with
    /// the boxes, moving with the container.
    pub fn set_mesh(&mut self, triangles: &[[[f64; 3]; 3]]) {
        self.scene.triangles = triangles.to_vec();
        self.scene.update.entities.clear();
    }

    /// Ends the current chunk and hands everything written so far to the OS (and to the disk
    /// with [`WriterOptions::sync_on_flush`]): a kill after this loses nothing before it.
    /// Call it about once per drive period.
    pub fn flush(&mut self) -> Result<()> {
        self.file.flush()
    }

    /// Messages written so far, per topic.
    pub fn message_counts(&self) -> BTreeMap<String, u64> {
        TOPICS
            .iter()
            .zip(self.counts)
            .map(|(t, c)| (t.to_string(), c))
            .collect()
    }

    /// Ends the last chunk, writes the summary (schemas, channels, statistics, chunk and
    /// metadata indexes) and the footer, and syncs the file. Only a finished log is complete.
    pub fn finish(self) -> Result<LogStats> {
        let messages = self.message_counts();
        let (chunks, bytes) = self.file.finish()?;
        Ok(LogStats {
            path: self.path,
            bytes,
            messages,
            payload_bytes: self.payload_bytes,
            chunks,
            start_time: self.first_time,
            end_time: self.last_time,
        })
    }
}

/// Simulation time (s) to MCAP log time (ns).
pub(crate) fn log_time(topic: &'static str, time: f64) -> Result<u64> {
    let ns = (time * 1e9).round();
    if time.is_finite() && time >= 0.0 && ns < u64::MAX as f64 {
        Ok(ns as u64)
    } else {
        Err(Error::InvalidTime { topic, time })
    }
}

fn vec3(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

fn identity() -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }
}

const STEEL: Color = Color {
    r: 0.72,
    g: 0.74,
    b: 0.78,
    a: 1.0,
};
/// The colours of species 1, 2, ... (species 0 is `STEEL`): distinct hues of like lightness.
const SPECIES_COLOURS: [[f64; 3]; 5] = [
    [0.85, 0.45, 0.25],
    [0.3, 0.65, 0.45],
    [0.55, 0.4, 0.8],
    [0.85, 0.75, 0.3],
    [0.35, 0.7, 0.85],
];

/// The sphere colour of a grain of `species` (None or 0: steel-grey).
fn species_colour(species: Option<u16>) -> Color {
    match species {
        None | Some(0) => STEEL,
        Some(k) => {
            let [r, g, b] = SPECIES_COLOURS[(k as usize - 1) % SPECIES_COLOURS.len()];
            Color { r, g, b, a: 1.0 }
        }
    }
}

const GLASS: Color = Color {
    r: 0.35,
    g: 0.55,
    b: 0.85,
    a: 0.08,
};
const EDGE: Color = Color {
    r: 0.25,
    g: 0.4,
    b: 0.7,
    a: 1.0,
};

/// The scene message, kept between frames so only the sphere positions change.
#[derive(Default)]
struct SceneCache {
    update: SceneUpdate,
    boxes: Vec<BoxShape>,
    /// Mesh walls in frame `box`, corner triples, m.
    triangles: Vec<[[f64; 3]; 3]>,
    /// Each grain's species where grains differ (empty: every grain steel-grey).
    species: Vec<u16>,
}

impl SceneCache {
    fn update(&mut self, frame: &ParticleFrame, stamp: Option<Timestamp>, boxes: &[BoxShape]) {
        if self.update.entities.len() != 2 || self.boxes != boxes {
            self.boxes = boxes.to_vec();
            let mut container = box_entity(boxes);
            if !self.triangles.is_empty() {
                container.triangles = vec![mesh_primitive(&self.triangles)];
            }
            self.update.entities = vec![container, granulate_entity()];
        }
        for e in &mut self.update.entities {
            e.timestamp = stamp;
        }
        let spheres = &mut self.update.entities[1].spheres;
        let positions = frame.positions();
        spheres.truncate(positions.len());
        while spheres.len() < positions.len() {
            spheres.push(SpherePrimitive {
                pose: Some(Pose {
                    position: Some(vec3([0.0; 3])),
                    orientation: Some(identity()),
                }),
                size: Some(vec3([0.0; 3])),
                color: Some(species_colour(self.species.get(spheres.len()).copied())),
            });
        }
        for (k, (s, p)) in spheres.iter_mut().zip(positions).enumerate() {
            let d = 2.0 * frame.radius_of(k) as f64;
            s.size = Some(vec3([d; 3]));
            if let Some(pose) = &mut s.pose {
                pose.position = Some(vec3(p.map(f64::from)));
            }
        }
    }
}

/// A box the viewer draws: its centre in frame `box` and its inner size, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxShape {
    pub centre: [f64; 3],
    pub size: [f64; 3],
}

fn box_entity(boxes: &[BoxShape]) -> SceneEntity {
    let mut cubes = Vec::with_capacity(boxes.len());
    let mut points = Vec::with_capacity(24 * boxes.len());
    for b in boxes {
        let (c, h) = (b.centre, b.size.map(|s| s / 2.0));
        let corner = |i: usize| Point3 {
            x: c[0] + if i & 1 == 0 { -h[0] } else { h[0] },
            y: c[1] + if i & 2 == 0 { -h[1] } else { h[1] },
            z: c[2] + if i & 4 == 0 { -h[2] } else { h[2] },
        };
        // The 12 edges: corner pairs differing in one bit.
        for i in 0..8usize {
            for bit in [1, 2, 4] {
                if i & bit == 0 {
                    points.push(corner(i));
                    points.push(corner(i | bit));
                }
            }
        }
        cubes.push(CubePrimitive {
            pose: Some(Pose {
                position: Some(vec3(c)),
                orientation: Some(identity()),
            }),
            size: Some(vec3(b.size)),
            color: Some(GLASS),
        });
    }
    SceneEntity {
        frame_id: "box".into(),
        id: "box".into(),
        frame_locked: true,
        cubes,
        lines: vec![LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(Pose {
                position: Some(vec3([0.0; 3])),
                orientation: Some(identity()),
            }),
            thickness: 2.0,
            scale_invariant: true,
            points,
            color: Some(EDGE),
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// Mesh walls, translucent like the box.
fn mesh_primitive(triangles: &[[[f64; 3]; 3]]) -> TriangleListPrimitive {
    TriangleListPrimitive {
        pose: Some(Pose {
            position: Some(vec3([0.0; 3])),
            orientation: Some(identity()),
        }),
        points: triangles
            .iter()
            .flatten()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z: p[2],
            })
            .collect(),
        color: Some(GLASS),
        ..Default::default()
    }
}

fn granulate_entity() -> SceneEntity {
    SceneEntity {
        frame_id: "world".into(),
        id: "granulate".into(),
        ..Default::default()
    }
}
