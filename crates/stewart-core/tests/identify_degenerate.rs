//! Identification is honest: data that cannot determine the parameters are
//! refused with the cause, data of any finite magnitude are fitted (or
//! refused), the residuals reported are those of the returned fit, and no
//! standard error is a false 0.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stewart_core::cancel::Cancel;
use stewart_core::design::identify::{
    FrictionFit, FrictionFitOptions, FrictionSample, IdentifyError, LeakageModel, MIN_GRAM_EIGENVALUE, ValveFit,
    ValveFitOptions, ValvePoint, constrained_least_squares, identify_friction, identify_valve, valve_catalogue_flow,
};
use stewart_core::hydraulics::{Friction, FrictionSide, LPM_PER_SQRT_BAR};

fn friction(samples: &[FrictionSample], options: &FrictionFitOptions) -> Result<FrictionFit, IdentifyError> {
    identify_friction(samples, options, &Cancel::never())
}

fn valve(points: &[ValvePoint], options: &ValveFitOptions) -> Result<ValveFit, IdentifyError> {
    identify_valve(points, options, &Cancel::never())
}

/// Exact samples of `f` at 24 log-spaced speeds per side, 0.2 mm/s to 0.36 m/s.
fn friction_samples(f: &Friction) -> Vec<FrictionSample> {
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        for k in 0..24 {
            let speed = sign * 2e-4 * 1.4f64.powi(k);
            out.push(FrictionSample { speed, force: f.force(speed) });
        }
    }
    out
}

/// Exact catalogue points at 5 pressure drops and 11 commands.
fn catalogue(cv: f64, cl: f64) -> Vec<ValvePoint> {
    let mut out = Vec::new();
    for dp_bar in [5.0, 20.0, 50.0, 70.0, 100.0] {
        for k in 0..=10 {
            let mut p = ValvePoint { pressure_drop: dp_bar * 1e5, command: k as f64, flow: 0.0 };
            p.flow = valve_catalogue_flow(cv, cl, 0.5, &p);
            out.push(p);
        }
    }
    out
}

/// RMS and largest |residual| recomputed from the data and the model's values.
fn residuals(data: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let r: Vec<f64> = data.map(|(y, model)| y - model).collect();
    let rms = (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt();
    (rms, r.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

#[test]
fn one_speed_per_side_is_refused_naming_the_side() {
    // three samples per side, all at one speed: b, Fc and Fs are not determined
    let mut samples = Vec::new();
    for force in [100.0, 101.0, 99.0] {
        samples.push(FrictionSample { speed: 0.1, force });
        samples.push(FrictionSample { speed: -0.1, force: -force / 2.0 });
    }
    for options in
        [FrictionFitOptions::default(), FrictionFitOptions { stribeck_speed: Some(0.02), ..Default::default() }]
    {
        let e = friction(&samples, &options).unwrap_err();
        assert!(matches!(e, IdentifyError::TooFewDistinct { got: 1, needed: 3, .. }), "{e:?}");
        assert!(e.to_string().contains("extension samples (speed > 0)"), "{e}");
    }
    // distinct speeds on extension only: the retraction side is named
    let mut samples: Vec<FrictionSample> =
        (1..=5).map(|k| FrictionSample { speed: 0.05 * k as f64, force: 50.0 + 100.0 * k as f64 }).collect();
    samples.extend((0..5).map(|_| FrictionSample { speed: -0.1, force: -60.0 }));
    let e = friction(&samples, &FrictionFitOptions::default()).unwrap_err();
    assert!(e.to_string().contains("retraction samples (speed < 0)"), "{e}");
    // three distinct speeds per side fix the linear parameters but not v_s as well
    let f = Friction::default();
    let samples: Vec<FrictionSample> = [0.01, 0.05, 0.2, -0.01, -0.05, -0.2]
        .into_iter()
        .map(|speed| FrictionSample { speed, force: f.force(speed) })
        .collect();
    let e = friction(&samples, &FrictionFitOptions::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::TooFewDistinct { got: 6, needed: 7, .. }), "{e:?}");
    let fixed = FrictionFitOptions { stribeck_speed: Some(f.stribeck_speed), ..Default::default() };
    let fit = friction(&samples, &fixed).unwrap();
    // as many samples as parameters per side: an exact fit, with unknown (not zero) standard errors
    for (got, want) in fit.extension.iter().zip([f.extension.viscous, f.extension.coulomb, f.extension.breakaway]) {
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }
    assert!(fit.extension_std.iter().chain(&fit.retraction_std).all(|s| s.is_nan()), "{fit:?}");
}

#[test]
fn identical_valve_points_are_refused() {
    let p = ValvePoint { pressure_drop: 70e5, command: 6.0, flow: 2e-4 };
    let e = valve(&[p, p, p], &ValveFitOptions::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::TooFewDistinct { got: 1, needed: 2, .. }), "{e:?}");
    assert!(e.to_string().contains("c_v and c_l"), "{e}");
    // openings that differ by a few ulps of the regressors: nearly proportional columns
    let points: Vec<ValvePoint> = (0..3).map(|k| ValvePoint { command: 6.0 + 1e-9 * k as f64, ..p }).collect();
    let e = valve(&points, &ValveFitOptions::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::RankDeficient { .. }), "{e:?}");
    // with tied leakage, commands that all sit in the dead band and no leakage leave c_v undetermined
    let dead: Vec<ValvePoint> = (0..3).map(|k| ValvePoint { command: 0.1 * k as f64, ..p }).collect();
    let tied = ValveFitOptions { leakage: LeakageModel::Fraction(0.0), ..Default::default() };
    assert!(matches!(valve(&dead, &tied).unwrap_err(), IdentifyError::TooFewData { got: 0, .. }));
}

