//! [`McapLogger`]: the run log as MCAP, written by a thread of its own.
//!
//! The control loop copies each row (numbers, strings, link poses) into a buffer taken
//! from a preallocated pool and sends it over a bounded channel; the writer thread turns
//! it into JSON messages, compresses them in zstd chunks and gives the buffer back. A step
//! therefore costs a copy and allocates nothing once the pool is warm. When the writer
//! falls behind and the pool is empty, the control loop waits for a buffer rather than
//! lose a row: each wait is counted and reported ([`McapLogger::finish`], the final
//! header's `writer_waits`), so a log is always complete and a slow disk is visible.
//!
//! A chunk is closed and written out on every [`McapLogger::flush`]; a process killed at
//! any moment leaves a file readable up to its last whole chunk (see
//! [`super::LogReader`]).

use super::mcap_layout::{Layout, FRAME_TRANSFORMS_SCHEMA, LOG_SCHEMA, TIME_TOPIC};
use super::{ColumnInfo, ColumnKind, LogError};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError};
use std::thread::JoinHandle;

/// File name of the MCAP log inside a log directory.
pub const MCAP_FILE: &str = "log.mcap";

/// Rows that may wait for the writer thread: 256 steps (3 s of a 12 ms loop).
const POOL_ROWS: usize = 256;

/// Uncompressed size at which the writer closes a chunk between flushes.
const CHUNK_BYTES: u64 = 1024 * 1024;

/// One robot's kinematic tree, for `foxglove.FrameTransforms`: frame names of its bodies
/// and their parents.
#[derive(Debug, Clone)]
pub struct FrameTree {
    /// The robot's name, used as the frame prefix (`pepper/Head`).
    pub robot: String,
    /// Per body: the URDF link that defines its frame (body 0 is the root, in `world`).
    pub bodies: Vec<String>,
    /// Per body: its parent body (ignored for body 0).
    pub parents: Vec<usize>,
    /// Links merged into bodies through fixed joints: name, body, placement in the body
    /// as translation + quaternion (x, y, z, qx, qy, qz, qw); published once, at the
    /// first row.
    pub frames: Vec<(String, usize, [f64; 7])>,
}

impl FrameTree {
    /// The number of bodies, i.e. poses per step.
    pub fn moving(&self) -> usize {
        self.bodies.len()
    }
}

/// One row in flight to the writer thread.
struct Row {
    t: f64,
    numbers: Vec<f64>,
    texts: Vec<String>,
    /// Per body of every tree, in order: pose in its parent (rotation matrix row
    /// by row, then translation); turned into quaternions on the writer thread.
    poses: Vec<[f64; 12]>,
    /// Close the chunk and write it out after this row.
    flush: bool,
}

enum Msg {
    Row(Row),
    Flush,
    /// Writes the final header metadata and the summary, then ends the thread.
    Finish(Value),
}

/// Writes `DIR/log.mcap` from a thread of its own (see the [module docs](self)).
pub struct McapLogger {
    path: PathBuf,
    tx: Option<SyncSender<Msg>>,
    free: Receiver<Row>,
    thread: Option<JoinHandle<Result<(), LogError>>>,
    columns: usize,
    poses: usize,
    waits: u64,
    rows: u64,
}

impl std::fmt::Debug for McapLogger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLogger")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .field("waits", &self.waits)
            .finish()
    }
}

