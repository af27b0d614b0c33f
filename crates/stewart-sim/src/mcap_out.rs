//! MCAP output that Foxglove opens with no setup (JSON messages with JSON
//! schemas, zstd chunks):
//!
//! - `/tf` — `foxglove.FrameTransforms`: world → platform and world →
//!   platform_desired, at the record rate;
//! - `/scene` — `foxglove.SceneUpdate`: base, platform, desired platform and
//!   the six legs, at the scene rate;
//! - `/state` — `stewart.State`: a flat object of every scalar series
//!   (errors, leg lengths and speeds, pressures, currents, forces, flows,
//!   power) for the Plot panel, at the record rate;
//! - a metadata record `parameters` with every parameter and the version.
//!
//! Timestamps are simulated time.
//!
//! The output-file contract: the file is written to `<path>.partial` and
//! renamed when finished, so the named path never holds a truncated file.
//! Only a regular file is ever replaced: a path that is a directory, a
//! device, a named pipe or a socket (or a symbolic link to one) is refused
//! before anything is written ([`check_output`], which also refuses the
//! run's input files). A sink that is not finished (an error, a panic
//! unwinding through it) removes its partial file, and so does a failed
//! [`McapSink::finish`]: the path ends with a finished file or with what it
//! held before, never with a `.partial` beside it.

use crate::simulate::Record;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, McapError, WriteOptions, Writer};
use serde::Serialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::fs::{File, FileType, Metadata as FileMetadata, OpenOptions};
use std::io::{BufWriter, ErrorKind};
use std::path::{Path, PathBuf};
use stewart_core::kinematics::Geometry;
use stewart_core::math::{Quat, Vec3};

/// Topic names.
pub const TOPIC_TF: &str = "/tf";
pub const TOPIC_SCENE: &str = "/scene";
pub const TOPIC_STATE: &str = "/state";

#[derive(Serialize)]
struct Time {
    sec: u32,
    nsec: u32,
}

fn time(t: f64) -> Time {
    let ns = (t * 1e9).round().max(0.0) as u64;
    Time { sec: (ns / 1_000_000_000) as u32, nsec: (ns % 1_000_000_000) as u32 }
}

#[derive(Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct Xyzw {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

fn xyz(v: &Vec3) -> Xyz {
    Xyz { x: v.x, y: v.y, z: v.z }
}

fn xyzw(q: &Quat) -> Xyzw {
    Xyzw { x: q.i, y: q.j, z: q.k, w: q.w }
}

#[derive(Serialize)]
struct FrameTransform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Xyz,
    rotation: Xyzw,
}

#[derive(Serialize)]
struct FrameTransforms<'a> {
    transforms: [FrameTransform<'a>; 2],
}

/// The flat time-series message. Values are single precision (7
/// significant digits, plenty for plots) to halve the file and the time
/// spent compressing it; the simulation itself is double precision.
#[derive(Serialize)]
struct StateMsg {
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
    leg_length: [f32; 6],
    leg_speed: [f32; 6],
    /// valve commands [A or V]
    current: [f32; 6],
    /// net axial leg forces [N]
    leg_force: [f32; 6],
    /// cap-side pressures [Pa]
    p_cap: [f32; 6],
    /// rod-side pressures [Pa]
    p_rod: [f32; 6],
    /// net flow into the cap chamber [m³/s]
    q_cap: [f32; 6],
    /// net flow out of the rod chamber [m³/s]
    q_rod: [f32; 6],
    /// supply flow [m³/s]
    supply_flow: f32,
    /// hydraulic power [W]
    power: f32,
    saturated: bool,
}

#[derive(Serialize)]
struct Rgba {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

#[derive(Serialize)]
struct Pose {
    position: Xyz,
    orientation: Xyzw,
}

fn identity_pose() -> Pose {
    Pose { position: Xyz { x: 0.0, y: 0.0, z: 0.0 }, orientation: Xyzw { x: 0.0, y: 0.0, z: 0.0, w: 1.0 } }
}

#[derive(Serialize)]
struct LinePrimitive {
    r#type: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Xyz>,
    color: Rgba,
    colors: [Rgba; 0],
    indices: [u32; 0],
}

#[derive(Serialize)]
struct CylinderPrimitive {
    pose: Pose,
    size: Xyz,
    bottom_scale: f64,
    top_scale: f64,
    color: Rgba,
}

#[derive(Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Time,
    frame_locked: bool,
    metadata: [u8; 0],
    arrows: [u8; 0],
    cubes: [u8; 0],
    spheres: [u8; 0],
    cylinders: Vec<CylinderPrimitive>,
    lines: Vec<LinePrimitive>,
    triangles: [u8; 0],
    texts: [u8; 0],
    models: [u8; 0],
}

