//! The log reader: typed messages per channel, by time range, one chunk in memory at a time.
//!
//! A complete log is read through its summary (chunk index, statistics, metadata index), so a
//! time range touches only the chunks that overlap it. A log without summary (the writer was
//! killed, or the disk filled) is scanned once, record by record, up to its last complete
//! chunk; the reader then works the same way from the index it built, and
//! [`LogReader::recovery`] says how much was recovered.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt;
use std::fs::File;
use std::io::{Read, Seek};
use std::marker::PhantomData;
use std::ops::{Bound, RangeBounds};
use std::path::{Path, PathBuf};

use mcap::records::{op, Record};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use crate::error::{Error, Result};
use crate::messages::*;
use crate::writer::PROFILE;

/// Chunks (compressed or not) larger than this are taken for corrupt.
const MAX_CHUNK_BYTES: u64 = 256 << 20;
/// Non-chunk records (header, metadata, schemas, channels) larger than this are corrupt.
const MAX_RECORD_BYTES: u64 = 64 << 20;

/// How much of a log without summary could be read.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Recovery {
    /// Always false: the log has no (readable) summary.
    pub complete: bool,
    /// Bytes from the start of the file up to the end of the last complete record.
    pub bytes_read: u64,
    /// Size of the file.
    pub bytes_total: u64,
    pub messages_recovered: u64,
    /// Simulation time of the last recovered message, s.
    pub last_time: Option<f64>,
    /// Why the log is incomplete, and where the readable part ends.
    pub reason: String,
}

impl fmt::Display for Recovery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lost = self.bytes_total - self.bytes_read.min(self.bytes_total);
        write!(
            f,
            "incomplete log ({}): recovered {} messages",
            self.reason, self.messages_recovered
        )?;
        if let Some(t) = self.last_time {
            write!(f, " up to t = {t} s")?;
        }
        write!(
            f,
            " from the first {} of {} bytes; {} trailing bytes are lost",
            self.bytes_read, self.bytes_total, lost
        )
    }
}

/// A channel of the log.
#[derive(Clone, Debug)]
pub(crate) struct ChannelEntry {
    pub topic: String,
    pub schema_name: String,
    pub schema_encoding: String,
    pub message_encoding: String,
}

/// A chunk of the log and what it holds.
#[derive(Clone, Debug)]
pub(crate) struct ChunkEntry {
    pub offset: u64,
    pub length: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    /// Channels with messages in this chunk (empty: unknown, read it for any channel).
    pub channels: BTreeSet<u16>,
}

impl ChunkEntry {
    fn may_hold(&self, channel: u16) -> bool {
        self.channels.is_empty() || self.channels.contains(&channel)
    }
}

/// An open gdamp log.
pub struct LogReader {
    path: PathBuf,
    file: File,
    size: u64,
    library: String,
    pub(crate) channels: BTreeMap<u16, ChannelEntry>,
    /// Sorted by (start time, offset).
    pub(crate) chunks: Vec<ChunkEntry>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    pub(crate) counts: BTreeMap<u16, u64>,
    pub(crate) span_ns: Option<(u64, u64)>,
    recovery: Option<Recovery>,
}

impl fmt::Debug for LogReader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LogReader")
            .field("path", &self.path)
            .field("size", &self.size)
            .field("chunks", &self.chunks.len())
            .field("recovery", &self.recovery)
            .finish_non_exhaustive()
    }
}

/// Reads exactly `buf.len()` bytes at `offset`.
fn read_at(file: &File, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        std::os::unix::fs::FileExt::read_exact_at(file, buf, offset)
    }
    #[cfg(windows)]
    {
        let mut done = 0;
        while done < buf.len() {
            let n = std::os::windows::fs::FileExt::seek_read(
                file,
                &mut buf[done..],
                offset + done as u64,
            )?;
            if n == 0 {
                return Err(std::io::ErrorKind::UnexpectedEof.into());
            }
            done += n;
        }
        Ok(())
    }
}

fn ns_to_s(ns: u64) -> f64 {
    ns as f64 / 1e9
}

