//! Property tests (proptest) of option validation: any value of any option
//! of a run, alone or combined, is refused with an error naming an option, or
//! gives a setup that runs (briefly) to a finite result or a typed error —
//! never a panic.
//!
//! Cases per property as in the core's property tests: the normal count in
//! the test command, 10⁶ with `STEWART_SOAK=1`, or `PROPTEST_CASES`.

use proptest::prelude::*;
use proptest::test_runner::Config;
use stewart_sim::config::RunConfig;
use stewart_sim::options::{Given, Kind, Options};
use stewart_sim::simulate::simulate;

fn cases(normal: u32) -> Config {
    let soak = std::env::var("STEWART_SOAK").is_ok_and(|v| v == "1");
    let explicit = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok());
    Config {
        cases: explicit.unwrap_or(if soak { 1_000_000 } else { normal }),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Any f64, with the edge classes as often as plausible magnitudes.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        proptest::num::f64::ANY,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MAX),
        Just(1e-300),
        (-4i32..4, -1.0..1.0f64).prop_map(|(e, m)| m * 10f64.powi(e)),
    ]
}

/// Text a user might type for a name: the words the options know, their
/// near misses, paths, empty and long strings.
fn any_text() -> impl Strategy<Value = String> {
    let words = [
        "paper",
        "surge",
        "sway",
        "heave",
        "roll",
        "pitch",
        "yaw",
        "step",
        "sine",
        "csv:",
        "csv:/nonexistent.csv",
        "csv:/dev/null",
        "davliakos2008",
        "bose",
        "oejf",
        "js",
        "os",
        "model-based",
        "pid",
        "compressible",
        "paper",
        "force-loop",
        "observer-force-loop",
        "hydraulic",
        "ideal",
        "qp",
        "clip",
        "continuous",
        "1000",
        "0",
        "-1",
        "nan",
        "inf",
        "1e308",
        "",
        " heave",
        "HEAVE",
        "zzz",
    ];
    prop_oneof![
        proptest::sample::select(words.to_vec()).prop_map(String::from),
        ".{0,20}",
        (0usize..5000).prop_map(|n| "x".repeat(n)),
    ]
}

/// A value for an option of kind `kind`: of its own type most of the time,
/// of another type sometimes.
fn given_for(kind: Kind) -> BoxedStrategy<Given> {
    let own: BoxedStrategy<Given> = match kind {
        Kind::Float => any_f64().prop_map(Given::Float).boxed(),
        Kind::Int => any::<u64>().prop_map(Given::Int).boxed(),
        Kind::Flag => any::<bool>().prop_map(Given::Flag).boxed(),
        Kind::Text | Kind::Rate => any_text().prop_map(Given::Text).boxed(),
        Kind::Choice(names) => prop_oneof![
            proptest::sample::select(names.to_vec()).prop_map(|s| Given::Text(s.into())),
            any_text().prop_map(Given::Text)
        ]
        .boxed(),
    };
    let other = prop_oneof![
        any_f64().prop_map(Given::Float),
        any::<u64>().prop_map(Given::Int),
        any::<bool>().prop_map(Given::Flag),
        any_text().prop_map(Given::Text),
        Just(Given::Nothing),
    ];
    prop_oneof![4 => own, 1 => other].boxed()
}

/// Up to four options of a run, each set to a value.
fn option_values() -> impl Strategy<Value = Vec<(&'static str, Given)>> {
    let one = (0..RunConfig::FIELDS.len()).prop_flat_map(|k| {
        let f = RunConfig::FIELDS[k];
        given_for(f.kind).prop_map(move |g| (f.name, g))
    });
    proptest::collection::vec(one, 1..=4)
}

/// A hard cap on the steps of the brief runs below, so a case stays fast.
const MAX_STEPS: f64 = 200.0;

proptest! {
    #![proptest_config(cases(300))]

    #[test]
    fn any_value_of_any_option_is_refused_by_name_or_runs(values in option_values()) {
        let mut config = RunConfig::default();
        let mut refused = None;
        for (name, g) in &values {
            if let Err(e) = config.set(name, g.clone()) {
                refused = Some(e);
                break;
            }
        }
        if let Some(e) = refused {
            let names: Vec<&str> = RunConfig::FIELDS.iter().map(|f| f.name).collect();
            prop_assert!(names.contains(&e.field.as_str()), "{values:?}: the error names no option: {e}");
            return Ok(());
        }
        let Ok(mut setup) = config.build() else { return Ok(()) };
        // a brief run of the built setup: its first steps, within the cap
        let o = &mut setup.options;
        o.duration = o.duration.min(MAX_STEPS * o.dt);
        if o.duration.is_nan() || o.duration < o.dt {
            return Ok(());
        }
        match simulate(&setup.plant, setup.controller.as_mut(), &setup.trajectory, setup.initial, &setup.options) {
            Ok(run) => {
                let last = run.records.last().expect("a run records its start and its end");
                prop_assert!(
                    run.final_state.is_finite() && last.leg_forces.iter().all(|f| f.is_finite()),
                    "{values:?}: {last:?}"
                );
            }
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
}
