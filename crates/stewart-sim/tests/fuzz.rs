//! Fuzz targets for the readers of user files: the run's TOML config, the
//! pose CSV of `csv:` scenarios, and the valve and friction CSVs of the
//! identifications.
//!
//! Each target takes raw bytes and structured documents (real keys and
//! columns with hostile values, then a byte mutation). Under `cargo test` the
//! engine is bolero's random one, `iterations()` inputs per target (10⁶ with
//! `STEWART_SOAK=1`, see docs/reliability.md); the same targets run under a
//! coverage-guided fuzzer with `cargo bolero test` where a nightly toolchain is
//! available. The invariant everywhere: a typed error with a place in the
//! file, or a value the rest of the program accepts — never a panic.

use bolero::{TypeGenerator, check};
use std::sync::atomic::{AtomicUsize, Ordering};
use stewart_core::cancel::Cancel;
use stewart_core::design::identify::{friction_samples_from_csv, valve_points_from_csv};
use stewart_core::design::{FrictionFitOptions, ValveFitOptions, identify_friction, identify_valve};
use stewart_core::error::DataError;
use stewart_sim::config::{RunConfig, parse_pose_csv};

/// Inputs per target: a quick pass in the test command, `soak` with `STEWART_SOAK=1`.
fn iterations(normal: usize, soak: usize) -> usize {
    if std::env::var("STEWART_SOAK").is_ok_and(|v| v == "1") { soak } else { normal }
}

/// A reader's soak: 10⁶ inputs.
const SOAK: usize = 1_000_000;
/// A fit's soak (each input is a constrained least-squares solve, ~1 ms).
const FIT_SOAK: usize = 50_000;

/// A value as TOML or CSV text: every class of number, words the readers
/// know, and free text.
#[derive(Clone, Debug, TypeGenerator)]
enum Value {
    /// `m · 10^(e mod 7 − 4)`: the magnitudes options and data have
    Scaled(i16, u8),
    Float(f64),
    Int(i64),
    Bool(bool),
    Special(u8),
    Word(u8),
    Text(String),
    Array(Vec<f64>),
}

const SPECIALS: &[&str] = &["nan", "inf", "-inf", "+nan", "1e309", "-0", "0x10", "1_000", "1e-320", "", "\"1\""];
const WORDS: &[&str] = &[
    "paper",
    "step",
    "sine",
    "heave",
    "roll",
    "yaw",
    "zzz",
    "continuous",
    "csv:/nonexistent.csv",
    "davliakos2008",
    "bose",
    "oejf",
    "js",
    "os",
    "pid",
    "model-based",
    "ideal",
    "qp",
    "clip",
    "force-loop",
    "observer-force-loop",
    "compressible",
];

fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        // `{:?}` always has a `.` or an exponent, so TOML reads it as a float
        format!("{v:?}")
    }
}

impl Value {
    fn toml(&self) -> String {
        match self {
            Value::Scaled(..) => toml_float(self.number()),
            Value::Float(v) => toml_float(*v),
            Value::Int(v) => v.to_string(),
            Value::Bool(b) => b.to_string(),
            Value::Special(k) => SPECIALS[*k as usize % SPECIALS.len()].into(),
            Value::Word(k) => format!("{:?}", WORDS[*k as usize % WORDS.len()]),
            Value::Text(s) => toml::Value::String(s.clone()).to_string(),
            Value::Array(v) => format!("[{}]", v.iter().map(|x| toml_float(*x)).collect::<Vec<_>>().join(", ")),
        }
    }

    fn number(&self) -> f64 {
        match self {
            Value::Scaled(m, e) => f64::from(*m) * 10f64.powi(i32::from(*e % 7) - 4),
            Value::Float(v) => *v,
            Value::Int(v) => *v as f64,
            _ => f64::NAN,
        }
    }

    fn csv(&self) -> String {
        match self {
            Value::Scaled(..) => self.number().to_string(),
            Value::Float(v) => v.to_string(),
            Value::Int(v) => v.to_string(),
            Value::Bool(b) => b.to_string(),
            Value::Special(k) => SPECIALS[*k as usize % SPECIALS.len()].into(),
            Value::Word(k) => WORDS[*k as usize % WORDS.len()].into(),
            Value::Text(s) => s.clone(),
            Value::Array(v) => v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","),
        }
    }
}

/// A value of the option's kind: its default scaled by `1 + k/32768` for
/// numbers, a known word for names.
fn plausible(spec: &stewart_sim::options::OptionSpec, k: i16) -> String {
    use stewart_sim::options::Kind;
    let scale = 1.0 + f64::from(k) / 32768.0;
    let word = |names: &[&str]| format!("{:?}", names[k.unsigned_abs() as usize % names.len()]);
    match spec.field.kind {
        Kind::Float => toml_float(spec.default.parse::<f64>().unwrap_or(1.0) * scale),
        Kind::Int => k.unsigned_abs().to_string(),
        Kind::Flag => (k > 0).to_string(),
        Kind::Choice(names) => word(names),
        Kind::Text | Kind::Rate => word(WORDS),
    }
}