/// A time range in seconds to inclusive log-time bounds in ns (None: empty). A message is in
/// the range when its log time, round(time * 1e9), is.
fn ns_bounds(range: &impl RangeBounds<f64>) -> Option<(u64, u64)> {
    fn ns(t: f64) -> Option<f64> {
        (!t.is_nan()).then(|| (t * 1e9).round())
    }
    let lo = match range.start_bound() {
        Bound::Unbounded => 0.0,
        Bound::Included(&t) => ns(t)?,
        Bound::Excluded(&t) => ns(t)? + 1.0,
    };
    let hi = match range.end_bound() {
        Bound::Unbounded => u64::MAX as f64,
        Bound::Included(&t) => ns(t)?,
        Bound::Excluded(&t) => ns(t)? - 1.0,
    };
    if hi < 0.0 || lo > hi || lo >= u64::MAX as f64 {
        return None;
    }
    Some((lo.max(0.0) as u64, hi.min(u64::MAX as f64) as u64))
}

/// The MCAP name of a record kind, for messages.
fn op_name(opcode: u8) -> String {
    match opcode {
        op::HEADER => "header".into(),
        op::FOOTER => "footer".into(),
        op::SCHEMA => "schema".into(),
        op::CHANNEL => "channel".into(),
        op::MESSAGE => "message".into(),
        op::CHUNK => "chunk".into(),
        op::MESSAGE_INDEX => "message index".into(),
        op::CHUNK_INDEX => "chunk index".into(),
        op::ATTACHMENT => "attachment".into(),
        op::ATTACHMENT_INDEX => "attachment index".into(),
        op::STATISTICS => "statistics".into(),
        op::METADATA => "metadata".into(),
        op::METADATA_INDEX => "metadata index".into(),
        op::SUMMARY_OFFSET => "summary offset".into(),
        op::DATA_END => "data end".into(),
        other => format!("unknown ({other:#04x})"),
    }
}

/// One record read from the file: opcode, body, end offset.
struct RawRecord {
    opcode: u8,
    body: Vec<u8>,
    end: u64,
}

/// What stopped a record read.
enum Torn {
    /// The file ends inside the record.
    Truncated(String),
    /// The record cannot be right.
    Corrupt(String),
    Io(std::io::Error),
}

impl LogReader {
    /// Opens a log: through its summary when it has one, else by scanning it up to its last
    /// complete chunk (see [`recovery`](Self::recovery)).
    pub fn open(path: impl AsRef<Path>) -> Result<LogReader> {
        let path = path.as_ref().to_path_buf();
        let io_err = |action, source| Error::Io {
            action,
            path: path.clone(),
            source,
        };
        let file = File::open(&path).map_err(|e| io_err("open", e))?;
        let size = file.metadata().map_err(|e| io_err("stat", e))?.len();

        let mut magic = [0u8; 8];
        let n = size.min(8) as usize;
        read_at(&file, 0, &mut magic[..n]).map_err(|e| io_err("read", e))?;
        if magic[..n] != mcap::MAGIC[..n] {
            return Err(Error::NotMcap { path });
        }
        let mut reader = LogReader {
            path,
            file,
            size,
            library: String::new(),
            channels: BTreeMap::new(),
            chunks: Vec::new(),
            metadata: Vec::new(),
            counts: BTreeMap::new(),
            span_ns: None,
            recovery: None,
        };
        if n < 8 {
            return Err(reader.empty());
        }
        let header = match reader.read_record(8, MAX_RECORD_BYTES) {
            Ok(r) => r,
            Err(Torn::Truncated(_)) => return Err(reader.empty()),
            Err(Torn::Corrupt(reason)) => return Err(reader.corrupt_record(8, reason)),
            Err(Torn::Io(e)) => return Err(reader.io("read", e)),
        };
        match crate::bounds::parse_record(header.opcode, &header.body) {
            Ok(Record::Header(h)) => {
                if h.profile != PROFILE {
                    return Err(Error::NotGdamp {
                        path: reader.path,
                        reason: format!(
                            "its profile is '{}' (library '{}'), gdamp logs have profile '{PROFILE}'",
                            h.profile, h.library
                        ),
                    });
                }
                reader.library = h.library;
            }
            Ok(_) => {
                return Err(
                    reader.corrupt_record(8, "the first record is not an MCAP header".into())
                )
            }
            Err(e) => return Err(reader.corrupt_record(8, format!("unreadable header: {e}"))),
        }

        // A complete log ends with a footer and the magic.
        let mut tail = [0u8; 8];
        let has_end_magic = size >= 8 + 29 + 8
            && read_at(&reader.file, size - 8, &mut tail).is_ok()
            && tail == mcap::MAGIC;
        let why_scan = if has_end_magic {
            match reader.read_summary() {
                Ok(Some(())) => return Ok(reader),
                Ok(None) => "the log has no summary section".to_string(),
                Err(e) => format!("its summary is unreadable ({e})"),
            }
        } else {
            "no summary: the writer did not finish (killed, or the disk filled)".to_string()
        };
        reader.scan(has_end_magic, why_scan)?;
        Ok(reader)
    }

