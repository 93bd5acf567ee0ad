//! The log's file side on a thread of its own: the MCAP writer, which builds and compresses
//! the chunks and writes them, fed the encoded messages in order, so that a run's compression
//! and writes overlap its simulation instead of stopping it.
//!
//! Everything goes to the file in the order it was sent, through the same `mcap::Writer` calls
//! as on the caller's thread: the file's bytes do not depend on the thread. A write that fails
//! is reported at the caller's next call (and every later one), never dropped.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use crate::error::{Error, Result};

pub(crate) type McapWriter = mcap::Writer<BufWriter<File>>;

/// Encoded bytes the caller may have sent and the thread not yet written: beyond this a send
/// waits for the thread, so a slow disk holds the run back rather than filling memory.
const BACKLOG_BYTES: usize = 64 << 20;
/// Messages are handed over in batches of about this many bytes: a thread woken for each of a
/// run's small messages (a wall sample is 60 bytes) costs more than their compression.
const BATCH_BYTES: usize = 256 << 10;
/// Or of this many messages.
const BATCH_MESSAGES: usize = 4096;
/// Batches queued at most (the bytes bound holds first for batches of 256 kB).
const BACKLOG_BATCHES: usize = 1024;
/// Spent message buffers kept for reuse.
const SPARE_BUFFERS: usize = 8;

/// What the caller asks of the file.
enum Job {
    Message(mcap::records::MessageHeader, Vec<u8>),
    Metadata(mcap::records::Metadata),
    /// End the chunk, hand it to the OS (and the disk, with a sync file): reply when done.
    Flush(Sender<Result<()>>),
    /// Write the summary and footer, sync: reply with the chunk count and the file's size.
    Finish(Sender<Result<(u32, u64)>>),
}

/// The caller's end: sends jobs, takes back spent buffers, and learns of failed writes.
pub(crate) struct FileThread {
    jobs: Option<SyncSender<Vec<Job>>>,
    /// Jobs not yet handed over, and their messages' bytes.
    batch: Vec<Job>,
    batch_bytes: usize,
    spent: Receiver<Vec<u8>>,
    spare: Vec<Vec<u8>>,
    /// Bytes sent and not yet given back.
    in_flight: usize,
    failed: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
    path: PathBuf,
    /// The first failure, once reported: every later call reports it again.
    broken: Option<String>,
}

/// The thread's end.
struct FileSide {
    writer: Option<McapWriter>,
    sync_file: Option<File>,
    path: PathBuf,
    /// The first write that failed, held for the caller's next call; nothing is written after it.
    error: Option<Error>,
    failed: Arc<AtomicBool>,
    spent: Sender<Vec<u8>>,
    /// Test only: messages written before the next one fails as a full disk would.
    #[cfg(test)]
    fail_after: Option<usize>,
}

impl FileThread {
    /// Starts the thread on `writer` (its header already written), `sync_file` a second handle
    /// on the file for fsync at every flush.
    pub fn start(writer: McapWriter, sync_file: Option<File>, path: PathBuf) -> Result<FileThread> {
        Self::start_side(writer, sync_file, path, None)
    }

    fn start_side(
        writer: McapWriter,
        sync_file: Option<File>,
        path: PathBuf,
        #[allow(unused_variables)] fail_after: Option<usize>,
    ) -> Result<FileThread> {
        let (jobs, queue) = mpsc::sync_channel(BACKLOG_BATCHES);
        let (spent_tx, spent) = mpsc::channel();
        let failed = Arc::new(AtomicBool::new(false));
        let mut side = FileSide {
            writer: Some(writer),
            sync_file,
            path: path.clone(),
            error: None,
            failed: failed.clone(),
            spent: spent_tx,
            #[cfg(test)]
            fail_after,
        };
        let handle = std::thread::Builder::new()
            .name("gdamp-log".into())
            .spawn(move || side.serve(queue))
            .map_err(|source| Error::Io {
                action: "start a writer thread for",
                path: path.clone(),
                source,
            })?;
        Ok(FileThread {
            jobs: Some(jobs),
            batch: Vec::new(),
            batch_bytes: 0,
            spent,
            spare: Vec::new(),
            in_flight: 0,
            failed,
            handle: Some(handle),
            path,
            broken: None,
        })
    }

