//! Identification recovers known parameters from synthetic noisy data, with
//! the physical sign constraints enforced, and reads the sample CSV files
//! back to the values they were generated with.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stewart_core::cancel::Cancel;
use stewart_core::design::identify::{
    FrictionFitOptions, FrictionSample, LeakageModel, ValveFitOptions, ValvePoint, constrained_least_squares,
    friction_samples_from_csv, identify_friction, identify_valve, valve_catalogue_flow, valve_points_from_csv,
};
use stewart_core::hydraulics::{Friction, FrictionSide};
use stewart_core::hydraulics::{LPM_PER_SQRT_BAR, ProportionalValve};

/// A standard normal deviate (Box–Muller), so the test needs only `rand`.
fn gauss(rng: &mut StdRng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn catalogue(cv: f64, cl: f64, e0: f64, noise: f64, seed: u64) -> Vec<ValvePoint> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for dp_bar in [5.0, 10.0, 20.0, 35.0, 50.0, 70.0, 100.0] {
        for k in 0..=20 {
            let e = if k % 2 == 0 { 0.5 * k as f64 } else { -0.5 * k as f64 };
            let mut p = ValvePoint { pressure_drop: dp_bar * 1e5, command: e, flow: 0.0 };
            p.flow = valve_catalogue_flow(cv, cl, e0, &p) * (1.0 + noise * gauss(&mut rng));
            out.push(p);
        }
    }
    out
}

#[test]
fn valve_coefficients_from_exact_data() {
    let cv = 0.31 * LPM_PER_SQRT_BAR;
    let cl = 0.05 * LPM_PER_SQRT_BAR;
    let fit = identify_valve(&catalogue(cv, cl, 0.5, 0.0, 1), &ValveFitOptions::default(), &Cancel::never()).unwrap();
    assert!((fit.flow_coefficient / cv - 1.0).abs() < 1e-7, "{fit:?}");
    assert!((fit.leakage_coefficient / cl - 1.0).abs() < 1e-6, "{fit:?}");
    assert!(fit.residual_rms < 1e-12);
}

#[test]
fn valve_coefficients_from_noisy_data() {
    // [Bose]'s valve: c_v = 0.27 L/min/V/√bar, 20 % leakage; 2 % noise on every flow
    let bose = ProportionalValve::bose();
    let (cv, cl) = (bose.flow_coefficient, bose.leakage_coefficient);
    let points = catalogue(cv, cl, 0.5, 0.02, 7);
    let fit = identify_valve(&points, &ValveFitOptions::default(), &Cancel::never()).unwrap();
    assert!((fit.flow_coefficient / cv - 1.0).abs() < 0.02, "c_v {}", fit.flow_coefficient);
    assert!((fit.leakage_coefficient / cl - 1.0).abs() < 0.05, "c_l {}", fit.leakage_coefficient);
    assert!((fit.leakage_fraction - 0.2).abs() < 0.01);
    // within a few standard errors of the truth
    assert!((fit.flow_coefficient - cv).abs() < 4.0 * fit.flow_coefficient_std);
    // [Bose]'s way: leakage tied to c_v by the 20 % fraction, one parameter
    let tied = ValveFitOptions { leakage: LeakageModel::Fraction(0.2), ..ValveFitOptions::default() };
    let fit = identify_valve(&points, &tied, &Cancel::never()).unwrap();
    assert!((fit.flow_coefficient / cv - 1.0).abs() < 0.01, "c_v {}", fit.flow_coefficient);
    assert!((fit.leakage_coefficient / fit.flow_coefficient - cl / cv).abs() < 1e-12);
}

/// Bounds far from the data's own fit: an upper bound that does not bind
/// leaves the fit as it is (the interior point once stalled on 1e-4 and
/// 1e-3), and a lower bound above the fit is where the fit ends (it once
/// stopped as "infeasible" at 1); both at every scale up to the largest.
#[test]
fn valve_bounds_far_from_the_fit_are_honoured() {
    let bose = ProportionalValve::bose();
    let points = catalogue(bose.flow_coefficient, bose.leakage_coefficient, 0.5, 0.02, 7);
    let fit_within = |lo: f64, hi: f64| {
        let options = ValveFitOptions { flow_coefficient_bounds: [lo, hi], ..ValveFitOptions::default() };
        identify_valve(&points, &options, &Cancel::never()).unwrap_or_else(|e| panic!("[{lo}, {hi}]: {e}"))
    };
    let free = fit_within(0.0, f64::INFINITY);
    for hi in [1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1.0, 1e300] {
        let fit = fit_within(0.0, hi);
        assert!((fit.flow_coefficient / free.flow_coefficient - 1.0).abs() < 1e-9, "max {hi}: {fit:?}");
        assert!((fit.leakage_coefficient / free.leakage_coefficient - 1.0).abs() < 1e-9, "max {hi}: {fit:?}");
    }
    for lo in [1e-7, 1e-6, 1e-4, 1e-2] {
        let fit = fit_within(lo, f64::INFINITY);
        assert_eq!(fit.flow_coefficient, lo, "min {lo}");
        // the leakage then fits what the forced c_v leaves: never below zero
        assert!(fit.leakage_coefficient >= 0.0 && fit.residual_rms.is_finite(), "min {lo}: {fit:?}");
        let both = fit_within(lo, 10.0 * lo);
        assert_eq!(both.flow_coefficient, lo, "[{lo}, {}]", 10.0 * lo);
    }
}

