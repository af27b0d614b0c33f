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
//! Timestamps are simulated time. The file is written to `<path>.partial`
//! and renamed when finished, so the named path never holds a truncated file.

use crate::simulate::Record;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use serde::Serialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use stewart_core::geometry::Geometry;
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

/// The flat time-series message.
#[derive(Serialize)]
struct StateMsg {
    t: f64,
    x: f64,
    y: f64,
    z: f64,
    x_des: f64,
    y_des: f64,
    z_des: f64,
    /// position error norm [m]
    position_error: f64,
    /// orientation error angle [rad]
    orientation_error: f64,
    ex: f64,
    ey: f64,
    ez: f64,
    /// orientation error rotation vector [rad]
    erx: f64,
    ery: f64,
    erz: f64,
    leg_length: [f64; 6],
    leg_speed: [f64; 6],
    /// valve commands [A or V]
    current: [f64; 6],
    /// net axial leg forces [N]
    leg_force: [f64; 6],
    /// cap-side pressures [Pa]
    p_cap: [f64; 6],
    /// rod-side pressures [Pa]
    p_rod: [f64; 6],
    /// net flow into the cap chamber [m³/s]
    q_cap: [f64; 6],
    /// net flow out of the rod chamber [m³/s]
    q_rod: [f64; 6],
    /// supply flow [m³/s]
    supply_flow: f64,
    /// hydraulic power [W]
    power: f64,
    saturated: bool,
}

fn arr(v: &stewart_core::math::Vec6) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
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

fn io_err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

