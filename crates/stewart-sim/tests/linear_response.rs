//! The linear model against the nonlinear plant it linearises: both
//! integrated over a small current step from rest.

use nalgebra::{DMatrix, DVector};
use stewart_core::hydraulics::Friction;
use stewart_core::kinematics::leg_lengths;
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Output, Plant, linearize};
use stewart_sim::step;

/// RK4 on `ż = A z + B u` with `u` held.
fn linear_run(a: &DMatrix<f64>, b: &DMatrix<f64>, u: &DVector<f64>, dt: f64, n: usize) -> Vec<DVector<f64>> {
    let bu = b * u;
    let f = |z: &DVector<f64>| a * z + &bu;
    let mut z = DVector::zeros(a.nrows());
    let mut out = vec![z.clone()];
    for _ in 0..n {
        let k1 = f(&z);
        let k2 = f(&(&z + &k1 * (0.5 * dt)));
        let k3 = f(&(&z + &k2 * (0.5 * dt)));
        let k4 = f(&(&z + &k3 * dt));
        z += (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
        out.push(z.clone());
    }
    out
}

/// Worst relative disagreement of the leg lengths and chamber pressures
/// over a 0.05 mA step of leg 1 for 20 ms from the hydraulic equilibrium at
/// neutral: max |Δy_linear − Δy_nonlinear| over max |Δy_nonlinear|, per
/// quantity, of the quantities that move.
fn step_disagreement(plant: &Plant, step_a: f64) -> (f64, f64) {
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let lin = linearize(plant, &s0, &Input::new(hold), &[Output::LegLengths, Output::Pressures]).unwrap();
    let du = Vec6::new(step_a, 0.0, 0.0, 0.0, 0.0, 0.0);
    let dt = 1e-5;
    let n = 2000;
    let linear = linear_run(&lin.a, &lin.b, &DVector::from_column_slice(du.as_slice()), dt, n);
    let l0 = leg_lengths(plant.geometry(), &s0.pose);
    let input = Input::new(hold + du);
    let mut s = s0;
    let (mut err_l, mut peak_l, mut err_p, mut peak_p) = (Vec6::zeros(), Vec6::zeros(), [0.0; 12], [0.0; 12]);
    for z in linear.iter().skip(1) {
        s = step(plant, &s, &input, dt);
        let y = &lin.c * z;
        let dl = leg_lengths(plant.geometry(), &s.pose) - l0;
        for i in 0..6 {
            err_l[i] = f64::max(err_l[i], (y[i] - dl[i]).abs());
            peak_l[i] = f64::max(peak_l[i], dl[i].abs());
        }
        for k in 0..12 {
            let dp = s.pressures[k / 2][k % 2] - s0.pressures[k / 2][k % 2];
            err_p[k] = f64::max(err_p[k], (y[6 + k] - dp).abs());
            peak_p[k] = f64::max(peak_p[k], dp.abs());
        }
    }
    let worst_l = (0..6).map(|i| err_l[i] / peak_l[i]).fold(0.0, f64::max);
    let worst_p = (0..12).map(|k| err_p[k] / peak_p[k]).fold(0.0, f64::max);
    eprintln!("step {step_a:e} A: disagreement lengths {worst_l:.2e}, pressures {worst_p:.2e}");
    (worst_l, worst_p)
}

#[test]
fn small_current_step_linear_and_nonlinear_agree() {
    // without friction, a 0.05 mA step away from the valve's null (the hold
    // is −0.028 mA; the opening law has a kink at 0 mA, module docs of
    // `plant::linear`): agreement to 0.5 % (measured 0.27 % and 0.41 %)
    let mut p = Plant::davliakos2008().params().clone();
    p.friction = Friction::none();
    let (l, pr) = step_disagreement(&Plant::new(p.clone()).unwrap(), -5e-5);
    assert!(l < 0.005 && pr < 0.006, "without friction: lengths {l}, pressures {pr}");
    // across the null, the two slopes of the opening law differ by √(ps − p1) : √(p1 − pT)
    let (l, _) = step_disagreement(&Plant::new(p.clone()).unwrap(), 5e-5);
    assert!(l > 0.01 && l < 0.05, "across the null: lengths {l}");
    // friction alike on both sides (no kink at rest), legs slower than its regularisation speed
    let side = Friction::default().extension;
    p.friction = Friction { retraction: side, ..Friction::default() };
    let (l, pr) = step_disagreement(&Plant::new(p).unwrap(), -5e-6);
    assert!(l < 0.01 && pr < 0.01, "with friction: lengths {l}, pressures {pr}");
    // the preset's friction differs by side: its slope at rest is the mean of the two
    let (l, _) = step_disagreement(&Plant::davliakos2008(), -5e-6);
    assert!(l > 0.02, "the preset's friction: lengths {l}");
}