#[test]
fn valve_leakage_stays_non_negative() {
    // flows with an offset below the model: unconstrained least squares would give c_l < 0
    let cv = 0.27 * LPM_PER_SQRT_BAR;
    let mut points = catalogue(cv, 0.0, 0.5, 0.0, 3);
    for p in &mut points {
        p.flow = (p.flow - 0.2 * 1e-3 / 60.0 * (0.5 * p.pressure_drop / 1e5).sqrt()).max(0.0);
    }
    // the unconstrained solution of the same problem, by the normal equations
    let rows: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let x = (0.5 * p.pressure_drop).sqrt();
            [(p.command.abs() - 0.5).max(0.0) * x, 2.0 * x]
        })
        .collect();
    let (mut ata, mut aty) = ([[0.0; 2]; 2], [0.0; 2]);
    for (r, p) in rows.iter().zip(&points) {
        for i in 0..2 {
            aty[i] += r[i] * p.flow;
            for j in 0..2 {
                ata[i][j] += r[i] * r[j];
            }
        }
    }
    let det = ata[0][0] * ata[1][1] - ata[0][1] * ata[1][0];
    let cl_free = (ata[0][0] * aty[1] - ata[1][0] * aty[0]) / det;
    assert!(cl_free < 0.0, "the constraint must matter here: {cl_free}");
    let fit = identify_valve(&points, &ValveFitOptions::default(), &Cancel::never()).unwrap();
    assert_eq!(fit.leakage_coefficient, 0.0);
    assert!(fit.flow_coefficient > 0.0);
    // on the bound c_v alone fits: c_v = Σ a0 y / Σ a0²
    let cv_bound = rows.iter().zip(&points).map(|(r, p)| r[0] * p.flow).sum::<f64>()
        / rows.iter().map(|r| r[0] * r[0]).sum::<f64>();
    assert!((fit.flow_coefficient / cv_bound - 1.0).abs() < 1e-6, "{} vs {cv_bound}", fit.flow_coefficient);
    // the same with a loose upper bound on c_v beside the active one on c_l
    for hi in [1e-4, 1e-3] {
        let options = ValveFitOptions { flow_coefficient_bounds: [0.0, hi], ..ValveFitOptions::default() };
        let loose = identify_valve(&points, &options, &Cancel::never()).unwrap_or_else(|e| panic!("max {hi}: {e}"));
        assert_eq!(loose.leakage_coefficient, 0.0, "max {hi}");
        assert!((loose.flow_coefficient / fit.flow_coefficient - 1.0).abs() < 1e-9, "max {hi}: {loose:?}");
    }
}

fn friction_samples(f: &Friction, noise: f64, seed: u64) -> Vec<FrictionSample> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        let mut v = 2e-4;
        while v < 0.4 {
            let speed = sign * v;
            out.push(FrictionSample { speed, force: f.force(speed) + noise * gauss(&mut rng) });
            v *= 1.15;
        }
    }
    out
}

#[test]
fn friction_from_exact_data() {
    let truth = Friction {
        extension: FrictionSide { viscous: 500.0, coulomb: 40.0, breakaway: 120.0 },
        retraction: FrictionSide { viscous: 800.0, coulomb: 25.0, breakaway: 90.0 },
        stribeck_speed: 0.02,
        ..Friction::default()
    };
    let fit =
        identify_friction(&friction_samples(&truth, 0.0, 1), &FrictionFitOptions::default(), &Cancel::never()).unwrap();
    assert!((fit.stribeck_speed / 0.02 - 1.0).abs() < 1e-4, "{}", fit.stribeck_speed);
    for (got, want) in
        fit.extension.iter().zip([500.0, 40.0, 120.0]).chain(fit.retraction.iter().zip([800.0, 25.0, 90.0]))
    {
        assert!((got - want).abs() < 1e-3 * want, "{got} vs {want}");
    }
}

