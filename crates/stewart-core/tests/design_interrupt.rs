//! The long computations of the design module stop with the typed
//! `Interrupted` error when their caller's hook asks, and call the hook no
//! more after that.

use std::cell::Cell;
use stewart_core::cancel::{Cancel, Interrupted};
use stewart_core::design::identify::{
    FrictionFitOptions, FrictionSample, IdentifyError, ValveFitOptions, ValvePoint, constrained_least_squares,
    identify_friction, identify_valve,
};
use stewart_core::design::{DesignError, DesignOptions, SearchOptions, evaluate_layout, search_geometry, size_design};
use stewart_core::hydraulics::Friction;
use stewart_core::kinematics::{BOSE_DEFAULT_THETA_S, BoseLayout};
use stewart_core::plant::Plant;

/// A hook that asks to stop at its `n`-th call, and counts its calls.
struct StopAt {
    n: usize,
    calls: Cell<usize>,
}

impl StopAt {
    fn new(n: usize) -> Self {
        Self { n, calls: Cell::new(0) }
    }
    fn hook(&self) -> impl Fn() -> bool + '_ {
        || {
            self.calls.set(self.calls.get() + 1);
            self.calls.get() >= self.n
        }
    }
}

#[test]
fn the_sizing_report_and_the_search_stop_when_asked() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    // at the first check, and at the third (after at least two polling budgets of work)
    for n in [1, 3] {
        let stop = StopAt::new(n);
        let hook = stop.hook();
        let e = size_design(&plant, &DesignOptions::bose(), &Cancel::new(&hook)).unwrap_err();
        assert!(matches!(e, DesignError::Interrupted(Interrupted)), "{e:?}");
        assert_eq!(stop.calls.get(), n, "no call after the stop");
    }
    let layout = BoseLayout::bose(BOSE_DEFAULT_THETA_S);
    let options = SearchOptions::bose(&layout);
    let stop = || true;
    let e = search_geometry(&plant, &layout, &options, &Cancel::new(&stop)).unwrap_err();
    assert!(matches!(e, DesignError::Interrupted(Interrupted)), "{e:?}");
    assert_eq!(evaluate_layout(&plant, &layout, &options, &Cancel::new(&stop)), Err(Interrupted));
    // a hook that never asks changes nothing
    let never = || false;
    let a = size_design(&plant, &DesignOptions::bose(), &Cancel::new(&never)).unwrap();
    assert_eq!(a, size_design(&plant, &DesignOptions::bose(), &Cancel::never()).unwrap());
}

#[test]
fn the_identifications_stop_when_asked() {
    // a new Cancel for each: the first check of each calls the hook
    let stop = || true;
    let f = Friction::default();
    let samples: Vec<FrictionSample> = (1..40)
        .flat_map(|k| [0.01 * k as f64, -0.01 * k as f64])
        .map(|speed| FrictionSample { speed, force: f.force(speed) })
        .collect();
    let e = identify_friction(&samples, &FrictionFitOptions::default(), &Cancel::new(&stop)).unwrap_err();
    assert!(matches!(e, IdentifyError::Interrupted(Interrupted)), "{e:?}");
    let points: Vec<ValvePoint> =
        (1..10).map(|k| ValvePoint { pressure_drop: 70e5, command: k as f64, flow: 1e-5 * k as f64 + 1e-6 }).collect();
    let e = identify_valve(&points, &ValveFitOptions::default(), &Cancel::new(&stop)).unwrap_err();
    assert!(matches!(e, IdentifyError::Interrupted(Interrupted)), "{e:?}");
    let e = constrained_least_squares(&[1.0, 2.0, 3.0], 1, &[1.0, 2.0, 3.0], &[0.0], &[1.0], &Cancel::new(&stop))
        .unwrap_err();
    assert!(matches!(e, IdentifyError::Interrupted(Interrupted)), "{e:?}");
    // stopped part-way through the Stribeck-speed search, after several polling budgets
    let later = StopAt::new(3);
    let hook = later.hook();
    let many: Vec<FrictionSample> = (1..20_000)
        .flat_map(|k| [1e-5 * k as f64, -1e-5 * k as f64])
        .map(|speed| FrictionSample { speed, force: f.force(speed) })
        .collect();
    let e = identify_friction(&many, &FrictionFitOptions::default(), &Cancel::new(&hook)).unwrap_err();
    assert!(matches!(e, IdentifyError::Interrupted(Interrupted)), "{e:?}");
    assert_eq!(later.calls.get(), 3);
}
