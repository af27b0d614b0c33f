//! MCAP output that Foxglove opens with no setup, written through the
//! official Foxglove SDK (protobuf messages with their schemas, lz4 chunks):
//!
//! - `/tf` — `foxglove.FrameTransforms`: world → platform and world →
//!   platform_desired, at the record rate;
//! - `/scene` — `foxglove.SceneUpdate`: base, platform, desired platform and
//!   the six legs as cylinders between their joints (red while the
//!   controller is saturated), at the scene rate;
//! - `/state` — `state.State`: every scalar series (errors, leg lengths and
//!   speeds, pressures, currents, forces, flows, power) for the Plot panel,
//!   at the record rate; the tracking error both as it is (desired less
//!   actual pose) and as the controller estimates it (desired less the pose
//!   its law used, `*_est`), so the two plot side by side;
//! - metadata records `parameters` (every parameter and the version) and
//!   `summary` (the metrics, or why the run stopped), as plain text values.
//!
//! Timestamps are simulated time. The file holds no wall-clock time and no
//! random identifier: equal runs give equal bytes.
//!
//! The output-file contract: the file is written to `<path>.partial` and
//! renamed when finished, so the named path never holds a truncated file.
//! A partial name already taken (by another run writing the same output at
//! the same time, by one that was killed, or by a file of the user's) is
//! left alone: the file is written to `<path>.<pid>-<n>.partial` instead.
//! Only a regular file is ever replaced: a path that is a directory, a
//! device, a named pipe or a socket (or a symbolic link to one) is refused
//! before anything is written ([`check_output`], which also refuses the
//! run's input files). A sink that is not finished (an error, a panic
//! unwinding through it) removes its partial file, and so does a failed
//! [`McapSink::finish`]: the path ends with a finished file or with what it
//! held before, never with a `.partial` beside it.