    /// An empty buffer to encode the next message into.
    pub fn buffer(&mut self) -> Vec<u8> {
        self.take_back(false);
        self.spare.pop().unwrap_or_default()
    }

    /// Queues a message (`data` its encoded bytes).
    pub fn message(&mut self, header: mcap::records::MessageHeader, data: Vec<u8>) -> Result<()> {
        self.check()?;
        // wait for the thread while the backlog is full, what is batched handed over first
        // (the thread cannot give back what it was never sent)
        while self.in_flight > 0 && self.in_flight + data.len() > BACKLOG_BYTES {
            if !self.batch.is_empty() {
                self.hand_over()?;
            }
            if !self.take_back(true) {
                break;
            }
        }
        self.in_flight += data.len();
        self.batch_bytes += data.len();
        self.batch.push(Job::Message(header, data));
        if self.batch_bytes >= BATCH_BYTES || self.batch.len() >= BATCH_MESSAGES {
            self.hand_over()?;
        }
        Ok(())
    }

    pub fn metadata(&mut self, record: mcap::records::Metadata) -> Result<()> {
        self.check()?;
        self.batch.push(Job::Metadata(record));
        Ok(())
    }

    /// Ends the chunk and hands everything sent so far to the OS; returns once it has.
    pub fn flush(&mut self) -> Result<()> {
        self.check()?;
        let (reply, answer) = mpsc::channel();
        self.send(Job::Flush(reply))?;
        let r = self.answer(answer.recv());
        self.note(r)
    }

    /// Writes the summary and footer; the chunk count and the file's size.
    pub fn finish(mut self) -> Result<(u32, u64)> {
        self.check()?;
        let (reply, answer) = mpsc::channel();
        self.send(Job::Finish(reply))?;
        let r = self.answer(answer.recv());
        self.stop();
        r
    }

    /// Reports a failed write the thread holds (and, once reported, every time after).
    fn check(&mut self) -> Result<()> {
        if let Some(reason) = &self.broken {
            return Err(self.earlier(reason.clone()));
        }
        if self.failed.load(Ordering::Acquire) {
            // the thread replies to a flush with the failure it holds
            let (reply, answer) = mpsc::channel();
            self.send(Job::Flush(reply))?;
            let r = self.answer(answer.recv());
            return self.note(r);
        }
        Ok(())
    }

    fn note<T>(&mut self, r: Result<T>) -> Result<T> {
        if let Err(e) = &r {
            self.broken.get_or_insert_with(|| e.write_reason());
        }
        r
    }

    fn earlier(&self, reason: String) -> Error {
        Error::EarlierWrite {
            path: self.path.clone(),
            reason,
        }
    }

    /// Queues `job` after what is batched, and hands them all to the thread.
    fn send(&mut self, job: Job) -> Result<()> {
        self.batch.push(job);
        self.hand_over()
    }

    fn hand_over(&mut self) -> Result<()> {
        let batch = std::mem::take(&mut self.batch);
        self.batch_bytes = 0;
        let sent = self.jobs.as_ref().map(|jobs| jobs.send(batch).is_ok());
        if sent == Some(true) {
            return Ok(());
        }
        let r = Err(self.earlier("the log's writer thread stopped".into()));
        self.note(r)
    }

    fn answer<T>(&mut self, reply: std::result::Result<Result<T>, mpsc::RecvError>) -> Result<T> {
        match reply {
            Ok(r) => r,
            Err(_) => Err(self.earlier("the log's writer thread stopped".into())),
        }
    }

    /// Takes back the buffers the thread is done with (`wait`: at least one, blocking); false
    /// when the thread is gone.
    fn take_back(&mut self, wait: bool) -> bool {
        if wait {
            match self.spent.recv() {
                Ok(b) => self.keep(b),
                Err(_) => return false,
            }
        }
        while let Ok(b) = self.spent.try_recv() {
            self.keep(b);
        }
        true
    }

    fn keep(&mut self, mut b: Vec<u8>) {
        self.in_flight = self.in_flight.saturating_sub(b.len());
        if self.spare.len() < SPARE_BUFFERS {
            b.clear();
            self.spare.push(b);
        }
    }