#[derive(Serialize)]
struct SceneUpdate {
    deletions: [u8; 0],
    entities: [SceneEntity; 4],
}

fn arr(v: &stewart_core::math::Vec6) -> [f32; 6] {
    v.map(|x| x as f32).into()
}

const FRAME_TRANSFORMS_SCHEMA: &str = r#"{"title":"foxglove.FrameTransforms","type":"object","properties":{"transforms":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}}}}"#;

fn vec3_schema() -> serde_json::Value {
    json!({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}})
}

fn scene_schema() -> String {
    let time = json!({"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}});
    let quat = json!({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}});
    let color = json!({"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}});
    let pose = json!({"type":"object","properties":{"position":vec3_schema(),"orientation":quat}});
    let line = json!({"type":"object","properties":{
        "type":{"type":"integer"},"pose":pose,"thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},
        "points":{"type":"array","items":vec3_schema()},"color":color,"colors":{"type":"array","items":color},
        "indices":{"type":"array","items":{"type":"integer"}}}});
    let cylinder = json!({"type":"object","properties":{"pose":pose,"size":vec3_schema(),
        "bottom_scale":{"type":"number"},"top_scale":{"type":"number"},"color":color}});
    let entity = json!({"type":"object","properties":{
        "timestamp":time,"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":time,
        "frame_locked":{"type":"boolean"},
        "metadata":{"type":"array","items":{"type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}}}},
        "arrows":{"type":"array"},"cubes":{"type":"array"},"spheres":{"type":"array"},
        "cylinders":{"type":"array","items":cylinder},"lines":{"type":"array","items":line},
        "triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}});
    json!({"title":"foxglove.SceneUpdate","type":"object","properties":{
        "deletions":{"type":"array","items":{"type":"object","properties":{"timestamp":time,"type":{"type":"integer"},"id":{"type":"string"}}}},
        "entities":{"type":"array","items":entity}}})
    .to_string()
}

fn state_schema() -> String {
    let num = json!({"type":"number"});
    let six = json!({"type":"array","items":{"type":"number"},"minItems":6,"maxItems":6});
    let mut props = serde_json::Map::new();
    for k in [
        "t",
        "x",
        "y",
        "z",
        "x_des",
        "y_des",
        "z_des",
        "position_error",
        "orientation_error",
        "ex",
        "ey",
        "ez",
        "erx",
        "ery",
        "erz",
        "supply_flow",
        "power",
    ] {
        props.insert(k.into(), num.clone());
    }
    for k in ["leg_length", "leg_speed", "current", "leg_force", "p_cap", "p_rod", "q_cap", "q_rod"] {
        props.insert(k.into(), six.clone());
    }
    props.insert("saturated".into(), json!({"type":"boolean"}));
    json!({"title":"stewart.State","type":"object","properties":props}).to_string()
}

/// Writes a run as MCAP while it runs.
pub struct McapSink {
    writer: Option<Writer<BufWriter<File>>>,
    partial: PathBuf,
    path: PathBuf,
    tf: u16,
    scene: u16,
    state: u16,
    sequence: u32,
    scene_every: usize,
    records: usize,
    base: [Vec3; 6],
    platform: [Vec3; 6],
    buf: Vec<u8>,
}

/// Writing an output file failed. The operating system's error is kept as
/// the source (a full disk is `ErrorKind::StorageFull`, ENOSPC).
#[derive(Debug, thiserror::Error)]
#[error("cannot {action} {}: {source}", path.display())]
pub struct OutputError {
    /// what was being done: "check", "replace", "create", "write",
    /// "finish", "move into place"
    pub action: &'static str,
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl OutputError {
    fn new(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Self { action, path: path.to_path_buf(), source }
    }

    /// The same for an error of the MCAP writer: its I/O errors as they are,
    /// anything else (a record the format cannot hold) as `ErrorKind::Other`.
    fn mcap(action: &'static str, path: &Path, e: McapError) -> Self {
        let source = match e {
            McapError::Io(io) => io,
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

/// Check, before a run, that `path` may receive an output file: nothing is
/// there yet, or a regular file (a symbolic link is followed). A directory,
/// a device, a named pipe or a socket is refused, and so is any of `inputs`
/// (`(what, path)`, e.g. `("the --config file", …)`) at `path` or at its
/// partial file, compared as files (device and inode), not as names.
pub fn check_output(path: &Path, inputs: &[(&str, PathBuf)]) -> Result<(), OutputError> {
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
    Ok(())
}

impl McapSink {
    /// Open `<path>.partial` for writing. `scene_every`: one scene message
    /// per this many records. A `path` that is not a regular file is
    /// refused ([`check_output`] without inputs); the partial file is
    /// created new, replacing only a regular file left by an earlier run.
    pub fn create(path: &Path, geometry: &Geometry, scene_every: usize) -> Result<Self, OutputError> {
        existing_target(path)?;
        let partial = partial_path(path);
        // never write through a link or into anything else found there
        if let Ok(m) = std::fs::symlink_metadata(&partial) {
            match special_kind(m.file_type()) {
                None => std::fs::remove_file(&partial).map_err(|e| OutputError::new("replace", &partial, e))?,
                Some(what) => return Err(OutputError::not_regular(&partial, what, m.is_dir())),
            }
        }
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&partial)
            .map_err(|e| OutputError::new("create", &partial, e))?;
        let w = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            // zstd's fastest level: the file is written while the loop runs
            .compression_level(1)
            .library(concat!("stewart ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file));
        let w = match w {
            Ok(w) => w,
            Err(e) => {
                let _ = std::fs::remove_file(&partial);
                return Err(OutputError::mcap("write", &partial, e));
            }
        };
        // from here on, an early return drops the sink, which removes the partial file
        let mut sink = Self {
            writer: Some(w),
            partial,
            path: path.to_path_buf(),
            tf: 0,
            scene: 0,
            state: 0,
            sequence: 0,
            scene_every: scene_every.max(1),
            records: 0,
            base: *geometry.base_joints(),
            platform: *geometry.platform_joints(),
            buf: Vec::with_capacity(4096),
        };
        let io_err = |e| OutputError::mcap("write", &sink.partial, e);
        let w = sink.writer.as_mut().ok_or_else(|| OutputError::closed(&sink.partial))?;
        let tf_s = w
            .add_schema("foxglove.FrameTransforms", "jsonschema", FRAME_TRANSFORMS_SCHEMA.as_bytes())
            .map_err(io_err)?;
        let sc_s = w.add_schema("foxglove.SceneUpdate", "jsonschema", scene_schema().as_bytes()).map_err(io_err)?;
        let st_s = w.add_schema("stewart.State", "jsonschema", state_schema().as_bytes()).map_err(io_err)?;
        let meta = BTreeMap::new();
        let tf = w.add_channel(tf_s, TOPIC_TF, "json", &meta).map_err(io_err)?;
        let scene = w.add_channel(sc_s, TOPIC_SCENE, "json", &meta).map_err(io_err)?;
        let state = w.add_channel(st_s, TOPIC_STATE, "json", &meta).map_err(io_err)?;
        (sink.tf, sink.scene, sink.state) = (tf, scene, state);
        Ok(sink)
    }

    /// A metadata record (e.g. `parameters`).
    pub fn metadata(&mut self, name: &str, values: BTreeMap<String, String>) -> Result<(), OutputError> {
        let w = self.writer.as_mut().ok_or_else(|| OutputError::closed(&self.partial))?;
        w.write_metadata(&Metadata { name: name.into(), metadata: values })
            .map_err(|e| OutputError::mcap("write", &self.partial, e))
    }

    /// One message on `channel` at simulated time `t`, as JSON.
    fn put(&mut self, channel: u16, t: f64, message: &impl Serialize) -> Result<(), OutputError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message)
            .map_err(|e| OutputError::new("write", &self.partial, std::io::Error::other(e)))?;
        let ns = (t * 1e9).round().max(0.0) as u64;
        let w = self.writer.as_mut().ok_or_else(|| OutputError::closed(&self.partial))?;
        w.write_to_known_channel(
            &MessageHeader { channel_id: channel, sequence: self.sequence, log_time: ns, publish_time: ns },
            &self.buf,
        )
        .map_err(|e| OutputError::mcap("write", &self.partial, e))?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }

    /// Write one record (and a scene every `scene_every` records).
    pub fn write(&mut self, r: &Record) -> Result<(), OutputError> {
        let tf = FrameTransforms {
            transforms: [
                FrameTransform {
                    timestamp: time(r.time),
                    parent_frame_id: "world",
                    child_frame_id: "platform",
                    translation: xyz(&r.pose.position),
                    rotation: xyzw(&r.pose.orientation),
                },
                FrameTransform {
                    timestamp: time(r.time),
                    parent_frame_id: "world",
                    child_frame_id: "platform_desired",
                    translation: xyz(&r.desired.position),
                    rotation: xyzw(&r.desired.orientation),
                },
            ],
        };
        self.put(self.tf, r.time, &tf)?;

        let msg = StateMsg {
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
            leg_length: arr(&r.leg_lengths),
            leg_speed: arr(&r.leg_speeds),
            current: arr(&r.currents),
            leg_force: arr(&r.leg_forces),
            p_cap: r.pressures.map(|p| p[0] as f32),
            p_rod: r.pressures.map(|p| p[1] as f32),
            q_cap: r.valve_flows.map(|q| q[0] as f32),
            q_rod: r.valve_flows.map(|q| q[1] as f32),
            supply_flow: r.supply_flow as f32,
            power: r.power as f32,
            saturated: r.saturated,
        };
        self.put(self.state, r.time, &msg)?;

        if self.records.is_multiple_of(self.scene_every) {
            let scene = self.scene(r);
            self.put(self.scene, r.time, &scene)?;
        }
        self.records += 1;
        Ok(())
    }

    fn scene(&self, r: &Record) -> SceneUpdate {
        let ts = time(r.time);
        let ts = || Time { sec: ts.sec, nsec: ts.nsec };
        let hexagon = |joints: &[Vec3; 6]| joints.iter().map(xyz).collect::<Vec<_>>();
        let line_loop = |points: Vec<Xyz>, color: Rgba, thickness: f64| LinePrimitive {
            r#type: 1,
            pose: identity_pose(),
            thickness,
            scale_invariant: false,
            points,
            color,
            colors: [],
            indices: [],
        };
        let entity =
            |id: &'static str, frame: &'static str, lines: Vec<LinePrimitive>, cylinders: Vec<CylinderPrimitive>| {
                SceneEntity {
                    timestamp: ts(),
                    frame_id: frame,
                    id,
                    lifetime: Time { sec: 0, nsec: 0 },
                    // follow the platform frames of /tf
                    frame_locked: frame != "world",
                    metadata: [],
                    arrows: [],
                    cubes: [],
                    spheres: [],
                    cylinders,
                    lines,
                    triangles: [],
                    texts: [],
                    models: [],
                }
            };
        let legs = (0..6)
            .map(|i| {
                let a = self.base[i];
                let b = r.pose.position + r.pose.orientation * self.platform[i];
                let d = b - a;
                let q = Quat::rotation_between(&Vec3::z(), &d).unwrap_or_else(Quat::identity);
                CylinderPrimitive {
                    pose: Pose { position: xyz(&(0.5 * (a + b))), orientation: xyzw(&q) },
                    size: Xyz { x: 0.04, y: 0.04, z: d.norm() },
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: Rgba { r: 0.9, g: 0.6, b: 0.1, a: 1.0 },
                }
            })
            .collect();
        SceneUpdate {
            deletions: [],
            entities: [
                entity(
                    "base",
                    "world",
                    vec![line_loop(hexagon(&self.base), Rgba { r: 0.6, g: 0.6, b: 0.6, a: 1.0 }, 0.02)],
                    vec![],
                ),
                entity(
                    "platform",
                    "platform",
                    vec![line_loop(hexagon(&self.platform), Rgba { r: 0.2, g: 0.5, b: 1.0, a: 1.0 }, 0.02)],
                    vec![],
                ),
                entity(
                    "platform_desired",
                    "platform_desired",
                    vec![line_loop(hexagon(&self.platform), Rgba { r: 0.2, g: 0.9, b: 0.3, a: 0.5 }, 0.01)],
                    vec![],
                ),
                entity("legs", "world", vec![], legs),
            ],
        }
    }

    /// Finish the file (summary and footer) and move it to its name.
    /// The buffered bytes are flushed and synced before the rename, so that
    /// an error (a full disk) is reported rather than lost in a destructor.
    /// On an error the partial file is removed and `path` keeps what it held.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        let w = self.writer.take().ok_or_else(|| OutputError::closed(&self.partial))?;
        let done = self.finish_writer(w);
        if done.is_err() {
            let _ = std::fs::remove_file(&self.partial);
        }
        done.map(|()| self.path.clone())
    }

    fn finish_writer(&self, mut w: Writer<BufWriter<File>>) -> Result<(), OutputError> {
        w.finish().map_err(|e| OutputError::mcap("finish", &self.partial, e))?;
        let file =
            w.into_inner().into_inner().map_err(|e| OutputError::new("finish", &self.partial, e.into_error()))?;
        file.sync_all().map_err(|e| OutputError::new("finish", &self.partial, e))?;
        // the target may have changed during the run; the rename must not replace a non-file
        existing_target(&self.path)?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| OutputError::new("move into place", &self.path, e))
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
        let Err(e) = McapSink::create(&path, &Geometry::davliakos2008(), 1) else {
            panic!("created in a missing folder")
        };
        assert_eq!(e.source.kind(), ErrorKind::NotFound);
        assert_eq!(e.source.raw_os_error(), Some(2), "ENOENT from the OS, not a rebuilt error");
        assert_eq!(e.path, dir.join("missing").join("run.mcap.partial"));
        assert!(e.to_string().starts_with("cannot create "), "{e}");
    }

    #[test]
    fn writer_errors_keep_their_io_kind() {
        let full =
            OutputError::mcap("write", Path::new("x"), McapError::Io(std::io::Error::from(ErrorKind::StorageFull)));
        assert_eq!(full.source.kind(), ErrorKind::StorageFull);
        let other = OutputError::mcap("write", Path::new("x"), McapError::AttachmentNotInProgress);
        assert_eq!(other.source.kind(), ErrorKind::Other);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_on_finish_is_reported_not_lost() {
        // /dev/full accepts the open and fails every write with ENOSPC; the
        // sink's partial file is replaced by it to reach the flush in finish
        let dir = std::env::temp_dir().join(format!("stewart-mcap-full-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut sink = McapSink::create(&dir.join("run.mcap"), &Geometry::davliakos2008(), 1).unwrap();
        let full = File::options().write(true).open("/dev/full").expect("/dev/full exists on Linux");
        let w = WriteOptions::new().create(BufWriter::new(full)).unwrap();
        sink.writer = Some(w);
        let e = sink.finish().expect_err("a write to /dev/full fails");
        assert_eq!(e.source.kind(), ErrorKind::StorageFull, "{e}");
        assert_eq!(e.action, "finish");
        assert!(!dir.join("run.mcap").exists(), "nothing is moved into place after a failed finish");
        assert!(!dir.join("run.mcap.partial").exists(), "the partial file is removed after a failed finish");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_partial_name_taken_by_a_symlink_is_refused_and_its_target_kept() {
        // the partial file is created new: a link there would be written through
        let dir = std::env::temp_dir().join(format!("stewart-mcap-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("victim.txt"), "keep me").unwrap();
        std::os::unix::fs::symlink("victim.txt", dir.join("run.mcap.partial")).unwrap();
        let Err(e) = McapSink::create(&dir.join("run.mcap"), &Geometry::davliakos2008(), 1) else {
            panic!("wrote through a symlink")
        };
        assert_eq!(e.path, dir.join("run.mcap.partial"));
        assert!(e.to_string().contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_to_string(dir.join("victim.txt")).unwrap(), "keep me");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_stale_partial_file_of_ours_is_replaced() {
        let dir = std::env::temp_dir().join(format!("stewart-mcap-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("run.mcap.partial"), "an earlier run").unwrap();
        let sink = McapSink::create(&dir.join("run.mcap"), &Geometry::davliakos2008(), 1).unwrap();
        let written = sink.finish().unwrap();
        let bytes = std::fs::read(&written).unwrap();
        assert!(mcap::Summary::read(&bytes).unwrap().is_some());
        assert!(!dir.join("run.mcap.partial").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
