//! gdamp-record: the event log of a gdamp run, an MCAP file.
//!
//! - [`messages`]: the protobuf messages (`proto/gdamp.proto`) and their topics;
//! - [`schema`]: their embedded descriptor, so any MCAP reader decodes them;
//! - [`LogWriter`]: zstd chunks, flushed often, a Foxglove scene beside the data;
//! - [`LogReader`]: typed messages per channel by time range, and recovery of logs cut short;
//! - [`info`] and [`render_text`]: what `gdamp info` shows.
//!
//! It knows no physics beyond the messages it stores.
//!
//! ```no_run
//! use gdamp_record::{LogReader, LogWriter, WallSample, WriterOptions};
//! # fn main() -> gdamp_record::Result<()> {
//! let mut log = LogWriter::create("run.mcap", WriterOptions::new())?;
//! log.write_wall(&WallSample { time: 1e-4, step: 1000, work: 0.5, ..Default::default() })?;
//! log.flush()?; // once per drive period: a kill after this loses nothing before it
//! log.finish()?;
//!
//! let log = LogReader::open("run.mcap")?;
//! for sample in log.wall(0.0..0.2) {
//!     println!("{}", sample?.work);
//! }
//! # Ok(()) }
//! ```

mod bounds;
pub mod cost;
pub mod error;
mod file_thread;
pub mod info;
pub mod messages;
pub mod reader;
pub mod schema;
/// The unit tests' scratch directory, as the integration tests' (removed when they exit).
#[cfg(test)]
#[path = "../../../tests/common/scratch.rs"]
mod scratch;
pub mod writer;

pub use error::{Error, Result};
pub use info::{info, render_text, ChannelInfo, LastValues, LogInfo};
pub use messages::{
    topic, DoubleArray, EnergySample, GdampMessage, ParticleFrame, PeriodSummary, Snapshot,
    UintArray, WallSample, CONTACTS_METADATA_NAME, COST_METADATA_NAME, METADATA_NAME,
};
pub use reader::{LogReader, Messages, Recovery};
pub use writer::{BoxShape, Compression, LogStats, LogWriter, WriterOptions, PROFILE};