use crate::simulate::Record;
use foxglove::messages::{
    Color, CylinderPrimitive, Duration, FrameTransform, FrameTransforms, LinePrimitive, Point3, Pose, Quaternion,
    SceneEntity, SceneUpdate, Timestamp, Vector3, line_primitive,
};
use foxglove::{Channel, ChannelBuilder, Context, FoxgloveError, McapCompression, McapWriteOptions, McapWriterHandle};
use std::collections::BTreeMap;
use std::fs::{File, FileType, Metadata as FileMetadata, OpenOptions};
use std::io::{BufWriter, ErrorKind, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use stewart_core::math::{Quat, Vec3};
use stewart_core::plant::Plant;

/// Topic names.
pub const TOPIC_TF: &str = "/tf";
pub const TOPIC_SCENE: &str = "/scene";
pub const TOPIC_STATE: &str = "/state";

/// Simulated time `t` [s] in whole nanoseconds (negative times as 0).
fn nanoseconds(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

fn timestamp(t: f64) -> Timestamp {
    let ns = nanoseconds(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn vector(v: &Vec3) -> Vector3 {
    Vector3 { x: v.x, y: v.y, z: v.z }
}

fn point(v: &Vec3) -> Point3 {
    Point3 { x: v.x, y: v.y, z: v.z }
}

fn quaternion(q: &Quat) -> Quaternion {
    Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }
}

fn pose(position: &Vec3, orientation: &Quat) -> Option<Pose> {
    Some(Pose { position: Some(vector(position)), orientation: Some(quaternion(orientation)) })
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

/// The legs' colours: idle, at the extending and at the retracting stall
/// force, and while the controller saturates.
const LEG_IDLE: Color = Color { r: 0.75, g: 0.75, b: 0.75, a: 1.0 };
const LEG_PUSHING: Color = Color { r: 1.0, g: 0.55, b: 0.0, a: 1.0 };
const LEG_PULLING: Color = Color { r: 0.15, g: 0.45, b: 1.0, a: 1.0 };
const LEG_SATURATED: Color = Color { r: 0.9, g: 0.1, b: 0.1, a: 1.0 };

/// Six single-precision numbers, one per leg, written as one packed
/// repeated `float` field: proto3's own encoding of a repeated number, which
/// every protobuf reader accepts. The SDK writes arrays element by element,
/// each with its own tag, which costs a third of the message's encoding.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PerLeg([f32; 6]);

// named in full: the trait in scope would make the derive's calls ambiguous
impl foxglove::protobuf::ProtobufField for PerLeg {
    fn field_type() -> foxglove::prost_types::field_descriptor_proto::Type {
        foxglove::prost_types::field_descriptor_proto::Type::Float
    }

    fn wire_type() -> u32 {
        // length-delimited: the packed form
        2
    }

    fn repeating() -> bool {
        true
    }

    fn write(&self, buf: &mut impl foxglove::bytes::BufMut) {
        foxglove::protobuf::encode_varint(PER_LEG_BYTES as u64, buf);
        for v in self.0 {
            buf.put_f32_le(v);
        }
    }

    fn encoded_len(&self) -> usize {
        foxglove::protobuf::encoded_len_varint(PER_LEG_BYTES as u64) + PER_LEG_BYTES
    }
}

/// The bytes of a [`PerLeg`]'s numbers.
const PER_LEG_BYTES: usize = 6 * std::mem::size_of::<f32>();

/// The time-series message of `/state`. Values are single precision (7
/// significant digits, plenty for plots) to halve the file and the time
/// spent compressing it; the simulation itself is double precision.
#[derive(foxglove::Encode)]
struct State {
    /// simulated time [s]
    t: f64,
    x: f32,
    y: f32,
    z: f32,
    x_des: f32,
    y_des: f32,
    z_des: f32,
    /// position error norm [m]
    position_error: f32,
    /// orientation error angle [rad]
    orientation_error: f32,
    ex: f32,
    ey: f32,
    ez: f32,
    /// orientation error rotation vector [rad]
    erx: f32,
    ery: f32,
    erz: f32,
    leg_length: PerLeg,
    leg_speed: PerLeg,
    /// valve commands [A or V]
    current: PerLeg,
    /// net axial leg forces [N]
    leg_force: PerLeg,
    /// cap-side pressures [Pa]
    p_cap: PerLeg,
    /// rod-side pressures [Pa]
    p_rod: PerLeg,
    /// net flow into the cap chamber [m³/s]
    q_cap: PerLeg,
    /// net flow out of the rod chamber [m³/s]
    q_rod: PerLeg,
    /// supply flow [m³/s]
    supply_flow: f32,
    /// hydraulic power [W]
    power: f32,
    saturated: bool,
    // after the fields above, whose numbers stay as they were
    /// the position error norm as the controller estimates it (from the
    /// pose its law used) [m]
    estimated_position_error: f32,
    /// the orientation error angle as the controller estimates it [rad]
    estimated_orientation_error: f32,
    /// the estimated position error [m]
    ex_est: f32,
    ey_est: f32,
    ez_est: f32,
    /// the estimated orientation error rotation vector [rad]
    erx_est: f32,
    ery_est: f32,
    erz_est: f32,
}

fn single(v: &stewart_core::math::Vec6) -> PerLeg {
    PerLeg(v.map(|x| x as f32).into())
}

/// The first failure of the file, kept as the operating system gave it.
#[derive(Clone)]
struct Failed {
    kind: ErrorKind,
    os: Option<i32>,
    text: String,
}

impl Failed {
    fn error(&self) -> std::io::Error {
        match self.os {
            Some(code) => std::io::Error::from_raw_os_error(code),
            None => std::io::Error::new(self.kind, self.text.clone()),
        }
    }
}

/// The file under the SDK's writer. The SDK reports a failed message write
/// only to its log, so this keeps the first I/O error and fails every later
/// write and seek with it: the sink reports it after the message, and a file
/// that lost bytes can never be finished as if whole.
struct CheckedFile {
    inner: BufWriter<File>,
    failed: Arc<Mutex<Option<Failed>>>,
}

impl CheckedFile {
    fn check(&self) -> std::io::Result<()> {
        match self.failed.lock().ok().and_then(|f| f.clone()) {
            Some(f) => Err(f.error()),
            None => Ok(()),
        }
    }

    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r
            && e.kind() != ErrorKind::Interrupted
            && let Ok(mut slot) = self.failed.lock()
            && slot.is_none()
        {
            *slot = Some(Failed { kind: e.kind(), os: e.raw_os_error(), text: e.to_string() });
        }
        r
    }
}

impl Write for CheckedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.check()?;
        let r = self.inner.write(buf);
        self.keep(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.check()?;
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl Seek for CheckedFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.check()?;
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

/// The run's channels `/tf`, `/scene` and `/state` on one SDK context:
/// every sink of that context (an MCAP file, the live server) receives
/// what they log.
pub struct Topics {
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    state: Channel<State>,
    context: Arc<Context>,
    scene_every: usize,
    records: usize,
    base: [Vec3; 6],
    platform: [Vec3; 6],
    /// `[extending, retracting]` stall forces [N], the ends of the legs' colour scale
    stall_forces: [f64; 2],
}

/// Writes a run as MCAP while it runs: one SDK context per run, so that
/// runs in parallel threads write separate files.
pub struct McapSink {
    // declared before the channels: dropping an unfinished sink finishes the file first
    writer: Option<McapWriterHandle<CheckedFile>>,
    failed: Arc<Mutex<Option<Failed>>>,
    topics: Topics,
    partial: PathBuf,
    path: PathBuf,
    existing: Existing,
}

/// Writing an output file failed. The operating system's error is kept as
/// the source (a full disk is `ErrorKind::StorageFull`, ENOSPC). An output
/// refused because its path already holds a file ([`Existing::Keep`]) has
/// the action "keep" and `ErrorKind::AlreadyExists` (EEXIST), and reads
/// "PATH exists"; if the file was finished when the path was found taken,
/// it is kept under another name, [`OutputError::kept`].
#[derive(Debug, thiserror::Error)]
#[error("{}", self.message())]
pub struct OutputError {
    /// what was being done: "check", "keep" (the path exists and was left
    /// alone), "replace", "create", "write", "finish", "move into place"
    pub action: &'static str,
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
    /// the finished file, kept beside `path` because a file appeared there
    /// while it was written (`<stem>.<n>.<extension>`)
    pub kept: Option<PathBuf>,
}

impl OutputError {
    fn message(&self) -> String {
        if let Some(kept) = &self.kept {
            format!(
                "{} exists (it appeared while the file was written); the finished file is kept as {}",
                self.path.display(),
                kept.display()
            )
        } else if self.already_exists() {
            format!("{} exists", self.path.display())
        } else {
            format!("cannot {} {}: {}", self.action, self.path.display(), self.source)
        }
    }

    /// The output was refused because its path already holds a file and
    /// replacing it was not asked for ([`Existing::Keep`]).
    pub fn already_exists(&self) -> bool {
        self.action == "keep"
    }

    /// The message of a refused output named by `option` (`--out`): "--out:
    /// PATH exists; pass `overwrite` to replace it" for a file already there,
    /// else "--out: " and this error.
    pub fn of_option(&self, option: &str, overwrite: &str) -> String {
        if self.already_exists() {
            format!("{option}: {self}; pass {overwrite} to replace it")
        } else {
            format!("{option}: {self}")
        }
    }

    fn exists(path: &Path) -> Self {
        #[cfg(unix)]
        let source = std::io::Error::from_raw_os_error(libc::EEXIST);
        #[cfg(not(unix))]
        let source = std::io::Error::from(ErrorKind::AlreadyExists);
        Self::new("keep", path, source)
    }

    fn new(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Self { action, path: path.to_path_buf(), source, kept: None }
    }

    /// The same for an error of the SDK's writer: its I/O errors as they
    /// are, anything else (a record the format cannot hold) as
    /// `ErrorKind::Other`.
    fn sdk(action: &'static str, path: &Path, e: FoxgloveError) -> Self {
        let source = match e {
            FoxgloveError::IoError(io) | FoxgloveError::McapError(mcap::McapError::Io(io)) => io,
            other => std::io::Error::other(other),
        };
        Self::new(action, path, source)
    }

    fn closed(path: &Path) -> Self {
        Self::new("write", path, std::io::Error::other("the writer is already closed"))
    }

    /// `path` is `what`, not a regular file, and is left alone. A directory
    /// gets the operating system's own error (EISDIR, as `open` reports it).
    fn not_regular(path: &Path, what: &str, directory: bool) -> Self {
        let source = if directory {
            is_a_directory()
        } else {
            std::io::Error::new(ErrorKind::InvalidInput, format!("it is {what}, not a regular file"))
        };
        Self::new("replace", path, source)
    }
}

#[cfg(unix)]
fn not_a_directory() -> std::io::Error {
    std::io::Error::from_raw_os_error(libc::ENOTDIR)
}

#[cfg(not(unix))]
fn not_a_directory() -> std::io::Error {
    std::io::Error::from(ErrorKind::NotADirectory)
}

#[cfg(unix)]
fn is_a_directory() -> std::io::Error {
    std::io::Error::from_raw_os_error(libc::EISDIR)
}

#[cfg(not(unix))]
fn is_a_directory() -> std::io::Error {
    std::io::Error::new(ErrorKind::IsADirectory, "it is a directory, not a regular file")
}

/// What a file of this type is, unless it is a regular file.
fn special_kind(t: FileType) -> Option<&'static str> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a named pipe (FIFO)");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("a directory")
    } else if t.is_symlink() {
        Some("a symbolic link")
    } else {
        Some("a special file")
    }
}

/// The metadata of what `path` leads to, or `None` if nothing is there; an
/// error if it is not a regular file (a symbolic link is followed and named).
fn existing_target(path: &Path) -> Result<Option<FileMetadata>, OutputError> {
    let target = match std::fs::metadata(path) {
        Ok(m) => m,
        // nothing there (or a dangling link, which the rename replaces)
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(OutputError::new("check", path, e)),
    };
    if target.is_file() && std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        // the move into place would replace the link, not the file it names
        // (`/dev/stdout` with stdout sent to a file is such a link)
        let why = "it is a symbolic link: name the file it points to";
        return Err(OutputError::new("replace", path, std::io::Error::new(ErrorKind::InvalidInput, why)));
    }
    match special_kind(target.file_type()) {
        None => Ok(Some(target)),
        Some(what) => {
            let linked = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
            let what = if linked { format!("a symbolic link to {what}") } else { what.to_string() };
            Err(OutputError::not_regular(path, &what, target.is_dir()))
        }
    }
}

/// Whether two metadata are of the same file (however it is named or linked).
#[cfg(unix)]
fn same_file(a: &FileMetadata, _: &Path, b: &FileMetadata, _: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(_: &FileMetadata, a: &Path, _: &FileMetadata, b: &Path) -> bool {
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(a), Ok(b)) if a == b)
}