    /// Closes the queue and waits for the thread (which, unless finished, leaves the log
    /// truncated at its last chunk and says so).
    fn stop(&mut self) {
        // what is batched is written before the thread leaves the log truncated
        if !self.batch.is_empty() && self.broken.is_none() {
            let _ = self.hand_over();
        }
        self.jobs = None;
        if let Some(h) = self.handle.take() {
            if h.join().is_err() {
                eprintln!(
                    "error: gdamp log {}: its writer thread panicked; the log ends at its last complete chunk",
                    self.path.display()
                );
            }
        }
    }
}

impl Drop for FileThread {
    fn drop(&mut self) {
        self.stop();
    }
}

impl FileSide {
    fn serve(&mut self, queue: Receiver<Vec<Job>>) {
        for job in queue.into_iter().flatten() {
            match job {
                Job::Message(header, data) => {
                    if !self.has_failed() {
                        let r = self.write_message(&header, &data);
                        self.fail(r);
                    }
                    // a caller gone drops what it is given back
                    let _ = self.spent.send(data);
                }
                Job::Metadata(record) => {
                    if !self.has_failed() {
                        let r = self.mcap().write_metadata(&record);
                        self.fail(r);
                    }
                }
                Job::Flush(reply) => {
                    let r = match self.failure() {
                        Some(e) => Err(e),
                        None => self.flush(),
                    };
                    let _ = reply.send(r);
                }
                Job::Finish(reply) => {
                    let r = match self.failure() {
                        Some(e) => Err(e),
                        None => self.finish(),
                    };
                    self.discard();
                    let _ = reply.send(r);
                    return;
                }
            }
        }
        match self.has_failed() {
            true => self.discard(),
            false => self.abandon(),
        }
    }

    /// After a failed write: the file keeps its complete chunks and nothing else (no summary
    /// that would make it look whole).
    fn discard(&mut self) {
        if let Some(writer) = self.writer.take() {
            drop(writer.into_inner());
        }
    }

    fn mcap(&mut self) -> &mut McapWriter {
        // only `finish` and `abandon` take it, and the thread ends with either
        self.writer
            .as_mut()
            .expect("writer is present until finish")
    }