    fn empty(&self) -> Error {
        Error::Empty {
            path: self.path.clone(),
            bytes: self.size,
        }
    }

    fn io(&self, action: &'static str, source: std::io::Error) -> Error {
        Error::Io {
            action,
            path: self.path.clone(),
            source,
        }
    }

    fn corrupt_record(&self, offset: u64, reason: String) -> Error {
        Error::CorruptRecord {
            path: self.path.clone(),
            offset,
            reason,
        }
    }

    fn corrupt_chunk(&self, offset: u64, reason: String) -> Error {
        Error::CorruptChunk {
            path: self.path.clone(),
            offset,
            reason,
        }
    }

    /// Reads the record at `offset`, refusing bodies above `limit` bytes.
    fn read_record(&self, offset: u64, limit: u64) -> std::result::Result<RawRecord, Torn> {
        let mut prefix = [0u8; 9];
        if offset.checked_add(9).is_none_or(|e| e > self.size) {
            return Err(Torn::Truncated(format!(
                "the file ends inside the record header at offset {offset}"
            )));
        }
        read_at(&self.file, offset, &mut prefix).map_err(Torn::Io)?;
        let opcode = prefix[0];
        let len = u64::from_le_bytes(prefix[1..9].try_into().expect("8 bytes"));
        let end = match (offset + 9).checked_add(len) {
            Some(end) if end <= self.size => end,
            _ => {
                return Err(Torn::Truncated(format!(
                    "the file ends inside the {} record of {len} bytes at offset {offset}",
                    op_name(opcode)
                )))
            }
        };
        if len > limit {
            return Err(Torn::Corrupt(format!(
                "the {} record at offset {offset} claims {len} bytes (more than the {limit} accepted)",
                op_name(opcode)
            )));
        }
        let mut body = vec![0u8; len as usize];
        read_at(&self.file, offset + 9, &mut body).map_err(Torn::Io)?;
        Ok(RawRecord { opcode, body, end })
    }

    /// Reads the summary section. Ok(None): the footer says there is none.
    /// The summary section's records, their inner lengths checked against their own bytes:
    /// mcap's summary reader reserves what a (damaged) string length claims.
    fn check_summary_lengths(&self) -> std::result::Result<(), String> {
        use std::os::unix::fs::FileExt as _;
        // footer: opcode, length 20, summary start, summary offset start, CRC; then the magic
        const FOOTER: u64 = 1 + 8 + 20 + 8;
        if self.size < 8 + FOOTER {
            return Ok(());
        }
        let footer_at = self.size - FOOTER;
        let mut footer = [0u8; 29];
        self.file
            .read_exact_at(&mut footer, footer_at)
            .map_err(|e| e.to_string())?;
        if footer[0] != 0x02 {
            return Ok(()); // no footer: the summary reader says so
        }
        let start = u64::from_le_bytes(footer[9..17].try_into().expect("eight bytes"));
        if start == 0 {
            return Ok(());
        }
        if start < 8 || start > footer_at {
            return Err(format!(
                "the footer's summary start {start} is outside the file"
            ));
        }
        let mut section = vec![0u8; (footer_at - start) as usize];
        self.file
            .read_exact_at(&mut section, start)
            .map_err(|e| e.to_string())?;
        crate::bounds::check_records(&section)
    }