/// `<path>.partial`, where a file is written before it is moved to `path`.
fn partial_path(path: &Path) -> PathBuf {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    PathBuf::from(partial)
}

/// Whether an output may replace a file already at its path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Existing {
    /// refuse a path that holds anything but an empty regular file (a file
    /// with data, a symbolic link, even a dangling one): before anything is
    /// written and again when the finished file is moved into place, which
    /// never replaces a file with data that appeared meanwhile. An empty
    /// file holds nothing to lose: it is what a temporary-file helper
    /// (`tempfile.NamedTemporaryFile`, `mkstemp`) creates for the output.
    #[default]
    Keep,
    /// replace a regular file (`--overwrite`, `overwrite=True`)
    Replace,
}

impl Existing {
    /// `Replace` when `overwrite`, else `Keep`.
    pub fn overwrite(overwrite: bool) -> Self {
        if overwrite { Self::Replace } else { Self::Keep }
    }
}

/// Refuse `path` if it holds anything but an empty regular file, unless
/// `existing` is `Replace`.
fn check_absent(path: &Path, existing: Existing) -> Result<(), OutputError> {
    if existing == Existing::Replace {
        return Ok(());
    }
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() && m.len() == 0 => Ok(()),
        Ok(_) => Err(OutputError::exists(path)),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(()),
        Err(e) => Err(OutputError::new("check", path, e)),
    }
}

