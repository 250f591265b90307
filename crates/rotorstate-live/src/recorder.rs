//! `--record DIR`: every estimated scan's inputs and estimates as rows of Parquet files
//! (rotorstate-io's streaming [`RecordWriter`]), rotated by size or age; each file appears under
//! its name when it is finished (a rotation or the shutdown), so every file in the directory is
//! complete and readable.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rotorstate::record::{Column, Derivative};
use rotorstate_io::record::{RecordIoError, RecordWriter, Schema};

use crate::engine::Engine;
use crate::stats::Stats;

/// When a recording file is closed and the next one started.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// Bytes of values (8 per value) after which a file is closed; `None`: no limit.
    pub bytes: Option<u64>,
    /// Age after which a file is closed; `None`: no limit.
    pub age: Option<Duration>,
}

/// What `/api/status` shows of the recording.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RecordingStatus {
    /// The directory.
    pub dir: String,
    /// The file being written (it appears under this name when closed).
    pub file: String,
    /// Rows in it so far.
    pub rows: u64,
    /// Files closed so far.
    pub files_closed: u64,
}

/// The files of a recording, written on the recorder's own thread.
struct FileSink {
    dir: PathBuf,
    schema: Schema,
    metadata: BTreeMap<String, String>,
    writer: Option<RecordWriter>,
    row: Vec<f64>,
    opened: Instant,
    index: u64,
    rotation: Rotation,
    status: Arc<Mutex<RecordingStatus>>,
}

/// The columns of a recording of `blades` × `sensors` scans estimating `modes` modes: `seq`,
/// `time_s`, `azimuth_rad`, every `b{k}_acc{i}_mps2`, then per blade `b{k}_q{j}_est`,
/// `b{k}_qd{j}_est`, `b{k}_valid` (as `rotorstate estimate` names them).
pub fn columns(blades: usize, sensors: usize, modes: usize) -> Vec<String> {
    let mut names = vec![
        "seq".to_string(),
        Column::Time.name(),
        Column::Azimuth.name(),
    ];
    for blade in 1..=blades {
        for sensor in 1..=sensors {
            names.push(Column::Acceleration { blade, sensor }.name());
        }
    }
    for blade in 1..=blades {
        for mode in 1..=modes {
            for derivative in [Derivative::Position, Derivative::Velocity] {
                names.push(
                    Column::Estimate {
                        blade,
                        mode,
                        derivative,
                    }
                    .name(),
                );
            }
        }
        names.push(Column::Valid { blade }.name());
    }
    names
}

impl FileSink {
    fn start(
        dir: &Path,
        names: Vec<String>,
        rotation: Rotation,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self, RecordIoError> {
        std::fs::create_dir_all(dir).map_err(|error| RecordIoError::Io {
            path: dir.display().to_string(),
            error,
        })?;
        let width = names.len();
        let status = RecordingStatus {
            dir: dir.display().to_string(),
            ..RecordingStatus::default()
        };
        let mut r = FileSink {
            dir: dir.to_path_buf(),
            schema: Schema::new(names),
            metadata,
            writer: None,
            row: vec![0.0; width],
            opened: Instant::now(),
            index: 0,
            rotation,
            status: Arc::new(Mutex::new(status)),
        };
        r.open()?;
        Ok(r)
    }

    fn file_name(&self) -> PathBuf {
        let stamp = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        self.dir
            .join(format!("live-{stamp}-{:04}.parquet", self.index))
    }

    fn open(&mut self) -> Result<(), RecordIoError> {
        let path = self.file_name();
        self.writer = Some(RecordWriter::create(
            &path,
            &self.schema,
            self.metadata.clone(),
        )?);
        self.opened = Instant::now();
        if let Ok(mut s) = self.status.lock() {
            s.file = path.display().to_string();
            s.rows = 0;
        }
        Ok(())
    }

    /// Close the file being written (it appears under its name).
    fn close(&mut self) -> Result<(), RecordIoError> {
        if let Some(w) = self.writer.take() {
            w.finish()?;
            self.index += 1;
            if let Ok(mut s) = self.status.lock() {
                s.files_closed += 1;
            }
        }
        Ok(())
    }

    /// Write one row; rotate when due.
    fn write_row(&mut self, row: &[f64], stats: &Stats) -> Result<(), RecordIoError> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        w.write_row(row)?;
        stats.add(&stats.recorded_rows, 1);
        let rows = w.rows() as u64;
        if let Ok(mut s) = self.status.lock() {
            s.rows = rows;
        }
        let bytes = rows * 8 * row.len() as u64;
        let due = self.rotation.bytes.is_some_and(|b| bytes >= b)
            || self
                .rotation
                .age
                .is_some_and(|a| self.opened.elapsed() >= a);
        if due {
            self.close()?;
            self.open()?;
        }
        Ok(())
    }