    fn read_summary(&mut self) -> Result<Option<()>> {
        let mut file = &self.file;
        self.check_summary_lengths()
            .map_err(|reason| Error::CorruptSummary {
                path: self.path.clone(),
                reason,
            })?;
        let mut sr = SummaryReader::new_with_options(
            SummaryReaderOptions::default()
                .with_file_size(self.size)
                .with_record_length_limit(MAX_RECORD_BYTES as usize),
        );
        let fail = |reason: String| Error::CorruptSummary {
            path: self.path.clone(),
            reason,
        };
        while let Some(event) = sr.next_event() {
            match event.map_err(|e| fail(e.to_string()))? {
                SummaryReadEvent::ReadRequest(n) => {
                    let got = file.read(sr.insert(n)).map_err(|e| fail(e.to_string()))?;
                    sr.notify_read(got);
                }
                SummaryReadEvent::SeekRequest(to) => {
                    let pos = file.seek(to).map_err(|e| fail(e.to_string()))?;
                    sr.notify_seeked(pos);
                }
            }
        }
        let Some(summary) = sr.finish() else {
            return Ok(None);
        };
        let Some(stats) = summary.stats.clone() else {
            return Err(fail("no statistics record".into()));
        };
        let mut channels = BTreeMap::new();
        for (id, ch) in &summary.channels {
            let (schema_name, schema_encoding) = ch
                .schema
                .as_ref()
                .map(|s| (s.name.clone(), s.encoding.clone()))
                .unwrap_or_default();
            channels.insert(
                *id,
                ChannelEntry {
                    topic: ch.topic.clone(),
                    schema_name,
                    schema_encoding,
                    message_encoding: ch.message_encoding.clone(),
                },
            );
        }
        let mut chunks = Vec::with_capacity(summary.chunk_indexes.len());
        for ci in &summary.chunk_indexes {
            let fits = ci
                .chunk_start_offset
                .checked_add(ci.chunk_length)
                .is_some_and(|end| end <= self.size && ci.chunk_start_offset >= 8);
            if !fits || ci.message_start_time > ci.message_end_time {
                return Err(fail(format!(
                    "chunk index points outside the file (offset {}, length {})",
                    ci.chunk_start_offset, ci.chunk_length
                )));
            }
            chunks.push(ChunkEntry {
                offset: ci.chunk_start_offset,
                length: ci.chunk_length,
                start_ns: ci.message_start_time,
                end_ns: ci.message_end_time,
                channels: ci.message_index_offsets.keys().copied().collect(),
            });
        }
        let mut metadata = Vec::new();
        for mi in &summary.metadata_indexes {
            let r = self.read_record(mi.offset, MAX_RECORD_BYTES).map_err(|_| {
                fail(format!(
                    "metadata index points to no record (offset {})",
                    mi.offset
                ))
            })?;
            match crate::bounds::parse_record(r.opcode, &r.body) {
                Ok(Record::Metadata(m)) => metadata.push((m.name, m.metadata)),
                _ => {
                    return Err(fail(format!(
                        "metadata index points to no metadata record (offset {})",
                        mi.offset
                    )))
                }
            }
        }
        chunks.sort_by_key(|c| (c.start_ns, c.offset));
        self.channels = channels;
        self.chunks = chunks;
        self.metadata = metadata;
        self.counts = stats.channel_message_counts.clone();
        self.span_ns =
            (stats.message_count > 0).then_some((stats.message_start_time, stats.message_end_time));
        Ok(Some(()))
    }