/// Move the finished `partial` to `path`. With `Keep` the move never
/// replaces a file with data: a hard link fails if `path` exists,
/// atomically; an empty file there, or a file system without hard links,
/// is the check and a rename. A path found taken keeps what it holds, and
/// the finished file is kept too, under the first free name of
/// `<stem>.1.<extension>` … `<stem>.99.<extension>` (or at `partial` when
/// none is free): the error names it ([`OutputError::kept`]).
fn move_into_place(partial: &Path, path: &Path, existing: Existing) -> Result<(), OutputError> {
    if existing == Existing::Keep {
        match std::fs::hard_link(partial, path) {
            Ok(()) => {
                // the file is in place under its name; the extra name goes
                let _ = std::fs::remove_file(partial);
                return Ok(());
            }
            Err(_) => {
                if let Err(mut taken) = check_absent(path, existing) {
                    if taken.already_exists() {
                        taken.kept = Some(keep_beside(partial, path));
                    }
                    return Err(taken);
                }
            }
        }
    }
    std::fs::rename(partial, path).map_err(|e| OutputError::new("move into place", path, e))
}

/// The finished `partial` under the first free name beside `path`, or left
/// where it is; the name it has in the end.
fn keep_beside(partial: &Path, path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_os_string()).unwrap_or_default();
    for n in 1..100 {
        let mut name = stem.clone();
        name.push(format!(".{n}"));
        if let Some(extension) = path.extension() {
            name.push(".");
            name.push(extension);
        }
        let candidate = path.with_file_name(name);
        // a hard link never replaces what is there
        if std::fs::hard_link(partial, &candidate).is_ok() {
            let _ = std::fs::remove_file(partial);
            return candidate;
        }
    }
    partial.to_path_buf()
}

/// `<path>.partial`, created new, once `path` is accepted (a regular file
/// or nothing; nothing with `Keep`). Whatever holds that name already (a
/// run writing the same output at the same time, a killed run's file, a
/// symbolic link, a file of the user's) is not ours to remove or write
/// through: the file is then `<path>.<pid>-<n>.partial`, also created new.
fn create_partial(path: &Path, existing: Existing) -> Result<(File, PathBuf), OutputError> {
    static TAKEN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    existing_target(path)?;
    check_absent(path, existing)?;
    let create = |partial: PathBuf| match OpenOptions::new().write(true).create_new(true).open(&partial) {
        Ok(file) => Ok((file, partial)),
        Err(e) => Err((e, partial)),
    };
    match create(partial_path(path)) {
        Ok(created) => Ok(created),
        Err((e, _)) if e.kind() == ErrorKind::AlreadyExists => {
            let n = TAKEN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let mut unique = path.as_os_str().to_owned();
            unique.push(format!(".{}-{n}.partial", std::process::id()));
            create(PathBuf::from(unique)).map_err(|(e, partial)| OutputError::new("create", &partial, e))
        }
        Err((e, partial)) => Err(OutputError::new("create", &partial, e)),
    }
}