impl McapSink {
    /// Open `<path>.partial` for writing. `scene_every`: one scene message
    /// per this many records.
    pub fn create(path: &Path, geometry: &Geometry, scene_every: usize) -> Result<Self, String> {
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let file = File::create(&partial).map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
        let mut w = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .library(concat!("stewart ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(io_err)?;
        let tf_s = w
            .add_schema("foxglove.FrameTransforms", "jsonschema", FRAME_TRANSFORMS_SCHEMA.as_bytes())
            .map_err(io_err)?;
        let sc_s = w.add_schema("foxglove.SceneUpdate", "jsonschema", scene_schema().as_bytes()).map_err(io_err)?;
        let st_s = w.add_schema("stewart.State", "jsonschema", state_schema().as_bytes()).map_err(io_err)?;
        let meta = BTreeMap::new();
        let tf = w.add_channel(tf_s, TOPIC_TF, "json", &meta).map_err(io_err)?;
        let scene = w.add_channel(sc_s, TOPIC_SCENE, "json", &meta).map_err(io_err)?;
        let state = w.add_channel(st_s, TOPIC_STATE, "json", &meta).map_err(io_err)?;
        Ok(Self {
            writer: Some(w),
            partial,
            path: path.to_path_buf(),
            tf,
            scene,
            state,
            sequence: 0,
            scene_every: scene_every.max(1),
            records: 0,
            base: *geometry.base_joints(),
            platform: *geometry.platform_joints(),
            buf: Vec::with_capacity(4096),
        })
    }

    /// A metadata record (e.g. `parameters`).
    pub fn metadata(&mut self, name: &str, values: BTreeMap<String, String>) -> Result<(), String> {
        let w = self.writer.as_mut().ok_or("writer closed")?;
        w.write_metadata(&Metadata { name: name.into(), metadata: values }).map_err(io_err)
    }

    fn put(&mut self, channel: u16, t: f64) -> Result<(), String> {
        let ns = (t * 1e9).round().max(0.0) as u64;
        let w = self.writer.as_mut().ok_or("writer closed")?;
        w.write_to_known_channel(
            &MessageHeader { channel_id: channel, sequence: self.sequence, log_time: ns, publish_time: ns },
            &self.buf,
        )
        .map_err(io_err)?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }

    /// Write one record (and a scene every `scene_every` records).
    pub fn write(&mut self, r: &Record) -> Result<(), String> {
        self.buf.clear();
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
        serde_json::to_writer(&mut self.buf, &tf).map_err(io_err)?;
        self.put(self.tf, r.time)?;

        self.buf.clear();
        let msg = StateMsg {
            t: r.time,
            x: r.pose.position.x,
            y: r.pose.position.y,
            z: r.pose.position.z,
            x_des: r.desired.position.x,
            y_des: r.desired.position.y,
            z_des: r.desired.position.z,
            position_error: r.position_error.norm(),
            orientation_error: r.orientation_error.norm(),
            ex: r.position_error.x,
            ey: r.position_error.y,
            ez: r.position_error.z,
            erx: r.orientation_error.x,
            ery: r.orientation_error.y,
            erz: r.orientation_error.z,
            leg_length: arr(&r.leg_lengths),
            leg_speed: arr(&r.leg_speeds),
            current: arr(&r.currents),
            leg_force: arr(&r.leg_forces),
            p_cap: r.pressures.map(|p| p[0]),
            p_rod: r.pressures.map(|p| p[1]),
            q_cap: r.valve_flows.map(|q| q[0]),
            q_rod: r.valve_flows.map(|q| q[1]),
            supply_flow: r.supply_flow,
            power: r.power,
            saturated: r.saturated,
        };
        serde_json::to_writer(&mut self.buf, &msg).map_err(io_err)?;
        self.put(self.state, r.time)?;

        if self.records % self.scene_every == 0 {
            self.buf.clear();
            let scene = self.scene(r);
            serde_json::to_writer(&mut self.buf, &scene).map_err(io_err)?;
            self.put(self.scene, r.time)?;
        }
        self.records += 1;
        Ok(())
    }

    fn scene(&self, r: &Record) -> serde_json::Value {
        let ts = json!({"sec": time(r.time).sec, "nsec": time(r.time).nsec});
        let identity = json!({"position":{"x":0.0,"y":0.0,"z":0.0},"orientation":{"x":0.0,"y":0.0,"z":0.0,"w":1.0}});
        let pt = |v: &Vec3| json!({"x": v.x, "y": v.y, "z": v.z});
        let hexagon = |joints: &[Vec3; 6]| -> Vec<serde_json::Value> { joints.iter().map(pt).collect() };
        let line_loop = |points: Vec<serde_json::Value>, color: serde_json::Value, thickness: f64| {
            json!({"type":1,"pose":identity,"thickness":thickness,"scale_invariant":false,"points":points,
                   "color":color,"colors":[],"indices":[]})
        };
        let entity =
            |id: &str, frame: &str, locked: bool, lines: Vec<serde_json::Value>, cylinders: Vec<serde_json::Value>| {
                json!({"timestamp":ts,"frame_id":frame,"id":id,"lifetime":{"sec":0,"nsec":0},"frame_locked":locked,
                   "metadata":[],"arrows":[],"cubes":[],"spheres":[],"cylinders":cylinders,"lines":lines,
                   "triangles":[],"texts":[],"models":[]})
            };
        let grey = json!({"r":0.6,"g":0.6,"b":0.6,"a":1.0});
        let blue = json!({"r":0.2,"g":0.5,"b":1.0,"a":1.0});
        let ghost = json!({"r":0.2,"g":0.9,"b":0.3,"a":0.5});
        let legs: Vec<serde_json::Value> = (0..6)
            .map(|i| {
                let a = self.base[i];
                let b = r.pose.position + r.pose.orientation * self.platform[i];
                let d = b - a;
                let q = Quat::rotation_between(&Vec3::z(), &d).unwrap_or_else(Quat::identity);
                let mid = 0.5 * (a + b);
                json!({"pose":{"position":pt(&mid),"orientation":{"x":q.i,"y":q.j,"z":q.k,"w":q.w}},
                       "size":{"x":0.04,"y":0.04,"z":d.norm()},"bottom_scale":1.0,"top_scale":1.0,
                       "color":{"r":0.9,"g":0.6,"b":0.1,"a":1.0}})
            })
            .collect();
        json!({"deletions":[],"entities":[
            entity("base", "world", false, vec![line_loop(hexagon(&self.base), grey, 0.02)], vec![]),
            entity("platform", "platform", true, vec![line_loop(hexagon(&self.platform), blue, 0.02)], vec![]),
            entity("platform_desired", "platform_desired", true, vec![line_loop(hexagon(&self.platform), ghost, 0.01)], vec![]),
            entity("legs", "world", false, vec![], legs),
        ]})
    }

    /// Finish the file (summary and footer) and move it to its name.
    pub fn finish(mut self) -> Result<PathBuf, String> {
        let mut w = self.writer.take().ok_or("writer closed")?;
        w.finish().map_err(io_err)?;
        drop(w);
        std::fs::rename(&self.partial, &self.path)
            .map_err(|e| format!("cannot move {} to {}: {e}", self.partial.display(), self.path.display()))?;
        Ok(self.path.clone())
    }

    /// Give up: remove the partial file.
    pub fn abandon(mut self) {
        if let Some(w) = self.writer.take() {
            drop(w);
        }
        let _ = std::fs::remove_file(&self.partial);
    }
}