impl McapLogger {
    /// Creates `dir/log.mcap` for these columns (the time column excluded), with the
    /// header `header` (today's `header.json` content) as metadata, `urdfs` (robot name,
    /// URDF text) as attachments and `trees` for the link poses, and starts its writer
    /// thread.
    pub fn create(
        dir: impl AsRef<Path>,
        columns: &[ColumnInfo],
        header: &Value,
        urdfs: &[(String, String)],
        trees: Vec<FrameTree>,
    ) -> Result<Self, LogError> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|e| LogError::io(dir, e))?;
        let path = dir.join(MCAP_FILE);
        let file = File::create(&path).map_err(|e| LogError::io(&path, e))?;
        let mcap_err = {
            let path = path.clone();
            move |e: mcap::McapError| LogError::io(&path, std::io::Error::other(e.to_string()))
        };
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .profile("")
            .library(concat!("tact-framework ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(256 * 1024, file))
            .map_err(&mcap_err)?;
        write_header(&mut w, header).map_err(&mcap_err)?;
        for (robot, urdf) in urdfs {
            w.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: format!("{robot}.urdf"),
                media_type: "application/xml".into(),
                data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
            })
            .map_err(&mcap_err)?;
        }
        let layout = Layout::new(columns);
        let channels = Channels::add(&mut w, &layout, !trees.is_empty()).map_err(&mcap_err)?;
        // The header and attachments reach the disk at once: a run killed before its
        // first flush still leaves a file that names its columns.
        w.flush().map_err(&mcap_err)?;

        let numbers = columns.iter().filter(|c| !c.kind.is_text()).count();
        let texts = columns.len() - numbers;
        let poses: usize = trees.iter().map(FrameTree::moving).sum();
        let (tx, rx) = sync_channel::<Msg>(POOL_ROWS + 2);
        let (free_tx, free) = sync_channel::<Row>(POOL_ROWS);
        for _ in 0..POOL_ROWS {
            let row = Row {
                t: 0.0,
                numbers: vec![f64::NAN; numbers],
                texts: vec![String::new(); texts],
                poses: vec![[0.0; 12]; poses],
                flush: false,
            };
            // The channel holds exactly POOL_ROWS, so this cannot block.
            let _ = free_tx.send(row);
        }
        let writer = WriterThread {
            w,
            path: path.clone(),
            layout,
            channels,
            trees,
            json: Vec::with_capacity(64 * 1024),
            quats: Vec::with_capacity(poses),
            last_states: vec![None; texts],
            rows: 0,
        };
        let thread = std::thread::Builder::new()
            .name("tact-mcap".into())
            .spawn(move || writer.run(rx, free_tx))
            .map_err(|e| LogError::io(&path, e))?;
        Ok(Self {
            path,
            tx: Some(tx),
            free,
            thread: Some(thread),
            columns: numbers,
            poses,
            waits: 0,
            rows: 0,
        })
    }

    /// The MCAP file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows recorded so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// How many times the control loop had to wait for the writer thread.
    pub fn waits(&self) -> u64 {
        self.waits
    }

    /// Queues one row: time `t`, the numeric row, every string column (events empty when
    /// absent) and the poses filled by `poses` (one per body of every tree, in
    /// tree order: rotation matrix row by row, then translation). `flush` closes the
    /// chunk after it.
    pub fn record(
        &mut self,
        t: f64,
        numbers: &[f64],
        texts: &[String],
        poses: impl FnOnce(&mut [[f64; 12]]),
        flush: bool,
    ) -> Result<(), LogError> {
        if numbers.len() != self.columns {
            return Err(LogError::Length {
                what: "McapLogger::record",
                expected: self.columns,
                got: numbers.len(),
            });
        }
        let mut row = match self.free.try_recv() {
            Ok(row) => row,
            Err(TryRecvError::Empty) => {
                self.waits += 1;
                match self.free.recv() {
                    Ok(row) => row,
                    Err(_) => return Err(self.thread_ended()),
                }
            }
            Err(TryRecvError::Disconnected) => return Err(self.thread_ended()),
        };
        row.t = t;
        row.flush = flush;
        row.numbers.copy_from_slice(numbers);
        for (slot, text) in row.texts.iter_mut().zip(texts) {
            slot.clone_from(text);
        }
        debug_assert_eq!(row.poses.len(), self.poses);
        poses(&mut row.poses);
        let sent = self
            .tx
            .as_ref()
            .is_some_and(|tx| tx.send(Msg::Row(row)).is_ok());
        if !sent {
            return Err(self.thread_ended());
        }
        self.rows += 1;
        Ok(())
    }

    /// Closes the current chunk and writes it out (without waiting for the writer).
    pub fn flush(&mut self) -> Result<(), LogError> {
        match &self.tx {
            Some(tx) if tx.send(Msg::Flush).is_ok() => Ok(()),
            _ => Err(self.thread_ended()),
        }
    }

    /// Writes the final header (`header`, to which `writer_waits` is added), the summary,
    /// and waits for the writer thread; returns its first error.
    pub fn finish(mut self, header: Value) -> Result<(), LogError> {
        self.finish_inner(Some(header))
    }

    fn finish_inner(&mut self, header: Option<Value>) -> Result<(), LogError> {
        let Some(tx) = self.tx.take() else {
            return Ok(());
        };
        let mut header = header.unwrap_or(Value::Null);
        if let Value::Object(map) = &mut header {
            map.insert("writer_waits".into(), self.waits.into());
        }
        let _ = tx.send(Msg::Finish(header));
        drop(tx);
        self.join()
    }

    fn join(&mut self) -> Result<(), LogError> {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(LogError::io(
                &self.path,
                std::io::Error::other("the MCAP writer thread panicked"),
            )),
            None => Ok(()),
        }
    }

    /// The writer thread stopped early: its error, read by joining it.
    fn thread_ended(&mut self) -> LogError {
        self.tx = None;
        match self.join() {
            Err(e) => e,
            Ok(()) => LogError::io(
                &self.path,
                std::io::Error::other("the MCAP writer has finished"),
            ),
        }
    }
}