    /// Write the blocks of `rows` until the hot path closes the channel, returning each
    /// emptied block to `pool`; then close the file.
    fn run(
        mut self,
        rows: Receiver<Vec<f64>>,
        pool: SyncSender<Vec<f64>>,
        stats: Arc<Stats>,
    ) -> Result<(), RecordIoError> {
        let width = self.row.len();
        while let Ok(mut block) = rows.recv() {
            for row in block.chunks_exact(width) {
                if let Err(e) = self.write_row(row, &stats) {
                    stats.add(&stats.record_errors, 1);
                    return Err(e);
                }
            }
            block.clear();
            let _ = pool.try_send(block);
        }
        self.close()
    }
}

/// Rows per block handed from the hot path to the recorder's thread.
pub const BLOCK_ROWS: usize = 256;
/// Blocks in flight (the recorder's thread may fall this far behind before rows are dropped).
pub const BLOCKS: usize = 64;

/// The recording as the hot path sees it: rows gathered into blocks allocated once and handed
/// to the recorder's thread, which writes the Parquet files, so a row-group flush or a slow
/// disk never stalls estimation; when the thread falls [`BLOCKS`] blocks behind, rows are
/// dropped (counted in `record_dropped_rows`).
pub struct Recorder {
    block: Vec<f64>,
    width: usize,
    rows: Option<SyncSender<Vec<f64>>>,
    pool: Receiver<Vec<f64>>,
    thread: Option<std::thread::JoinHandle<Result<(), RecordIoError>>>,
    status: Arc<Mutex<RecordingStatus>>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("width", &self.width)
            .finish()
    }
}

impl Recorder {
    /// Start recording into `dir` (created if missing; the first file is opened before this
    /// returns), the configuration text and method in every file's metadata.
    pub fn start(
        dir: &Path,
        engine: &Engine,
        rotation: Rotation,
        metadata: BTreeMap<String, String>,
        stats: Arc<Stats>,
    ) -> Result<Self, RecordIoError> {
        let names = columns(engine.blades(), engine.sensors(), engine.modes());
        let width = names.len();
        let sink = FileSink::start(dir, names, rotation, metadata)?;
        let status = sink.status.clone();
        let (rows_tx, rows_rx) = sync_channel(BLOCKS);
        let (pool_tx, pool_rx) = sync_channel(BLOCKS);
        for _ in 0..BLOCKS {
            let _ = pool_tx.try_send(Vec::with_capacity(BLOCK_ROWS * width));
        }
        let thread = std::thread::Builder::new()
            .name("rotorstate-record".into())
            .spawn(move || sink.run(rows_rx, pool_tx, stats))
            .map_err(|error| RecordIoError::Io {
                path: dir.display().to_string(),
                error,
            })?;
        Ok(Recorder {
            block: Vec::with_capacity(BLOCK_ROWS * width),
            width,
            rows: Some(rows_tx),
            pool: pool_rx,
            thread: Some(thread),
            status,
        })
    }

    /// The status shared with the web side.
    pub fn status(&self) -> Arc<Mutex<RecordingStatus>> {
        self.status.clone()
    }

    /// Add the engine's last scan and estimates as a row (allocates nothing); returns false
    /// once the recorder's thread has stopped on an error.
    pub fn write(&mut self, engine: &Engine, stats: &Stats) -> bool {
        let h = engine.header();
        self.block
            .extend_from_slice(&[h.seq as f64, h.time, h.azimuth]);
        self.block.extend_from_slice(engine.accelerations());
        for e in engine.estimates() {
            for (q, qd) in e.position.iter().zip(&e.velocity) {
                self.block.extend_from_slice(&[*q, *qd]);
            }
            self.block.push(f64::from(u8::from(e.valid)));
        }
        if self.block.len() < BLOCK_ROWS * self.width {
            return true;
        }
        self.hand_off(stats)
    }

    fn hand_off(&mut self, stats: &Stats) -> bool {
        let Some(tx) = &self.rows else {
            return false;
        };
        let Ok(next) = self.pool.try_recv() else {
            // The thread is behind: these rows are dropped, the block reused.
            let rows = (self.block.len() / self.width.max(1)) as u64;
            stats.add(&stats.record_dropped_rows, rows);
            self.block.clear();
            return !self.thread.as_ref().is_some_and(|t| t.is_finished());
        };
        let full = std::mem::replace(&mut self.block, next);
        tx.send(full).is_ok()
    }

    /// Hand over the last rows and wait for the thread to close the file (it appears under
    /// its name); the first error of the thread, if any.
    pub fn close(&mut self) -> Result<(), RecordIoError> {
        if let Some(tx) = self.rows.take() {
            if !self.block.is_empty() {
                let _ = tx.send(std::mem::take(&mut self.block));
            }
        }
        match self.thread.take().map(std::thread::JoinHandle::join) {
            Some(Ok(result)) => result,
            _ => Ok(()),
        }
    }
}