#[test]
fn rank_deficient_normal_equations_are_flagged_not_given_zero_errors() {
    // the second column is twice the first
    let a = [1.0, 2.0, 2.0, 4.0, 3.0, 6.0, 4.0, 8.0];
    let y = [1.0, 2.1, 2.9, 4.2];
    let inf = [f64::INFINITY; 2];
    let s = constrained_least_squares(&a, 2, &y, &[f64::NEG_INFINITY; 2], &inf, &Cancel::never()).unwrap();
    assert!(s.min_gram_eigenvalue < MIN_GRAM_EIGENVALUE, "{s:?}");
    assert!(s.std_errors.iter().all(|e| e.is_nan()), "{s:?}");
    // independent columns: the eigenvalue of the normalised Gram matrix, by hand, 1 − |cos θ|
    let a = [1.0, 0.0, 1.0, 1.0];
    let s = constrained_least_squares(&a, 2, &[1.0, 2.0], &[f64::NEG_INFINITY; 2], &inf, &Cancel::never()).unwrap();
    assert!((s.min_gram_eigenvalue - (1.0 - 0.5f64.sqrt())).abs() < 1e-12, "{s:?}");
}

#[test]
fn data_near_the_top_of_f64_are_fitted_to_their_coefficients() {
    // flows near 1e300 m³/s: their squares overflow, the fit must not
    let (cv, cl) = (1e296, 2e295);
    let points = catalogue(cv, cl);
    assert!(points.iter().any(|p| p.flow > 1e299));
    let fit = valve(&points, &ValveFitOptions::default()).unwrap();
    assert!((fit.flow_coefficient / cv - 1.0).abs() < 1e-9, "{fit:?}");
    assert!((fit.leakage_coefficient / cl - 1.0).abs() < 1e-9, "{fit:?}");
    assert!(fit.residual_rms.is_finite() && fit.residual_rms <= 1e-9 * 1e300, "{fit:?}");
    // forces near 1e300 N
    let s = 1e298;
    let truth = Friction {
        extension: FrictionSide { viscous: 5.0 * s, coulomb: 0.4 * s, breakaway: 1.2 * s },
        retraction: FrictionSide { viscous: 8.0 * s, coulomb: 0.25 * s, breakaway: 0.9 * s },
        stribeck_speed: 0.02,
        ..Friction::default()
    };
    let fit = friction(&friction_samples(&truth), &FrictionFitOptions::default()).unwrap();
    let want = [5.0, 0.4, 1.2, 8.0, 0.25, 0.9].map(|v| v * s);
    for (got, want) in fit.extension.iter().chain(&fit.retraction).zip(want) {
        assert!((got / want - 1.0).abs() < 1e-3, "{got:e} vs {want:e}");
    }
    assert!(fit.residual_rms.is_finite() && fit.residual_max.is_finite(), "{fit:?}");
}

#[test]
fn residuals_are_those_of_the_returned_fit() {
    let mut rng = StdRng::seed_from_u64(5);
    let truth = Friction::default();
    let mut samples = friction_samples(&truth);
    for s in &mut samples {
        s.force += 3.0 * (rng.random::<f64>() - 0.5);
    }
    let fit = friction(&samples, &FrictionFitOptions::default()).unwrap();
    let (rms, max) = residuals(samples.iter().map(|s| (s.force, fit.friction.force(s.speed))));
    assert!((fit.residual_rms - rms).abs() <= 1e-12 * rms && (fit.residual_max - max).abs() <= 1e-12 * max);
    // a bound that binds: the clamped c_v's residuals, not the unconstrained optimum's
    let cv = 0.3 * LPM_PER_SQRT_BAR;
    let points = catalogue(cv, 0.05 * LPM_PER_SQRT_BAR);
    let capped = ValveFitOptions { flow_coefficient_bounds: [0.0, 0.5 * cv], ..Default::default() };
    let fit = valve(&points, &capped).unwrap();
    assert_eq!(fit.flow_coefficient, 0.5 * cv);
    let model = |p: &ValvePoint| valve_catalogue_flow(fit.flow_coefficient, fit.leakage_coefficient, 0.5, p);
    let (rms, max) = residuals(points.iter().map(|p| (p.flow, model(p))));
    assert!(
        rms > 0.0 && (fit.residual_rms - rms).abs() <= 1e-12 * rms && (fit.residual_max - max).abs() <= 1e-12 * max
    );
    // c_v on its bound has no linearised standard error: unknown, not 0
    assert!(fit.flow_coefficient_std.is_nan(), "{fit:?}");
}

#[test]
fn tied_leakage_has_the_error_of_its_tie() {
    let mut rng = StdRng::seed_from_u64(9);
    let mut points = catalogue(0.27 * LPM_PER_SQRT_BAR, 0.0);
    for p in &mut points {
        p.flow *= 1.0 + 0.02 * (rng.random::<f64>() - 0.5);
    }
    let tied = ValveFitOptions { leakage: LeakageModel::Fraction(0.2), ..Default::default() };
    let fit = valve(&points, &tied).unwrap();
    // c_l = κ c_v, so σ(c_l) = κ σ(c_v) = (c_l / c_v) σ(c_v), and that is not 0
    let kappa = fit.leakage_coefficient / fit.flow_coefficient;
    assert!(fit.flow_coefficient_std > 0.0);
    assert!(
        (fit.leakage_coefficient_std - kappa * fit.flow_coefficient_std).abs() <= 1e-12 * fit.leakage_coefficient_std
    );
}