    /// Scans the data section record by record, up to the first record that is torn or
    /// damaged, and indexes the chunks it read.
    fn scan(&mut self, has_footer: bool, why: String) -> Result<()> {
        let mut pos = {
            // After the magic and the header (checked by open).
            let r = self
                .read_record(8, MAX_RECORD_BYTES)
                .map_err(|_| self.empty())?;
            r.end
        };
        let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
        let mut stop: Option<String> = None;
        let mut data_end = false;
        let mut total = 0u64;
        let mut last_ns: Option<u64> = None;
        while pos < self.size {
            let record = match self.read_record(pos, MAX_CHUNK_BYTES) {
                Ok(r) => r,
                Err(Torn::Truncated(s)) | Err(Torn::Corrupt(s)) => {
                    stop = Some(s);
                    break;
                }
                Err(Torn::Io(e)) => return Err(self.io("read", e)),
            };
            match record.opcode {
                op::CHUNK => match self.index_chunk(pos, &record, &mut schemas) {
                    Ok((entry, counts)) => {
                        for (ch, n) in counts {
                            *self.counts.entry(ch).or_default() += n;
                            total += n;
                        }
                        if !entry.channels.is_empty() {
                            last_ns = Some(last_ns.map_or(entry.end_ns, |t| t.max(entry.end_ns)));
                            self.span_ns = Some(match self.span_ns {
                                None => (entry.start_ns, entry.end_ns),
                                Some((a, b)) => (a.min(entry.start_ns), b.max(entry.end_ns)),
                            });
                        }
                        self.chunks.push(entry);
                    }
                    Err(reason) => {
                        stop = Some(format!("the chunk at offset {pos} is damaged: {reason}"));
                        break;
                    }
                },
                op::METADATA => match crate::bounds::parse_record(record.opcode, &record.body) {
                    Ok(Record::Metadata(m)) => self.metadata.push((m.name, m.metadata)),
                    _ => {
                        stop = Some(format!("the metadata record at offset {pos} is damaged"));
                        break;
                    }
                },
                op::SCHEMA | op::CHANNEL => {
                    if let Err(reason) = self.learn(&record, &mut schemas) {
                        stop = Some(format!("the record at offset {pos} is damaged: {reason}"));
                        break;
                    }
                }
                op::DATA_END => {
                    pos = record.end;
                    data_end = true;
                    break;
                }
                op::HEADER | op::FOOTER => {
                    stop = Some(format!(
                        "unexpected record {:#04x} at offset {pos}",
                        record.opcode
                    ));
                    break;
                }
                // Message indexes, attachments and records of unknown kind: not needed.
                _ => {}
            }
            pos = record.end;
        }
        self.chunks.sort_by_key(|c| (c.start_ns, c.offset));
        if data_end && has_footer {
            // A complete log that merely lacks a summary.
            return Ok(());
        }
        let reason = match stop {
            Some(s) => format!("{why}; {s}"),
            None if data_end => format!("{why}; the data section is complete"),
            None => format!("{why}; the file ends after the last complete record"),
        };
        self.recovery = Some(Recovery {
            complete: false,
            bytes_read: pos,
            bytes_total: self.size,
            messages_recovered: total,
            last_time: last_ns.map(ns_to_s),
            reason,
        });
        Ok(())
    }