impl Drop for McapLogger {
    fn drop(&mut self) {
        // Errors cannot be reported from drop; `finish` is the way to see them.
        let _ = self.finish_inner(None);
    }
}

/// Writes `header` as the metadata record `tact-header` (key `json`).
fn write_header<W: Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    header: &Value,
) -> Result<(), mcap::McapError> {
    let mut metadata = BTreeMap::new();
    metadata.insert("json".to_string(), header.to_string());
    w.write_metadata(&mcap::records::Metadata {
        name: super::mcap_layout::HEADER_METADATA.into(),
        metadata,
    })
}

/// The channel ids of a log.
struct Channels {
    time: u16,
    numbers: Vec<u16>,
    texts: Vec<u16>,
    log: u16,
    tf: Option<u16>,
}

impl Channels {
    fn add<W: Write + std::io::Seek>(
        w: &mut mcap::Writer<W>,
        layout: &Layout,
        frames: bool,
    ) -> Result<Self, mcap::McapError> {
        let time_schema = w.add_schema(
            "tact.Time",
            "jsonschema",
            br#"{"title":"tact.Time","type":"object","properties":{"t":{"type":"number","description":"controller time (s), exact"}}}"#,
        )?;
        let time = w.add_channel(time_schema, TIME_TOPIC, "json", &BTreeMap::new())?;
        let mut numbers = Vec::new();
        for group in &layout.numbers {
            let schema = w.add_schema(
                &group.schema_name(),
                "jsonschema",
                group.schema().as_bytes(),
            )?;
            numbers.push(w.add_channel(schema, &group.topic, "json", &group.metadata())?);
        }
        let mut texts = Vec::new();
        for text in &layout.texts {
            let schema =
                w.add_schema(&text.schema_name(), "jsonschema", text.schema().as_bytes())?;
            texts.push(w.add_channel(schema, &text.topic, "json", &text.metadata())?);
        }
        let log_schema = w.add_schema("foxglove.Log", "jsonschema", LOG_SCHEMA.as_bytes())?;
        let log = w.add_channel(log_schema, "/events", "json", &BTreeMap::new())?;
        let tf = if frames {
            let s = w.add_schema(
                "foxglove.FrameTransforms",
                "jsonschema",
                FRAME_TRANSFORMS_SCHEMA.as_bytes(),
            )?;
            Some(w.add_channel(s, "/tf", "json", &BTreeMap::new())?)
        } else {
            None
        };
        Ok(Self {
            time,
            numbers,
            texts,
            log,
            tf,
        })
    }
}

struct WriterThread {
    w: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    layout: Layout,
    channels: Channels,
    trees: Vec<FrameTree>,
    json: Vec<u8>,
    /// This row's poses as translation + quaternion.
    quats: Vec<[f64; 7]>,
    /// Per string column: the value last published (states are published on change).
    last_states: Vec<Option<String>>,
    rows: u32,
}