#[test]
fn friction_from_noisy_data() {
    // [D&P] Fig. 6 values (docs/model.md §7), 3 N of noise
    let truth = Friction::default();
    let fit = identify_friction(&friction_samples(&truth, 3.0, 11), &FrictionFitOptions::default(), &Cancel::never())
        .unwrap();
    let (e, r) = (truth.extension, truth.retraction);
    assert!((fit.extension[0] / e.viscous - 1.0).abs() < 0.02, "{:?}", fit.extension);
    assert!((fit.retraction[0] / r.viscous - 1.0).abs() < 0.02, "{:?}", fit.retraction);
    assert!((fit.extension[1] - e.coulomb).abs() < 5.0 && (fit.retraction[1] - r.coulomb).abs() < 5.0);
    assert!((fit.extension[2] - e.breakaway).abs() < 8.0 && (fit.retraction[2] - r.breakaway).abs() < 8.0);
    assert!((fit.stribeck_speed / truth.stribeck_speed - 1.0).abs() < 0.1, "{}", fit.stribeck_speed);
    assert!(fit.residual_rms < 4.0);
    // the fitted curve is a valid friction model
    fit.friction.validate().unwrap();
}

#[test]
fn friction_signs_are_constraints() {
    // a curve that rises towards rest (Fs < Fc) and a side with negative slope: the fit may not
    // flip signs, so Fs = Fc and b = 0 sit on their bounds
    let mut samples = Vec::new();
    for k in 1..40 {
        let v = 0.01 * k as f64;
        let rising = 60.0 - 40.0 * (-(v / 0.02f64).powi(2)).exp();
        samples.push(FrictionSample { speed: v, force: 300.0 * v + rising });
        samples.push(FrictionSample { speed: -v, force: -(50.0 - 20.0 * v) });
    }
    let fit = identify_friction(
        &samples,
        &FrictionFitOptions { stribeck_speed: Some(0.02), ..Default::default() },
        &Cancel::never(),
    )
    .unwrap();
    assert_eq!(fit.extension[2], fit.extension[1], "Fs = Fc on extension: {:?}", fit.extension);
    assert_eq!(fit.retraction[0], 0.0, "b = 0 on retraction: {:?}", fit.retraction);
    assert!(fit.extension.iter().chain(fit.retraction.iter()).all(|p| *p >= 0.0));
    fit.friction.validate().unwrap();
}

#[test]
fn too_few_data_and_bad_values() {
    let few = vec![FrictionSample { speed: 0.1, force: 80.0 }, FrictionSample { speed: -0.1, force: -80.0 }];
    assert!(
        identify_friction(&few, &FrictionFitOptions::default(), &Cancel::never())
            .unwrap_err()
            .to_string()
            .contains("need at least 3")
    );
    let bad = [ValvePoint { pressure_drop: -1.0, command: 1.0, flow: 1e-4 }];
    let e = identify_valve(&bad, &ValveFitOptions::default(), &Cancel::never()).unwrap_err();
    assert!(e.to_string().contains("points[0].pressure_drop"), "{e}");
    assert!(constrained_least_squares(&[1.0, 2.0], 2, &[1.0, 2.0], &[0.0; 2], &[1.0; 2], &Cancel::never()).is_err());
}

#[test]
fn sample_files_give_back_their_generating_values() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data");
    // valve_catalogue.csv: c_v = 0.27 L/min/V/√bar, 20 % leakage, 2 % noise (its header)
    let points = valve_points_from_csv(&std::fs::read_to_string(dir.join("valve_catalogue.csv")).unwrap()).unwrap();
    assert_eq!(points.len(), 44);
    let tied = ValveFitOptions { leakage: LeakageModel::Fraction(0.2), ..ValveFitOptions::default() };
    let fit = identify_valve(&points, &tied, &Cancel::never()).unwrap();
    let cv = 0.27 * LPM_PER_SQRT_BAR;
    assert!((fit.flow_coefficient / cv - 1.0).abs() < 0.02, "{}", fit.flow_coefficient);
    let free = identify_valve(&points, &ValveFitOptions::default(), &Cancel::never()).unwrap();
    assert!((free.flow_coefficient / cv - 1.0).abs() < 0.03, "{}", free.flow_coefficient);
    assert!((free.leakage_fraction - 0.2).abs() < 0.02);
    // friction_samples.csv: [D&P] values, v_s = 10 mm/s, 3 N noise (its header)
    let s = friction_samples_from_csv(&std::fs::read_to_string(dir.join("friction_samples.csv")).unwrap()).unwrap();
    let fit = identify_friction(&s, &FrictionFitOptions::default(), &Cancel::never()).unwrap();
    let want = Friction::default();
    assert!((fit.extension[0] / want.extension.viscous - 1.0).abs() < 0.03);
    assert!((fit.retraction[0] / want.retraction.viscous - 1.0).abs() < 0.03);
    assert!((fit.extension[2] - want.extension.breakaway).abs() < 10.0);
    assert!((fit.retraction[2] - want.retraction.breakaway).abs() < 10.0);
    assert!((fit.stribeck_speed - 0.010).abs() < 0.002);
}