    /// Schema and channel records, wherever they are.
    fn learn_record(
        &mut self,
        record: Record<'_>,
        schemas: &mut BTreeMap<u16, (String, String)>,
    ) -> std::result::Result<(), String> {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) => {
                let (schema_name, schema_encoding) = if c.schema_id == 0 {
                    Default::default()
                } else {
                    schemas.get(&c.schema_id).cloned().ok_or_else(|| {
                        format!("channel {} has an unknown schema {}", c.topic, c.schema_id)
                    })?
                };
                self.channels.insert(
                    c.id,
                    ChannelEntry {
                        topic: c.topic,
                        schema_name,
                        schema_encoding,
                        message_encoding: c.message_encoding,
                    },
                );
            }
            _ => {}
        }
        Ok(())
    }

    fn learn(
        &mut self,
        record: &RawRecord,
        schemas: &mut BTreeMap<u16, (String, String)>,
    ) -> std::result::Result<(), String> {
        let r =
            crate::bounds::parse_record(record.opcode, &record.body).map_err(|e| e.to_string())?;
        self.learn_record(r, schemas)
    }

    /// Decompresses a chunk found by the scan (checking its CRC) and indexes it.
    fn index_chunk(
        &mut self,
        offset: u64,
        record: &RawRecord,
        schemas: &mut BTreeMap<u16, (String, String)>,
    ) -> std::result::Result<(ChunkEntry, BTreeMap<u16, u64>), String> {
        let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
        let mut span: Option<(u64, u64)> = None;
        let buf = decompress_chunk(record)?;
        walk_records(&buf, |r| match r {
            Record::Message { header, .. } => {
                *counts.entry(header.channel_id).or_default() += 1;
                let t = header.log_time;
                span = Some(span.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
                Ok(())
            }
            other => self.learn_record(other, schemas),
        })?;
        let (start_ns, end_ns) = span.unwrap_or((0, 0));
        Ok((
            ChunkEntry {
                offset,
                length: record.end - offset,
                start_ns,
                end_ns,
                channels: counts.keys().copied().collect(),
            },
            counts,
        ))
    }

    /// Reads, decompresses and CRC-checks a chunk; its messages on `channel` with log time in
    /// `[lo, hi]`, sorted by log time.
    fn chunk_messages(
        &self,
        chunk: &ChunkEntry,
        channel: u16,
        (lo, hi): (u64, u64),
    ) -> Result<Vec<(u64, Vec<u8>)>> {
        let record = match self.read_record(chunk.offset, MAX_CHUNK_BYTES) {
            Ok(r) if r.opcode == op::CHUNK && r.end == chunk.offset + chunk.length => r,
            Ok(_) => {
                return Err(
                    self.corrupt_chunk(chunk.offset, "the index points to no chunk record".into())
                )
            }
            Err(Torn::Io(e)) => return Err(self.io("read", e)),
            Err(Torn::Truncated(s)) | Err(Torn::Corrupt(s)) => {
                return Err(self.corrupt_chunk(chunk.offset, s))
            }
        };
        let buf = decompress_chunk(&record).map_err(|s| self.corrupt_chunk(chunk.offset, s))?;
        let mut out: Vec<(u64, Vec<u8>)> = Vec::new();
        walk_records(&buf, |r| {
            if let Record::Message { header, data } = r {
                if header.channel_id == channel && (lo..=hi).contains(&header.log_time) {
                    out.push((header.log_time, data.into_owned()));
                }
            }
            Ok(())
        })
        .map_err(|s| self.corrupt_chunk(chunk.offset, s))?;
        out.sort_by_key(|m| m.0);
        Ok(out)
    }

    /// The channel id of topic `T::TOPIC`, checking its schema.
    fn channel_of<T: GdampMessage>(&self) -> Result<Option<u16>> {
        let Some((id, ch)) = self.channels.iter().find(|(_, c)| c.topic == T::TOPIC) else {
            return Ok(None);
        };
        if ch.schema_name != T::SCHEMA_NAME || ch.message_encoding != "protobuf" {
            return Err(Error::WrongSchema {
                path: self.path.clone(),
                topic: T::TOPIC.to_string(),
                expected: T::SCHEMA_NAME.to_string(),
                found: format!("{} ({})", ch.schema_name, ch.message_encoding),
            });
        }
        Ok(Some(*id))
    }

    /// Messages of type `T` (on its topic) with simulation time in `range`, in time order.
    pub fn messages<T: GdampMessage>(&self, range: impl RangeBounds<f64>) -> Messages<'_, T> {
        let mut it = Messages {
            reader: self,
            channel: 0,
            bounds: (0, 0),
            chunks: VecDeque::new(),
            pending: VecDeque::new(),
            error: None,
            _t: PhantomData,
        };
        let channel = match self.channel_of::<T>() {
            Ok(Some(c)) => c,
            Ok(None) => return it,
            Err(e) => {
                it.error = Some(e);
                return it;
            }
        };
        let Some((lo, hi)) = ns_bounds(&range) else {
            return it;
        };
        it.channel = channel;
        it.bounds = (lo, hi);
        it.chunks = (0..self.chunks.len())
            .filter(|&i| {
                let c = &self.chunks[i];
                c.may_hold(channel) && c.end_ns >= lo && c.start_ns <= hi
            })
            .collect();
        it
    }

    /// /wall samples with time in `range` (e.g. `..`, `0.2..0.4`, `1.0..`).
    pub fn wall(&self, range: impl RangeBounds<f64>) -> Messages<'_, WallSample> {
        self.messages(range)
    }

    /// /particles frames with time in `range`.
    pub fn frames(&self, range: impl RangeBounds<f64>) -> Messages<'_, ParticleFrame> {
        self.messages(range)
    }

    /// /energy samples with time in `range`.
    pub fn energy(&self, range: impl RangeBounds<f64>) -> Messages<'_, EnergySample> {
        self.messages(range)
    }

    /// All /period summaries.
    pub fn periods(&self) -> Messages<'_, PeriodSummary> {
        self.messages(..)
    }

    /// All /snapshot messages.
    pub fn snapshots(&self) -> Messages<'_, Snapshot> {
        self.messages(..)
    }

    /// The latest message of type `T`, reading only the last chunk that holds one.
    pub fn last<T: GdampMessage>(&self) -> Result<Option<T>> {
        let Some(channel) = self.channel_of::<T>()? else {
            return Ok(None);
        };
        let mut order: Vec<&ChunkEntry> =
            self.chunks.iter().filter(|c| c.may_hold(channel)).collect();
        order.sort_by_key(|c| std::cmp::Reverse((c.end_ns, c.offset)));
        for chunk in order {
            if let Some((t, data)) = self.chunk_messages(chunk, channel, (0, u64::MAX))?.pop() {
                return self.decode::<T>(t, &data).map(Some);
            }
        }
        Ok(None)
    }

    /// The latest /snapshot: where a resumed run starts.
    pub fn last_snapshot(&self) -> Result<Option<Snapshot>> {
        self.last()
    }

    /// First and last log time (ns) on a channel, from the first and last chunks holding it.
    pub(crate) fn channel_span(&self, channel: u16) -> Result<Option<(u64, u64)>> {
        let mut holding: Vec<&ChunkEntry> =
            self.chunks.iter().filter(|c| c.may_hold(channel)).collect();
        holding.sort_by_key(|c| (c.start_ns, c.offset));
        let mut first = None;
        for c in &holding {
            if let Some(m) = self.chunk_messages(c, channel, (0, u64::MAX))?.first() {
                first = Some(m.0);
                break;
            }
        }
        let Some(first) = first else {
            return Ok(None);
        };
        holding.sort_by_key(|c| std::cmp::Reverse((c.end_ns, c.offset)));
        for c in &holding {
            if let Some(m) = self.chunk_messages(c, channel, (0, u64::MAX))?.last() {
                return Ok(Some((first, m.0)));
            }
        }
        Ok(None)
    }

    fn decode<T: GdampMessage>(&self, log_time: u64, data: &[u8]) -> Result<T> {
        T::decode(data).map_err(|e| Error::Decode {
            path: self.path.clone(),
            topic: T::TOPIC.to_string(),
            schema: T::SCHEMA_NAME.to_string(),
            log_time,
            reason: e.to_string(),
        })
    }

    /// The run's description: the metadata record named `gdamp`, if any.
    pub fn metadata(&self) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|(name, _)| name == METADATA_NAME)
            .map(|(_, m)| m)
    }

    /// Every metadata record, in file order: (name, entries).
    pub fn metadata_records(&self) -> &[(String, BTreeMap<String, String>)] {
        &self.metadata
    }

    /// None for a complete log; else how much of it was recovered.
    pub fn recovery(&self) -> Option<&Recovery> {
        self.recovery.as_ref()
    }

    /// Whether the log was finished (has its summary).
    pub fn is_complete(&self) -> bool {
        self.recovery.is_none()
    }

    /// Messages on `topic` (0 for an unknown topic).
    pub fn message_count(&self, topic: &str) -> u64 {
        self.channels
            .iter()
            .filter(|(_, c)| c.topic == topic)
            .map(|(id, _)| self.counts.get(id).copied().unwrap_or(0))
            .sum()
    }

    /// Simulation times of the first and last message, s.
    pub fn time_span(&self) -> Option<(f64, f64)> {
        self.span_ns.map(|(a, b)| (ns_to_s(a), ns_to_s(b)))
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// File size, bytes.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// The library that wrote the log (MCAP header).
    pub fn library(&self) -> &str {
        &self.library
    }

    pub(crate) fn chunk_count(&self) -> usize {
        self.chunks.len()
    }
}

