//! `gdamp info`: what a log holds, as a serializable struct and as text.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::messages::*;
use crate::reader::{LogReader, Recovery};

/// What a log holds. Times are simulation times in s; `*_ns` are the exact MCAP log times.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogInfo {
    pub path: String,
    pub bytes: u64,
    /// Whether the log was finished (has its summary and index).
    pub complete: bool,
    /// For an incomplete log: how much was recovered.
    pub recovery: Option<Recovery>,
    pub library: String,
    pub chunks: usize,
    pub message_count: u64,
    pub start_time: Option<f64>,
    pub end_time: Option<f64>,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub channels: Vec<ChannelInfo>,
    /// Metadata records by name; `gdamp` holds the run's description (`scene` is its TOML).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Values of the last messages, for a quick look and for cross-checks.
    pub last: LastValues,
}

/// One channel of a log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChannelInfo {
    pub topic: String,
    pub schema: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub message_count: u64,
    pub first_time: Option<f64>,
    pub last_time: Option<f64>,
    pub first_ns: Option<u64>,
    pub last_ns: Option<u64>,
}

/// The last /wall, /energy, /particles, /period and /snapshot messages, in short.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LastValues {
    pub wall: Option<LastWall>,
    pub energy: Option<LastEnergy>,
    pub frame: Option<LastFrame>,
    pub period: Option<LastPeriod>,
    pub snapshot: Option<LastSnapshot>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LastWall {
    pub time: f64,
    pub step: u64,
    pub work: f64,
    pub contacts: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LastEnergy {
    pub time: f64,
    pub step: u64,
    pub wall_work: f64,
    pub dissipated: f64,
    pub stored: f64,
    pub contacts: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LastFrame {
    pub time: f64,
    pub step: u64,
    pub count: u32,
    pub radius: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LastPeriod {
    pub index: u32,
    pub t_end: f64,
    pub work: f64,
    pub efficiency: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LastSnapshot {
    pub time: f64,
    pub step: u64,
}

/// Opens the log at `path` and describes it.
pub fn info(path: impl AsRef<Path>) -> Result<LogInfo> {
    LogReader::open(path)?.info()
}

impl LogReader {
    /// Describes the log (reads the first and last chunk of each channel).
    pub fn info(&self) -> Result<LogInfo> {
        let mut channels = Vec::new();
        for (&id, ch) in &self.channels {
            let span = self.channel_span(id)?;
            channels.push(ChannelInfo {
                topic: ch.topic.clone(),
                schema: ch.schema_name.clone(),
                schema_encoding: ch.schema_encoding.clone(),
                message_encoding: ch.message_encoding.clone(),
                message_count: self.counts.get(&id).copied().unwrap_or(0),
                first_time: span.map(|s| s.0 as f64 / 1e9),
                last_time: span.map(|s| s.1 as f64 / 1e9),
                first_ns: span.map(|s| s.0),
                last_ns: span.map(|s| s.1),
            });
        }
        let last = LastValues {
            wall: self.last::<WallSample>()?.map(|w| LastWall {
                time: w.time,
                step: w.step,
                work: w.work,
                contacts: w.contacts,
            }),
            energy: self.last::<EnergySample>()?.map(|e| LastEnergy {
                time: e.time,
                step: e.step,
                wall_work: e.wall_work,
                dissipated: e.dissipated(),
                stored: e.stored(),
                contacts: e.contacts,
            }),
            frame: self.last::<ParticleFrame>()?.map(|f| LastFrame {
                time: f.time,
                step: f.step,
                count: f.count,
                radius: f.radius,
            }),
            period: self.last::<PeriodSummary>()?.map(|p| LastPeriod {
                index: p.index,
                t_end: p.t_end,
                work: p.work,
                efficiency: p.efficiency,
            }),
            snapshot: self.last::<Snapshot>()?.map(|s| LastSnapshot {
                time: s.time,
                step: s.step,
            }),
        };
        let span = self.span_ns;
        Ok(LogInfo {
            path: self.path().display().to_string(),
            bytes: self.size(),
            complete: self.is_complete(),
            recovery: self.recovery().cloned(),
            library: self.library().to_string(),
            chunks: self.chunk_count(),
            message_count: self.counts.values().sum(),
            start_time: span.map(|s| s.0 as f64 / 1e9),
            end_time: span.map(|s| s.1 as f64 / 1e9),
            start_ns: span.map(|s| s.0),
            end_ns: span.map(|s| s.1),
            channels,
            metadata: self
                .metadata_records()
                .iter()
                .map(|(n, m)| (n.clone(), m.clone()))
                .collect(),
            last,
        })
    }
}

fn fmt_bytes(b: u64) -> String {
    match b {
        b if b >= 1 << 30 => format!("{:.2} GiB", b as f64 / (1u64 << 30) as f64),
        b if b >= 1 << 20 => format!("{:.2} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{b} B"),
    }
}

fn fmt_time(t: Option<f64>) -> String {
    t.map_or("-".into(), |t| format!("{t:.6} s"))
}

/// `gdamp info LOG` as text: status, time span, channels, run description and scene.
pub fn render_text(info: &LogInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "log:      {}", info.path);
    let _ = writeln!(
        s,
        "size:     {} ({} bytes, {} chunks)",
        fmt_bytes(info.bytes),
        info.bytes,
        info.chunks
    );
    match &info.recovery {
        None => {
            let _ = writeln!(s, "status:   complete");
        }
        Some(r) => {
            let _ = writeln!(s, "status:   INCOMPLETE: {r}");
        }
    }
    let _ = writeln!(s, "written:  {}", info.library);
    let duration = match (info.start_time, info.end_time) {
        (Some(a), Some(b)) => format!(" ({:.6} s)", b - a),
        _ => String::new(),
    };
    let _ = writeln!(
        s,
        "time:     {} to {}{duration}",
        fmt_time(info.start_time),
        fmt_time(info.end_time)
    );
    let _ = writeln!(s, "messages: {}", info.message_count);
    let w = info
        .channels
        .iter()
        .map(|c| c.topic.len())
        .max()
        .unwrap_or(0);
    let sw = info
        .channels
        .iter()
        .map(|c| c.schema.len())
        .max()
        .unwrap_or(0);
    for c in &info.channels {
        let _ = writeln!(
            s,
            "  {:w$}  {:>9}  {:sw$}  {} to {}",
            c.topic,
            c.message_count,
            c.schema,
            fmt_time(c.first_time),
            fmt_time(c.last_time),
        );
    }
    let l = &info.last;
    if let Some(p) = &l.period {
        let _ = writeln!(
            s,
            "last period: #{} ending at {:.6} s: work {:.6e} J, efficiency {:.4}",
            p.index, p.t_end, p.work, p.efficiency
        );
    }
    if let Some(f) = &l.frame {
        let _ = writeln!(s, "particles: {} (radius {} m)", f.count, f.radius);
    }
    if let Some(wall) = &l.wall {
        let _ = writeln!(
            s,
            "last wall sample: step {} at {:.6} s, cumulative work {:.6e} J",
            wall.step, wall.time, wall.work
        );
    }
    if let Some(sn) = &l.snapshot {
        let _ = writeln!(s, "last snapshot: step {} at {:.6} s", sn.step, sn.time);
    }
    for (name, entries) in &info.metadata {
        let _ = writeln!(s, "metadata '{name}':");
        for (k, v) in entries {
            if v.contains('\n') {
                let _ = writeln!(s, "  {k}:");
                for line in v.lines() {
                    let _ = writeln!(s, "    {line}");
                }
            } else {
                let _ = writeln!(s, "  {k}: {v}");
            }
        }
    }
    s
}