/// A CSV row of numbers near real data, with at most one cell replaced.
#[derive(Clone, Debug, TypeGenerator)]
struct Row {
    cells: [i16; 8],
    /// replaces a cell in about one row in 16 (the generator favours edge values, so the odds are a residue)
    bad: (u8, u8, Value),
}

/// A TOML line: a key of the config (or not) and a value of the option's
/// kind near its default, or (about one line in four) any value.
#[derive(Clone, Debug, TypeGenerator)]
struct Line {
    key: u8,
    hostile: u8,
    near_default: i16,
    value: Value,
}

/// A document of `key = value` lines or CSV rows; with small odds a
/// byte-order mark, CRLF line ends and one byte changed.
#[derive(Clone, Debug, TypeGenerator)]
struct Doc {
    lines: Vec<Line>,
    rows: Vec<Row>,
    /// a byte-order mark (about one in 8), CRLF line ends (one in 4)
    bom_crlf: (u8, u8),
    /// `(odds, at, byte)`: the byte at `at` is replaced (about one in 4)
    mutation: (u8, u16, u8),
}

impl Doc {
    fn finish(&self, mut text: String) -> Vec<u8> {
        let (bom, crlf) = self.bom_crlf;
        if crlf % 4 == 1 {
            text = text.replace('\n', "\r\n");
        }
        if bom % 8 == 5 {
            text.insert(0, '\u{feff}');
        }
        let mut bytes = text.into_bytes();
        let (odds, at, byte) = self.mutation;
        if odds % 4 == 1 && !bytes.is_empty() {
            let at = at as usize % bytes.len();
            bytes[at] = byte;
        }
        bytes
    }

    /// TOML with the config's real keys (and a few that are not), up to four lines.
    fn toml(&self) -> Vec<u8> {
        let specs = stewart_sim::options::specs::<RunConfig>();
        let mut text = String::new();
        for line in self.lines.iter().take(self.lines.len() % 5) {
            let Some(spec) = specs.get(line.key as usize % (specs.len() + 3)) else {
                text +=
                    &format!("{} = {}\n", ["durations", "[table]", "\"\""][line.key as usize % 3], line.value.toml());
                continue;
            };
            let value = if line.hostile % 4 == 1 { line.value.toml() } else { plausible(spec, line.near_default) };
            text += &format!("{} = {value}\n", spec.field.name);
        }
        self.finish(text)
    }

    /// CSV with `header` and the document's rows, each made of cells by `cells`.
    fn csv(&self, header: &str, cells: impl Fn(usize, &[i16; 8]) -> Vec<String>) -> Vec<u8> {
        let mut text = format!("{header}\n");
        for (k, row) in self.rows.iter().enumerate() {
            let mut c = cells(k, &row.cells);
            let (odds, at, v) = &row.bad;
            if *odds % 16 == 5 {
                let at = *at as usize % c.len();
                c[at] = v.csv();
            }
            text += &c.join(",");
            text += "\n";
        }
        self.finish(text)
    }

    /// Poses at increasing times near the neutral pose, unit quaternions.
    fn pose_csv(&self) -> Vec<u8> {
        self.csv("t,x,y,z,qw,qx,qy,qz", |k, c| {
            let f = |i: usize| f64::from(c[i]) / 32768.0;
            let q = stewart_core::math::Quat::from_scaled_axis(nalgebra::Vector3::new(f(4), f(5), f(6)) * 0.5);
            let t = k as f64 * 0.01 * (1.0 + f(0).abs());
            [t, 0.2 * f(1), 0.2 * f(2), 1.26 + 0.1 * f(3), q.w, q.i, q.j, q.k].map(|v| v.to_string()).to_vec()
        })
    }

    /// Catalogue points: pressure drops 1–256 bar, commands ±10 V, flows ≥ 0.
    fn valve_csv(&self) -> Vec<u8> {
        self.csv("pressure_drop_bar,command_v,flow_lpm", |_, c| {
            let dp = 1.0 + f64::from(c[0].unsigned_abs() >> 7);
            let v = f64::from(c[1]) / 3276.8;
            let q = (v.abs() - 0.5).max(0.0) * dp.sqrt() * (1.0 + f64::from(c[2]) / 3e5);
            [dp, v, q].map(|x| x.to_string()).to_vec()
        })
    }

    /// Friction samples: speeds ±0.5 m/s, forces ±3 kN.
    fn friction_csv(&self) -> Vec<u8> {
        self.csv("speed_m_s,force_n", |_, c| {
            [f64::from(c[0]) / 65536.0, f64::from(c[1]) / 10.0].map(|x| x.to_string()).to_vec()
        })
    }
}