/// Decompresses a chunk record's body, checking its sizes and CRC before anything is parsed.
fn decompress_chunk(record: &RawRecord) -> std::result::Result<Vec<u8>, String> {
    let (header, data) = match crate::bounds::parse_record(record.opcode, &record.body) {
        Ok(Record::Chunk { header, data }) => (header, data),
        Ok(_) => return Err("not a chunk".into()),
        Err(e) => return Err(format!("unreadable chunk header: {e}")),
    };
    if header.uncompressed_size > MAX_CHUNK_BYTES {
        return Err(format!(
            "chunk claims {} uncompressed bytes",
            header.uncompressed_size
        ));
    }
    if header.compressed_size != data.len() as u64 {
        return Err(format!(
            "chunk claims {} compressed bytes but holds {}",
            header.compressed_size,
            data.len()
        ));
    }
    let size = header.uncompressed_size as usize;
    let buf = match header.compression.as_str() {
        "" => data.into_owned(),
        "zstd" => zstd_bounded(&data, size)?,
        other => return Err(format!("unsupported compression '{other}'")),
    };
    if buf.len() != size {
        return Err(format!(
            "chunk decompresses to {} bytes, its header says {size}",
            buf.len()
        ));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(&buf);
        if crc != header.uncompressed_crc {
            return Err(format!(
                "CRC mismatch (stored {:08x}, computed {crc:08x})",
                header.uncompressed_crc
            ));
        }
    }
    Ok(buf)
}