/// Write `bytes` to `path` whole or not at all, by the contract of an MCAP
/// file: `<path>.partial`, flushed and synced, then moved into place
/// (never over a file with [`Existing::Keep`]); on an error the partial
/// file is removed and `path` keeps what it held.
pub fn write_file(path: &Path, bytes: &[u8], existing: Existing) -> Result<(), OutputError> {
    let (mut file, partial) = create_partial(path, existing)?;
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(|e| OutputError::new("write", &partial, e))
        .and_then(|()| {
            drop(file);
            existing_target(path)?;
            move_into_place(&partial, path, existing)
        });
    if written.as_ref().is_err_and(|e| e.kept.is_none()) {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

/// Check, before a run, that `path` may receive an output file: nothing is
/// there yet, or (with [`Existing::Replace`]) a regular file (a symbolic
/// link is followed). A directory, a device, a named pipe or a socket is
/// refused, and so is any of `inputs` (`(what, path)`, e.g. `("the --config
/// file", …)`) at `path` or at its partial file, compared as files (device
/// and inode), not as names; then, with [`Existing::Keep`], anything at
/// `path` ([`OutputError::already_exists`]).
pub fn check_output(path: &Path, inputs: &[(&str, PathBuf)], existing: Existing) -> Result<(), OutputError> {
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
        let why = "it ends with /, so it names a folder, not a file";
        return Err(OutputError::new("check", path, std::io::Error::new(ErrorKind::InvalidInput, why)));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    // the folder as the operating system reports it (ENOENT, ENOTDIR), so
    // that Python raises FileNotFoundError or NotADirectoryError on it
    match std::fs::metadata(folder) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(OutputError::new("use the folder", folder, not_a_directory())),
        Err(e) => return Err(OutputError::new("find the folder", folder, e)),
    }
    let partial = partial_path(path);
    for (candidate, meta) in [(path, existing_target(path)?), (&partial, std::fs::metadata(&partial).ok())] {
        let Some(meta) = meta else { continue };
        for (what, input) in inputs {
            if std::fs::metadata(input).is_ok_and(|m| same_file(&m, input, &meta, candidate)) {
                let why = format!("it is {what}, an input of the run");
                return Err(OutputError::new("replace", candidate, std::io::Error::new(ErrorKind::InvalidInput, why)));
            }
        }
    }
    check_absent(path, existing)
}

impl McapSink {
    /// Open `<path>.partial` for writing. `scene_every`: one scene message
    /// per this many records. A `path` that is not a regular file is
    /// refused, and so is any file there with [`Existing::Keep`]
    /// ([`check_output`] without inputs); the partial file is created new,
    /// replacing only a regular file left by an earlier run.
    pub fn create(path: &Path, plant: &Plant, scene_every: usize, existing: Existing) -> Result<Self, OutputError> {
        Self::create_in(path, plant, scene_every, existing, Context::new())
    }

    /// The same on `context`, whose other sinks (the live server) receive
    /// the same messages.
    pub fn create_in(
        path: &Path,
        plant: &Plant,
        scene_every: usize,
        existing: Existing,
        context: Arc<Context>,
    ) -> Result<Self, OutputError> {
        let (file, partial) = create_partial(path, existing)?;
        let failed = Arc::new(Mutex::new(None));
        let file = CheckedFile { inner: BufWriter::new(file), failed: failed.clone() };
        // the SDK names itself in the header; this puts stewart's name first
        foxglove::library_version::set_library_identifier_prefix(concat!("stewart/", env!("CARGO_PKG_VERSION")));
        let options = McapWriteOptions::new()
            // lz4: the chunks are compressed while the loop runs; zstd at its
            // fastest level cost about 1.6 times the instructions for a file
            // only 2 % smaller (BENCHMARKS.md)
            .compression(Some(McapCompression::Lz4));
        let writer = match context.mcap_writer_with_options(options).create(file) {
            Ok(w) => w,
            Err(e) => {
                let _ = std::fs::remove_file(&partial);
                return Err(OutputError::sdk("write", &partial, e));
            }
        };
        // from here on, an early return drops the sink, which removes the partial file
        Ok(Self {
            writer: Some(writer),
            failed,
            topics: Topics::new(plant, scene_every, context),
            partial,
            path: path.to_path_buf(),
            existing,
        })
    }

    /// The SDK context the file's channels are on.
    pub fn context(&self) -> &Arc<Context> {
        &self.topics.context
    }

    /// The first failure of the file, if any, as an error of `action`.
    fn check(&self, action: &'static str) -> Result<(), OutputError> {
        match self.failed.lock().ok().and_then(|f| f.clone()) {
            Some(f) => Err(OutputError::new(action, &self.partial, f.error())),
            None => Ok(()),
        }
    }

    /// A metadata record (e.g. `parameters`).
    pub fn metadata(&mut self, name: &str, values: BTreeMap<String, String>) -> Result<(), OutputError> {
        let w = self.writer.as_ref().ok_or_else(|| OutputError::closed(&self.partial))?;
        w.write_metadata(name, values).map_err(|e| OutputError::sdk("write", &self.partial, e))?;
        self.check("write")
    }

    /// Write one record (and a scene every `scene_every` records).
    pub fn write(&mut self, r: &Record) -> Result<(), OutputError> {
        if self.writer.is_none() {
            return Err(OutputError::closed(&self.partial));
        }
        self.topics.log(r);
        self.check("write")
    }
}

impl Topics {
    /// The channels of `plant`'s runs on `context`. `scene_every`: one
    /// scene message per this many records.
    pub fn new(plant: &Plant, scene_every: usize, context: Arc<Context>) -> Self {
        let geometry = plant.geometry();
        let actuator = plant.ideal_actuator();
        Self {
            tf: ChannelBuilder::new(TOPIC_TF).context(&context).build(),
            scene: ChannelBuilder::new(TOPIC_SCENE).context(&context).build(),
            state: ChannelBuilder::new(TOPIC_STATE).context(&context).build(),
            context,
            scene_every: scene_every.max(1),
            records: 0,
            base: *geometry.base_joints(),
            platform: *geometry.platform_joints(),
            stall_forces: [actuator.stall_extend, actuator.stall_retract],
        }
    }

    /// Log one record (and a scene every `scene_every` records) to every
    /// sink of the context.
    pub fn log(&mut self, r: &Record) {
        let ns = nanoseconds(r.time);
        let transform = |child: &str, p: &stewart_core::Pose| FrameTransform {
            timestamp: Some(timestamp(r.time)),
            parent_frame_id: "world".into(),
            child_frame_id: child.into(),
            translation: Some(vector(&p.position)),
            rotation: Some(quaternion(&p.orientation)),
        };
        let tf = FrameTransforms {
            transforms: vec![transform("platform", &r.pose), transform("platform_desired", &r.desired)],
        };
        self.tf.log_with_time(&tf, ns);

        let msg = State {
            t: r.time,
            x: r.pose.position.x as f32,
            y: r.pose.position.y as f32,
            z: r.pose.position.z as f32,
            x_des: r.desired.position.x as f32,
            y_des: r.desired.position.y as f32,
            z_des: r.desired.position.z as f32,
            position_error: r.position_error.norm() as f32,
            orientation_error: r.orientation_error.norm() as f32,
            ex: r.position_error.x as f32,
            ey: r.position_error.y as f32,
            ez: r.position_error.z as f32,
            erx: r.orientation_error.x as f32,
            ery: r.orientation_error.y as f32,
            erz: r.orientation_error.z as f32,
            leg_length: single(&r.leg_lengths),
            leg_speed: single(&r.leg_speeds),
            current: single(&r.currents),
            leg_force: single(&r.leg_forces),
            p_cap: PerLeg(r.pressures.map(|p| p[0] as f32)),
            p_rod: PerLeg(r.pressures.map(|p| p[1] as f32)),
            q_cap: PerLeg(r.valve_flows.map(|q| q[0] as f32)),
            q_rod: PerLeg(r.valve_flows.map(|q| q[1] as f32)),
            supply_flow: r.supply_flow as f32,
            power: r.power as f32,
            saturated: r.saturated,
            estimated_position_error: r.estimated_position_error.norm() as f32,
            estimated_orientation_error: r.estimated_orientation_error.norm() as f32,
            ex_est: r.estimated_position_error.x as f32,
            ey_est: r.estimated_position_error.y as f32,
            ez_est: r.estimated_position_error.z as f32,
            erx_est: r.estimated_orientation_error.x as f32,
            ery_est: r.estimated_orientation_error.y as f32,
            erz_est: r.estimated_orientation_error.z as f32,
        };
        self.state.log_with_time(&msg, ns);

        if self.records.is_multiple_of(self.scene_every) {
            self.scene.log_with_time(&self.scene(r), ns);
        }
        self.records += 1;
    }

    /// A leg's colour: grey without force, shading to orange as it pushes
    /// towards the extending stall force and to blue as it pulls towards
    /// the retracting one; red while the controller is saturated.
    fn leg_color(&self, force: f64, saturated: bool) -> Color {
        if saturated {
            return LEG_SATURATED;
        }
        let (towards, share) = if force >= 0.0 {
            (LEG_PUSHING, force / self.stall_forces[0])
        } else {
            (LEG_PULLING, force / self.stall_forces[1])
        };
        // NaN (a force that is not a number) shows as the idle colour
        let s = if share.is_nan() { 0.0 } else { share.clamp(0.0, 1.0) };
        let mix = |a: f64, b: f64| a + s * (b - a);
        Color { r: mix(LEG_IDLE.r, towards.r), g: mix(LEG_IDLE.g, towards.g), b: mix(LEG_IDLE.b, towards.b), a: 1.0 }
    }

    fn scene(&self, r: &Record) -> SceneUpdate {
        let identity = || pose(&Vec3::zeros(), &Quat::identity());
        let hexagon = |joints: &[Vec3; 6], color: Option<Color>, thickness: f64| LinePrimitive {
            r#type: line_primitive::Type::LineLoop as i32,
            pose: identity(),
            thickness,
            scale_invariant: false,
            points: joints.iter().map(point).collect(),
            color,
            colors: vec![],
            indices: vec![],
        };
        let entity =
            |id: &str, frame: &str, lines: Vec<LinePrimitive>, cylinders: Vec<CylinderPrimitive>| SceneEntity {
                timestamp: Some(timestamp(r.time)),
                frame_id: frame.into(),
                id: id.into(),
                // 0: until replaced by the next scene
                lifetime: Some(Duration::new(0, 0)),
                // follow the platform frames of /tf
                frame_locked: frame != "world",
                cylinders,
                lines,
                ..SceneEntity::default()
            };
        let legs = (0..6)
            .map(|i| {
                let a = self.base[i];
                let b = r.pose.position + r.pose.orientation * self.platform[i];
                let d = b - a;
                let q = Quat::rotation_between(&Vec3::z(), &d).unwrap_or_else(Quat::identity);
                CylinderPrimitive {
                    pose: pose(&(0.5 * (a + b)), &q),
                    size: Some(Vector3 { x: 0.04, y: 0.04, z: d.norm() }),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: Some(self.leg_color(r.leg_forces[i], r.saturated)),
                }
            })
            .collect();
        SceneUpdate {
            deletions: vec![],
            entities: vec![
                entity("base", "world", vec![hexagon(&self.base, color(0.6, 0.6, 0.6, 1.0), 0.02)], vec![]),
                entity("platform", "platform", vec![hexagon(&self.platform, color(0.2, 0.5, 1.0, 1.0), 0.02)], vec![]),
                entity(
                    "platform_desired",
                    "platform_desired",
                    vec![hexagon(&self.platform, color(0.2, 0.9, 0.3, 0.5), 0.01)],
                    vec![],
                ),
                entity("legs", "world", vec![], legs),
            ],
        }
    }
}

impl McapSink {
    /// Finish the file (summary and footer) and move it to its name.
    /// The buffered bytes are flushed and synced before the rename, so that
    /// an error (a full disk) is reported rather than lost in a destructor.
    /// On an error the partial file is removed and `path` keeps what it
    /// held; a finished file whose path was taken meanwhile is kept under
    /// the name the error gives ([`OutputError::kept`]).
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        let w = self.writer.take().ok_or_else(|| OutputError::closed(&self.partial))?;
        let done = self.finish_writer(w);
        if done.as_ref().is_err_and(|e| e.kept.is_none()) {
            let _ = std::fs::remove_file(&self.partial);
        }
        done.map(|()| self.path.clone())
    }

    fn finish_writer(&self, w: McapWriterHandle<CheckedFile>) -> Result<(), OutputError> {
        self.check("write")?;
        let file = w.close().map_err(|e| OutputError::sdk("finish", &self.partial, e))?;
        self.check("finish")?;
        let file = file.inner.into_inner().map_err(|e| OutputError::new("finish", &self.partial, e.into_error()))?;
        file.sync_all().map_err(|e| OutputError::new("finish", &self.partial, e))?;
        // the target may have changed during the run; the rename must not replace a non-file
        existing_target(&self.path)?;
        move_into_place(&self.partial, &self.path, self.existing)
    }
}