impl WriterThread {
    fn run(mut self, rx: Receiver<Msg>, free: SyncSender<Row>) -> Result<(), LogError> {
        let path = self.path.clone();
        let err = |e: mcap::McapError| LogError::io(&path, std::io::Error::other(e.to_string()));
        while let Ok(msg) = rx.recv() {
            match msg {
                Msg::Row(row) => {
                    self.write_row(&row).map_err(err)?;
                    if row.flush {
                        self.w.flush().map_err(err)?;
                    }
                    // The pool's receiver is gone only once the logger is dropped.
                    let _ = free.send(row);
                }
                Msg::Flush => self.w.flush().map_err(err)?,
                Msg::Finish(header) => {
                    if !header.is_null() {
                        write_header(&mut self.w, &header).map_err(err)?;
                    }
                    break;
                }
            }
        }
        // Reached on Finish, and when the logger is dropped without one.
        self.w.finish().map_err(err)?;
        let mut out = self.w.into_inner();
        out.flush().map_err(|e| LogError::io(&path, e))
    }

    fn write_row(&mut self, row: &Row) -> Result<(), mcap::McapError> {
        let seq = self.rows;
        let time = (row.t.max(0.0) * 1e9).round() as u64;
        let header = |channel_id| mcap::records::MessageHeader {
            channel_id,
            sequence: seq,
            log_time: time,
            publish_time: time,
        };
        for (group, &channel) in self.layout.numbers.iter().zip(&self.channels.numbers) {
            self.json.clear();
            group.write_json(&mut self.json, &row.numbers);
            self.w
                .write_to_known_channel(&header(channel), &self.json)?;
        }
        for (i, (text, &channel)) in self
            .layout
            .texts
            .iter()
            .zip(&self.channels.texts)
            .enumerate()
        {
            let value = &row.texts[text.slot];
            let publish = match text.kind {
                ColumnKind::Event => !value.is_empty(),
                _ => self.last_states[i].as_deref() != Some(value.as_str()),
            };
            if !publish {
                continue;
            }
            self.json.clear();
            self.json.extend_from_slice(b"{\"value\":");
            let _ = serde_json::to_writer(&mut self.json, value);
            self.json.push(b'}');
            self.w
                .write_to_known_channel(&header(channel), &self.json)?;
            if text.kind == ColumnKind::Event {
                self.json.clear();
                super::mcap_layout::write_log_json(&mut self.json, time, &text.name, value);
                self.w
                    .write_to_known_channel(&header(self.channels.log), &self.json)?;
            } else {
                match &mut self.last_states[i] {
                    Some(last) => last.clone_from(value),
                    last => *last = Some(value.clone()),
                }
            }
        }
        if let Some(tf) = self.channels.tf {
            self.quats.clear();
            self.quats.extend(row.poses.iter().map(to_quaternion));
            self.json.clear();
            super::mcap_layout::write_transforms_json(
                &mut self.json,
                time,
                &self.trees,
                &self.quats,
                seq == 0,
            );
            self.w.write_to_known_channel(&header(tf), &self.json)?;
        }
        // Last of the row: a reader counts a row as whole once its time is there.
        self.json.clear();
        self.json.extend_from_slice(b"{\"t\":");
        super::mcap_layout::write_number(&mut self.json, row.t);
        self.json.push(b'}');
        self.w
            .write_to_known_channel(&header(self.channels.time), &self.json)?;
        self.rows += 1;
        Ok(())
    }
}

/// A pose given as rotation matrix (row by row) + translation, as translation + unit
/// quaternion (x, y, z, qx, qy, qz, qw).
pub(crate) fn to_quaternion(p: &[f64; 12]) -> [f64; 7] {
    let m = nalgebra::Matrix3::new(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8]);
    let r = nalgebra::Rotation3::from_matrix_unchecked(m);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
    [p[9], p[10], p[11], q.i, q.j, q.k, q.w]
}