/// A data error places itself inside the text it was read from.
fn assert_placed(e: &DataError, text: &str) {
    let lines = text.lines().count().max(1);
    assert!(e.line >= 1 && e.line <= lines + 1, "line {} of a {lines}-line text: {e}", e.line);
    let _ = e.to_string();
}

/// Whether the text was read (and, for a config, built) without an error.
type Accepted = bool;

fn toml_config(bytes: &[u8]) -> Accepted {
    let Ok(text) = std::str::from_utf8(bytes) else { return false };
    match RunConfig::from_toml(text) {
        // a config that parses is built or refused with an error, never a panic
        Ok(config) => config.build().map_err(|e| e.to_string()).is_ok(),
        Err(e) => {
            assert_placed(&e, text);
            false
        }
    }
}

/// Read `bytes` as UTF-8 text with `reader`: accepted data must pass
/// `check`, an error must place itself inside the text.
fn read<T>(bytes: &[u8], reader: impl Fn(&str) -> Result<T, DataError>, check: impl Fn(&T)) -> Accepted {
    let Ok(text) = std::str::from_utf8(bytes) else { return false };
    match reader(text) {
        Ok(data) => {
            check(&data);
            true
        }
        Err(e) => {
            assert_placed(&e, text);
            false
        }
    }
}

fn pose_csv(bytes: &[u8]) -> Accepted {
    read(bytes, parse_pose_csv, |poses| {
        let end = poses.end_time();
        assert!(end.is_finite(), "end time {end}");
    })
}

fn valve_csv(bytes: &[u8]) -> Accepted {
    read(bytes, valve_points_from_csv, |points| assert!(points.iter().all(|p| format!("{p:?}").len() < 500)))
}

fn valve_fit(bytes: &[u8]) -> Accepted {
    let Ok(points) = valve_points_from_csv(&String::from_utf8_lossy(bytes)) else { return false };
    identify_valve(&points, &ValveFitOptions::default(), &Cancel::never()).map(|fit| format!("{fit:?}")).is_ok()
}

fn friction_csv(bytes: &[u8]) -> Accepted {
    read(bytes, friction_samples_from_csv, |samples| assert!(samples.iter().all(|p| format!("{p:?}").len() < 500)))
}

fn friction_fit(bytes: &[u8]) -> Accepted {
    let Ok(samples) = friction_samples_from_csv(&String::from_utf8_lossy(bytes)) else { return false };
    identify_friction(&samples, &FrictionFitOptions::default(), &Cancel::never()).map(|fit| format!("{fit:?}")).is_ok()
}

/// Run `target` on `n` documents; at least `min_accepted` of every 100
/// must be accepted, so the generator keeps reaching past the first error.
fn documents(n: usize, min_accepted: usize, target: impl Fn(&Doc) -> Accepted + std::panic::RefUnwindSafe) {
    let (seen, accepted) = (AtomicUsize::new(0), AtomicUsize::new(0));
    check!().with_type::<Doc>().with_iterations(n).for_each(|d| {
        seen.fetch_add(1, Ordering::Relaxed);
        if target(d) {
            accepted.fetch_add(1, Ordering::Relaxed);
        }
    });
    let (seen, accepted) = (seen.into_inner(), accepted.into_inner());
    assert!(accepted * 100 >= min_accepted * seen, "{accepted} of {seen} documents accepted");
}

fn bytes(n: usize, target: impl Fn(&[u8]) + std::panic::RefUnwindSafe) {
    check!().with_iterations(n).for_each(target);
}

#[test]
fn toml_config_from_bytes() {
    bytes(iterations(3000, SOAK), |b| {
        toml_config(b);
    });
}

#[test]
fn toml_config_from_documents() {
    documents(iterations(1000, SOAK), 5, |d| toml_config(&d.toml()));
}

#[test]
fn pose_csv_from_bytes() {
    bytes(iterations(3000, SOAK), |b| {
        pose_csv(b);
    });
}

#[test]
fn pose_csv_from_documents() {
    documents(iterations(3000, SOAK), 5, |d| pose_csv(&d.pose_csv()));
}

#[test]
fn identification_csvs_from_bytes() {
    bytes(iterations(3000, SOAK), |b| {
        valve_csv(b);
        friction_csv(b);
    });
}

#[test]
fn valve_csv_from_documents() {
    documents(iterations(3000, SOAK), 20, |d| valve_csv(&d.valve_csv()));
}

#[test]
fn friction_csv_from_documents() {
    documents(iterations(3000, SOAK), 20, |d| friction_csv(&d.friction_csv()));
}

#[test]
fn valve_fit_from_documents() {
    documents(iterations(300, FIT_SOAK), 5, |d| valve_fit(&d.valve_csv()));
}

#[test]
fn friction_fit_from_documents() {
    documents(iterations(100, FIT_SOAK), 5, |d| friction_fit(&d.friction_csv()));
}