impl Drop for McapSink {
    /// A sink dropped unfinished (an error or a panic on the way) removes its partial file.
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            drop(w);
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::ErrorKind;

    #[test]
    fn a_failed_create_keeps_the_os_error_and_names_the_partial_file() {
        let dir = std::env::temp_dir().join(format!("stewart-mcap-missing-{}", std::process::id()));
        let path = dir.join("missing").join("run.mcap");
        let Err(e) = McapSink::create(&path, &Plant::davliakos2008(), 1, Existing::Keep) else {
            panic!("created in a missing folder")
        };
        assert_eq!(e.source.kind(), ErrorKind::NotFound);
        assert_eq!(e.source.raw_os_error(), Some(2), "ENOENT from the OS, not a rebuilt error");
        assert_eq!(e.path, dir.join("missing").join("run.mcap.partial"));
        assert!(e.to_string().starts_with("cannot create "), "{e}");
    }

    #[test]
    fn writer_errors_keep_their_io_kind() {
        let full = std::io::Error::from(ErrorKind::StorageFull);
        let e = OutputError::sdk("write", Path::new("x"), FoxgloveError::McapError(mcap::McapError::Io(full)));
        assert_eq!(e.source.kind(), ErrorKind::StorageFull);
        let io = OutputError::sdk("write", Path::new("x"), FoxgloveError::IoError(ErrorKind::PermissionDenied.into()));
        assert_eq!(io.source.kind(), ErrorKind::PermissionDenied);
        let other = OutputError::sdk("write", Path::new("x"), FoxgloveError::SinkClosed);
        assert_eq!(other.source.kind(), ErrorKind::Other);
    }