/// Decompresses zstd data that should give `size` bytes without trusting `size` alone for the
/// allocation: a flipped byte in the header would otherwise reserve up to [`MAX_CHUNK_BYTES`]
/// for a chunk of a few kilobytes.
fn zstd_bounded(data: &[u8], size: usize) -> std::result::Result<Vec<u8>, String> {
    // zstd bounds what its frames can hold from the frames themselves (their stated size, or
    // their blocks at 128 KiB each): a header claiming more than that reserves only the bound,
    // so damage costs at most one block more than the intact chunk, and the chunk decodes in
    // one call into one allocation.
    let bound = zstd::zstd_safe::decompress_bound(data)
        .map_err(|_| "zstd data is not a whole zstd frame".to_string())?;
    let capacity = (size as u64).min(bound) as usize;
    zstd::bulk::decompress(data, capacity).map_err(|e| {
        format!("zstd data does not decompress to the {size} bytes its header says: {e}")
    })
}

/// Calls `f` on each record of a decompressed chunk.
fn walk_records<'a>(
    mut buf: &'a [u8],
    mut f: impl FnMut(Record<'a>) -> std::result::Result<(), String>,
) -> std::result::Result<(), String> {
    while !buf.is_empty() {
        if buf.len() < 9 {
            return Err("chunk ends inside a record header".into());
        }
        let opcode = buf[0];
        let len = u64::from_le_bytes(buf[1..9].try_into().expect("8 bytes"));
        let rest = &buf[9..];
        if len > rest.len() as u64 {
            return Err(format!("record of {len} bytes overruns the chunk"));
        }
        let (body, next) = rest.split_at(len as usize);
        let record = crate::bounds::parse_record(opcode, body)
            .map_err(|e| format!("unreadable record {opcode:#04x} in chunk: {e}"))?;
        f(record)?;
        buf = next;
    }
    Ok(())
}

/// Typed messages of one channel, in log-time order, decoded one chunk at a time. Yields
/// `Err` once (and then nothing) if the log is damaged.
pub struct Messages<'r, T> {
    reader: &'r LogReader,
    channel: u16,
    bounds: (u64, u64),
    chunks: VecDeque<usize>,
    pending: VecDeque<(u64, Vec<u8>)>,
    error: Option<Error>,
    _t: PhantomData<T>,
}

impl<T: GdampMessage> Iterator for Messages<'_, T> {
    type Item = Result<T>;

    fn next(&mut self) -> Option<Result<T>> {
        if let Some(e) = self.error.take() {
            self.chunks.clear();
            self.pending.clear();
            return Some(Err(e));
        }
        loop {
            if let Some((t, data)) = self.pending.pop_front() {
                let r = self.reader.decode::<T>(t, &data);
                if r.is_err() {
                    self.chunks.clear();
                    self.pending.clear();
                }
                return Some(r);
            }
            let i = self.chunks.pop_front()?;
            let chunk = &self.reader.chunks[i];
            match self.reader.chunk_messages(chunk, self.channel, self.bounds) {
                Ok(msgs) => self.pending = msgs.into(),
                // chunks are independent: say what this one held and go on with the next
                Err(e) => {
                    return Some(Err(Error::SkippedChunk {
                        source: Box::new(e),
                        start: chunk.start_ns as f64 * 1e-9,
                        end: chunk.end_ns as f64 * 1e-9,
                    }));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ns_bounds;

    #[test]
    fn time_ranges_become_inclusive_ns_bounds() {
        assert_eq!(ns_bounds(&(..)), Some((0, u64::MAX)));
        assert_eq!(ns_bounds(&(0.5..1.0)), Some((500_000_000, 999_999_999)));
        assert_eq!(ns_bounds(&(0.5..=1.0)), Some((500_000_000, 1_000_000_000)));
        assert_eq!(ns_bounds(&(-1.0..0.0)), None);
        assert_eq!(ns_bounds(&(2.0..1.0)), None);
        assert_eq!(ns_bounds(&(f64::NAN..1.0)), None);
        assert_eq!(ns_bounds(&(1.0..)), Some((1_000_000_000, u64::MAX)));
    }
}