    fn write_message(
        &mut self,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> mcap::McapResult<()> {
        #[cfg(test)]
        if let Some(n) = &mut self.fail_after {
            if *n == 0 {
                // ENOSPC, as a full disk answers
                return Err(std::io::Error::from_raw_os_error(28).into());
            }
            *n -= 1;
        }
        self.mcap().write_to_known_channel(header, data)
    }

    fn has_failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// The failure to report: the first write's error, once; after it, that one failed.
    fn failure(&mut self) -> Option<Error> {
        if !self.has_failed() {
            return None;
        }
        Some(self.error.take().unwrap_or_else(|| Error::EarlierWrite {
            path: self.path.clone(),
            reason: "it was reported".into(),
        }))
    }

    fn fail(&mut self, r: mcap::McapResult<()>) {
        if let Err(source) = r {
            self.error = Some(Error::Write {
                path: self.path.clone(),
                source,
            });
            self.failed.store(true, Ordering::Release);
        }
    }

    fn flush(&mut self) -> Result<()> {
        let r = self.mcap().flush();
        if let Err(source) = r {
            // nothing more is written after a chunk that may be torn
            self.failed.store(true, Ordering::Release);
            return Err(Error::Write {
                path: self.path.clone(),
                source,
            });
        }
        if let Some(f) = &self.sync_file {
            f.sync_data().map_err(|source| Error::Io {
                action: "sync",
                path: self.path.clone(),
                source,
            })?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(u32, u64)> {
        let mut writer = self.writer.take().expect("writer is present until finish");
        let summary = writer.finish().map_err(|source| Error::Write {
            path: self.path.clone(),
            source,
        })?;
        let buffered = writer.into_inner();
        let io_err = |action, source| Error::Io {
            action,
            path: self.path.clone(),
            source,
        };
        let file = buffered
            .into_inner()
            .map_err(|e| io_err("write", e.into_error()))?;
        file.sync_all().map_err(|e| io_err("sync", e))?;
        let bytes = file.metadata().map_err(|e| io_err("stat", e))?.len();
        Ok((summary.chunk_indexes.len() as u32, bytes))
    }

    /// The caller went without finishing: keep what was written, as a truncated log (no
    /// summary), and say so.
    fn abandon(&mut self) {
        let Some(mut writer) = self.writer.take() else {
            return;
        };
        let path = self.path.display();
        eprintln!(
            "warning: gdamp log {path} was not finished (LogWriter dropped without finish()); \
             it is left truncated and readable up to its last chunk"
        );
        if let Err(e) = writer.flush() {
            eprintln!("error: gdamp log {path}: could not write its last chunk: {e}");
        }
        let mut buffered = writer.into_inner();
        if let Err(e) = buffered.flush() {
            eprintln!("error: gdamp log {path}: could not write its last chunk: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer on a new file in the tests' scratch directory, with one channel.
    fn writer(name: &str) -> (McapWriter, u16, PathBuf) {
        let path = crate::scratch::scratch_dir("record-unit").join(name);
        let file = File::create(&path).unwrap();
        let mut writer = mcap::WriteOptions::new()
            .disable_seeking(true)
            .create(BufWriter::new(file))
            .unwrap();
        let schema = writer.add_schema("s", "none", b"").unwrap();
        let channel = writer
            .add_channel(schema, "/t", "raw", &Default::default())
            .unwrap();
        (writer, channel, path)
    }

    fn header(channel: u16, k: u32) -> mcap::records::MessageHeader {
        mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k,
            log_time: k as u64,
            publish_time: k as u64,
        }
    }

    // a message beyond the backlog's bytes, behind a batched one, waits for nothing it needs
    #[test]
    fn a_message_larger_than_the_backlog_is_written() {
        let (writer, channel, path) = writer("big.mcap");
        let (done, finished) = mpsc::channel();
        std::thread::spawn(move || {
            let mut thread = FileThread::start(writer, None, path.clone()).unwrap();
            thread.message(header(channel, 0), vec![1; 100]).unwrap();
            thread
                .message(header(channel, 1), vec![2; BACKLOG_BYTES + 1])
                .unwrap();
            thread.message(header(channel, 2), vec![3; 100]).unwrap();
            let _ = done.send(thread.finish().map(|_| path));
        });
        let wait = std::time::Duration::from_secs(120);
        let path = finished
            .recv_timeout(wait)
            .expect("the writer is not stuck")
            .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let sizes: Vec<usize> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap().data.len())
            .collect();
        assert_eq!(sizes, [100, BACKLOG_BYTES + 1, 100]);
    }

    #[test]
    fn a_write_that_fails_on_the_thread_is_the_next_calls_error_and_nothing_follows_it() {
        let (writer, channel, path) = writer("failing.mcap");
        let mut thread = FileThread::start_side(writer, None, path.clone(), Some(3)).unwrap();
        let header = |k: u32| header(channel, k);
        // the fourth message fails on the thread: some later call says so, as the disk's error
        let mut outcome = Ok(());
        for k in 0..1000u32 {
            let mut b = thread.buffer();
            b.extend_from_slice(&k.to_le_bytes());
            outcome = thread.message(header(k), b);
            if outcome.is_err() {
                break;
            }
        }
        let first = outcome
            .and_then(|()| thread.flush())
            .expect_err("the failure is reported");
        assert!(matches!(first, Error::Write { .. }), "{first}");
        assert!(first.to_string().contains("No space left"), "{first}");
        // then every call, the finish too, names it; the thread wrote nothing after it
        let next = thread.flush().expect_err("reported again");
        assert!(matches!(next, Error::EarlierWrite { .. }), "{next}");
        assert!(next.to_string().contains("No space left"), "{next}");
        let end = thread
            .finish()
            .expect_err("no finished log after a failed write");
        assert!(end.to_string().contains("No space left"), "{end}");
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(mcap::MAGIC), "the header was written");
        let read = mcap::MessageStream::new(&bytes).unwrap();
        let after = read
            .filter_map(|m| m.ok())
            .filter(|m| m.sequence >= 3)
            .count();
        assert_eq!(after, 0, "nothing after the failed write");
        assert!(
            mcap::Summary::read(&bytes).ok().flatten().is_none(),
            "no summary"
        );
    }
}
