//! `include/stewart.h` declares exactly the functions the shared library
//! exports, and its status codes are the library's.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use stewart_ffi::Status;

fn header() -> String {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("include/stewart.h")).unwrap();
    // comments removed, so a name mentioned in prose is not a declaration
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(start) = rest.find("/*") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("*/").expect("a closed comment") + start + 2;
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// Names directly followed by `(`: the declared functions.
fn declared(text: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for (i, _) in text.match_indices('(') {
        let before = text[..i].trim_end();
        let start = before.rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).map_or(0, |j| j + 1);
        let name = &before[start..];
        if name.starts_with("stewart_") {
            names.insert(name.to_owned());
        }
    }
    names
}

fn exported() -> BTreeSet<String> {
    let exe = std::env::current_exe().unwrap();
    let so = exe.parent().unwrap().join("libstewart_ffi.so");
    assert!(so.is_file(), "{} not built beside the test", so.display());
    let out = Command::new("nm").args(["-D", "--defined-only"]).arg(&so).output().expect("nm runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut fields = l.split_whitespace();
            let (_, kind, name) = (fields.next()?, fields.next()?, fields.next()?);
            (kind == "T" && name.starts_with("stewart_")).then(|| name.to_owned())
        })
        .collect()
}

#[test]
fn the_header_declares_exactly_the_exported_functions() {
    let declared = declared(&header());
    let exported = exported();
    assert!(exported.len() >= 20, "{exported:?}");
    let missing: Vec<_> = exported.difference(&declared).collect();
    let absent: Vec<_> = declared.difference(&exported).collect();
    assert!(missing.is_empty(), "exported but not declared in stewart.h: {missing:?}");
    assert!(absent.is_empty(), "declared in stewart.h but not exported: {absent:?}");
}

#[test]
fn the_header_states_the_libraries_status_codes() {
    let text = header();
    let codes: Vec<(String, i32)> = text
        .lines()
        .filter_map(|l| {
            let (name, value) = l.trim().trim_end_matches(',').split_once(" = ")?;
            name.starts_with("STEWART_").then(|| (name.to_owned(), value.parse().unwrap()))
        })
        .collect();
    let ours = [
        ("STEWART_OK", Status::Ok),
        ("STEWART_NULL_POINTER", Status::NullPointer),
        ("STEWART_BAD_LENGTH", Status::BadLength),
        ("STEWART_INVALID_ARGUMENT", Status::InvalidArgument),
        ("STEWART_FAILED", Status::Failed),
        ("STEWART_WRONG_HANDLE", Status::WrongHandle),
        ("STEWART_PANIC", Status::Panic),
    ];
    let ours: Vec<(String, i32)> = ours.iter().map(|(n, s)| ((*n).to_owned(), *s as i32)).collect();
    assert_eq!(codes, ours);
    // a C enum is an int: the Rust enum must be one too
    assert_eq!(std::mem::size_of::<Status>(), std::mem::size_of::<std::ffi::c_int>());
}