    /// A sink whose file is replaced by /dev/full, which accepts the open
    /// and fails every write with ENOSPC.
    #[cfg(target_os = "linux")]
    fn sink_on_a_full_disk(dir: &Path) -> McapSink {
        std::fs::create_dir_all(dir).unwrap();
        let mut sink = McapSink::create(&dir.join("run.mcap"), &Plant::davliakos2008(), 1, Existing::Keep).unwrap();
        drop(sink.writer.take());
        let full = File::options().write(true).open("/dev/full").expect("/dev/full exists on Linux");
        let file = CheckedFile { inner: BufWriter::new(full), failed: sink.failed.clone() };
        sink.writer = Some(sink.topics.context.mcap_writer().create(file).unwrap());
        sink
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_on_finish_is_reported_not_lost() {
        let dir = std::env::temp_dir().join(format!("stewart-mcap-full-{}", std::process::id()));
        let sink = sink_on_a_full_disk(&dir);
        let e = sink.finish().expect_err("a write to /dev/full fails");
        assert_eq!(e.source.kind(), ErrorKind::StorageFull, "{e}");
        assert_eq!(e.action, "finish");
        assert!(!dir.join("run.mcap").exists(), "nothing is moved into place after a failed finish");
        assert!(!dir.join("run.mcap.partial").exists(), "the partial file is removed after a failed finish");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_during_the_run_is_reported_at_the_record() {
        // the SDK logs a failed message write and carries on; the sink must not
        let dir = std::env::temp_dir().join(format!("stewart-mcap-full-run-{}", std::process::id()));
        let mut sink = sink_on_a_full_disk(&dir);
        let config = crate::config::RunConfig { duration: 0.01, ..Default::default() };
        let mut setup = config.build().unwrap();
        setup.options.keep_records = true;
        let outcome = crate::run::run_setup(&config, setup, None, None, &mut |_| {}).unwrap();
        let record = outcome.run.records[0];
        // the first chunk (1 MiB of messages) reaches the file within a few thousand records
        let failed = (0..100_000).find_map(|_| sink.write(&record).err()).expect("a write to /dev/full fails");
        assert_eq!(failed.source.kind(), ErrorKind::StorageFull, "{failed}");
        assert_eq!(failed.action, "write");
        assert!(sink.finish().is_err(), "a file that lost bytes is never finished");
        assert!(!dir.join("run.mcap").exists() && !dir.join("run.mcap.partial").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_partial_name_taken_by_a_symlink_is_neither_written_through_nor_removed() {
        let dir = std::env::temp_dir().join(format!("stewart-mcap-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("victim.txt"), "keep me").unwrap();
        std::os::unix::fs::symlink("victim.txt", dir.join("run.mcap.partial")).unwrap();
        let sink = McapSink::create(&dir.join("run.mcap"), &Plant::davliakos2008(), 1, Existing::Keep).unwrap();
        assert_ne!(sink.partial, dir.join("run.mcap.partial"));
        sink.finish().unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("victim.txt")).unwrap(), "keep me");
        assert!(std::fs::symlink_metadata(dir.join("run.mcap.partial")).unwrap().file_type().is_symlink());
        assert!(mcap::Summary::read(&std::fs::read(dir.join("run.mcap")).unwrap()).unwrap().is_some());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Two outputs to one path at once (two runs in one folder, the default
    /// `--out`): each writes its own partial file, neither removes the
    /// other's, and the path ends with a whole file from one of them.
    #[test]
    fn two_writers_of_one_path_keep_their_own_partial_files() {
        let dir = std::env::temp_dir().join(format!("stewart-mcap-two-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("run.mcap.partial"), "the user's own notes").unwrap();
        let plant = Plant::davliakos2008();
        let a = McapSink::create(&dir.join("run.mcap"), &plant, 1, Existing::Keep).unwrap();
        let b = McapSink::create(&dir.join("run.mcap"), &plant, 1, Existing::Keep).unwrap();
        assert!(a.partial != b.partial && a.partial.exists() && b.partial.exists());
        a.finish().unwrap();
        // the second finds the path taken: it keeps that file, and its own beside it
        let e = b.finish().unwrap_err();
        assert!(e.already_exists(), "{e}");
        assert_eq!(e.kept.as_deref(), Some(dir.join("run.1.mcap").as_path()), "{e}");
        let kept_as = format!("the finished file is kept as {}", dir.join("run.1.mcap").display());
        assert!(e.to_string().ends_with(&kept_as), "{e}");
        for name in ["run.mcap", "run.1.mcap"] {
            assert!(mcap::Summary::read(&std::fs::read(dir.join(name)).unwrap()).unwrap().is_some(), "{name}");
        }
        assert_eq!(std::fs::read_to_string(dir.join("run.mcap.partial")).unwrap(), "the user's own notes");
        let mut names: Vec<String> =
            std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        assert_eq!(names, ["run.1.mcap", "run.mcap", "run.mcap.partial"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
