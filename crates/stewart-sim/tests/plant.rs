//! The plant integrated over time (RK4, the open loop) against independent
//! truths: ballistics, torque-free spin, chamber dynamics, energy balances.

use stewart_core::dynamics::{GRAVITY, MassProperties, platform_acceleration};
use stewart_core::hydraulics::Friction;
use stewart_core::hydraulics::{Cylinder, Supply, Valve};
use stewart_core::kinematics::inverse_kinematics;
use stewart_core::math::{Mat3, Vec3, Vec6, so3_exp};
use stewart_core::plant::{Input, Plant, State};
use stewart_core::{Pose, Twist};
use stewart_sim::{rk4, run_open_loop, step};

/// Rigid body only: `[p, q(wxyz), v, ω]` under a wrench function.
fn body_rate(body: &MassProperties, x: &[f64; 13], wrench: impl Fn(&Pose) -> Vec6) -> [f64; 13] {
    let q = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(x[3], x[4], x[5], x[6]));
    let pose = Pose::new(Vec3::new(x[0], x[1], x[2]), q);
    let tw = Twist::new(Vec3::new(x[7], x[8], x[9]), Vec3::new(x[10], x[11], x[12]));
    let (a, al) = platform_acceleration(body, &pose, &tw, &wrench(&pose));
    let w = tw.angular;
    let qd = nalgebra::Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z) * q.quaternion();
    [x[7], x[8], x[9], qd.w, qd.i, qd.j, qd.k, a.x, a.y, a.z, al.x, al.y, al.z]
}

fn body_state(x: &[f64; 13]) -> (Pose, Twist) {
    let q = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(x[3], x[4], x[5], x[6]));
    (Pose::new(Vec3::new(x[0], x[1], x[2]), q), Twist::new(Vec3::new(x[7], x[8], x[9]), Vec3::new(x[10], x[11], x[12])))
}

#[test]
fn free_fall_matches_ballistics_and_conserves_energy() {
    let body = MassProperties::davliakos2008();
    let mut x = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.3, -0.2, 2.0, 0.0, 0.0, 0.0];
    let dt = 1e-3;
    let e0 = {
        let (p, t) = body_state(&x);
        body.kinetic_energy(&p, &t) + body.potential_energy(&p)
    };
    for _ in 0..1000 {
        x = rk4(&x, dt, |s| body_rate(&body, s, |_| Vec6::zeros()));
    }
    let t = 1.0;
    // z = z0 + v0 t − g t²/2 exactly (RK4 is exact on quadratics)
    assert!((x[2] - (1.0 + 2.0 * t - 0.5 * GRAVITY * t * t)).abs() < 1e-12);
    assert!((x[0] - 0.3).abs() < 1e-12 && (x[1] + 0.2).abs() < 1e-12);
    let (p, tw) = body_state(&x);
    let e1 = body.kinetic_energy(&p, &tw) + body.potential_energy(&p);
    assert!((e1 - e0).abs() < 1e-9 * e0.abs(), "{e0} → {e1}");
}

#[test]
fn torque_free_spin_conserves_energy_and_momentum_with_gyroscopic_term() {
    let body = MassProperties::new(300.0, Mat3::new(20.0, 0.0, 0.0, 0.0, 30.0, 0.0, 0.0, 0.0, 50.0)).unwrap();
    // near the intermediate axis, so the gyroscopic term tumbles the body
    let mut x = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05, 2.0, 0.05];
    let (p0, t0) = body_state(&x);
    // gravity acts on the centre of mass only: total energy and the angular momentum about the CoM are conserved
    let energy = |p: &Pose, t: &Twist| body.kinetic_energy(p, t) + body.potential_energy(p);
    let (e0, h0) = (energy(&p0, &t0), body.angular_momentum(&p0, &t0));
    let mut max_dir_change: f64 = 0.0;
    for _ in 0..5000 {
        x = rk4(&x, 1e-3, |s| body_rate(&body, s, |_| Vec6::zeros()));
        let (_, t) = body_state(&x);
        max_dir_change = max_dir_change.max((t.angular.normalize() - t0.angular.normalize()).norm());
    }
    let (p, t) = body_state(&x);
    let (e, h) = (energy(&p, &t), body.angular_momentum(&p, &t));
    assert!((e - e0).abs() < 1e-9 * body.kinetic_energy(&p, &t), "energy {e0} → {e}");
    assert!((h - h0).norm() < 1e-7 * h0.norm(), "momentum {h0} → {h}");
    // ω in W is not constant: without the ω × Iω term it would be
    assert!(max_dir_change > 0.1, "{max_dir_change}");
}

#[test]
fn static_leg_forces_hold_the_platform() {
    let plant = Plant::davliakos2008();
    let g = plant.geometry().clone();
    let pose = Pose::new(Vec3::new(0.05, -0.03, 1.3), so3_exp(&Vec3::new(0.1, -0.05, 0.2)));
    let f = plant.static_leg_forces(&pose).unwrap();
    // J⁻ᵀ of the weight, by an independent dense solve
    let jt = stewart_core::jacobian(&g, &pose).transpose();
    let want = jt.lu().solve(&Vec6::new(0.0, 0.0, 300.0 * GRAVITY, 0.0, 0.0, 0.0)).unwrap();
    assert!((f - want).norm() < 1e-9);
    let body = *plant.body();
    let q = pose.orientation.quaternion();
    let mut x = [pose.position.x, pose.position.y, pose.position.z, q.w, q.i, q.j, q.k, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..1000 {
        x = rk4(&x, 1e-3, |s| body_rate(&body, s, |p| inverse_kinematics(&g, p).wrench(&f)));
    }
    let (p, _) = body_state(&x);
    assert!((p.position - pose.position).norm() < 1e-12);
    assert!((p.orientation.inverse() * pose.orientation).angle() < 1e-12);
}

/// One leg's chambers with the piston held: integrate the pressures alone.
fn chamber_rk4(c: &Cylinder, v: &Valve, sup: &Supply, i: f64, p: [f64; 2], s: f64, dt: f64, n: usize) -> [f64; 2] {
    let mut x = p;
    for _ in 0..n {
        x = rk4(&x, dt, |x| {
            let f = v.flows(i, x[0], x[1], sup, sup.pressure);
            c.pressure_rates(x[0], x[1], s, 0.0, f.cap_in, f.rod_out).pressure_rates
        });
    }
    x
}

#[test]
fn blocked_ports_settle_at_bridge_null() {
    let plant = Plant::davliakos2008();
    let c = Cylinder { internal_leakage: 0.0, ..*plant.cylinder() };
    let (v, sup) = (*plant.valve(), *plant.supply());
    // at i = 0 every orifice is K01: the null pressure is (ps + pT)/2 in both chambers
    let p = chamber_rk4(&c, &v, &sup, 0.0, [10e5, 60e5], 0.4, 1e-4, 200_000);
    let null = 0.5 * (70e5 + 1e5);
    assert!((p[0] - null).abs() < 1.0 && (p[1] - null).abs() < 1.0, "{p:?}");
    // at a small current, K13 √(ps − p1) = K24 √(p1 − pT)
    let i = 1e-4;
    let (k13, k24) = v.openings(i);
    let p1 = (k13 * k13 * 70e5 + k24 * k24 * 1e5) / (k13 * k13 + k24 * k24);
    let p2 = (k24 * k24 * 70e5 + k13 * k13 * 1e5) / (k13 * k13 + k24 * k24);
    let p = chamber_rk4(&c, &v, &sup, i, [null, null], 0.4, 1e-4, 100_000);
    assert!((p[0] - p1).abs() < 10.0 && (p[1] - p2).abs() < 10.0, "{p:?} vs {p1} {p2}");
}

#[test]
fn single_leg_hydraulic_natural_frequency() {
    // a mass on one vertical cylinder with blocked ports: ω_h² = β (A1²/V1 + A2²/V2) / m
    let plant = Plant::davliakos2008();
    let c = Cylinder { internal_leakage: 0.0, ..*plant.cylinder() };
    let m = 50.0;
    let s0 = 0.3;
    let (v1, v2) = c.volumes(s0);
    let wh = (c.bulk_modulus * (c.cap_area.powi(2) / v1 + c.rod_area.powi(2) / v2) / m).sqrt();
    // pressures that balance the weight, then a 1 mm/s kick
    let p2 = 20e5;
    let p1 = (m * GRAVITY + c.rod_area * p2) / c.cap_area;
    let mut x = [s0, 1e-3, p1, p2];
    let rate = |x: &[f64; 4]| {
        let [d1, d2] = c.pressure_rates(x[2], x[3], x[0], x[1], 0.0, 0.0).pressure_rates;
        [x[1], (c.piston_force(x[2], x[3]) - m * GRAVITY) / m, d1, d2]
    };
    let dt = 1e-6;
    let mut crossings = Vec::new();
    let mut t = 0.0;
    while crossings.len() < 21 {
        let prev = x[1];
        x = rk4(&x, dt, rate);
        t += dt;
        if prev > 0.0 && x[1] <= 0.0 || prev < 0.0 && x[1] >= 0.0 {
            crossings.push(t);
        }
    }
    let period = (crossings[20] - crossings[0]) / 10.0;
    let w = 2.0 * std::f64::consts::PI / period;
    assert!((w - wh).abs() < 2e-3 * wh, "measured {w} rad/s, linearised {wh} rad/s");
}

fn smooth_plant() -> Plant {
    let mut p = Plant::davliakos2008().params().clone();
    p.friction = Friction::none();
    Plant::new(p).unwrap()
}

fn run_to(plant: &Plant, s0: &State, currents: Vec6, dt: f64, t: f64) -> State {
    let mut s = *s0;
    let n = (t / dt).round() as usize;
    for _ in 0..n {
        s = step(plant, &s, &Input::new(currents), dt);
    }
    s
}

#[test]
fn rk4_is_fourth_order_on_the_plant() {
    let plant = smooth_plant();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let i = hold + Vec6::new(0.004, 0.003, 0.002, 0.003, 0.004, 0.002);
    let t = 0.05;
    let reference = run_to(&plant, &s0, i, 1.25e-5, t);
    // the pressures carry the stiff hydraulic modes: the most sensitive part of the state
    let err = |dt: f64| {
        let s = run_to(&plant, &s0, i, dt, t);
        let mut e: f64 = 0.0;
        for k in 0..6 {
            e = e.max((s.pressures[k][0] - reference.pressures[k][0]).abs());
            e = e.max((s.pressures[k][1] - reference.pressures[k][1]).abs());
        }
        e
    };
    let (e1, e2, e3) = (err(1e-4), err(5e-5), err(2.5e-5));
    let (r1, r2) = (e1 / e2, e2 / e3);
    eprintln!("RK4 pressure errors {e1:e} {e2:e} {e3:e} Pa, ratios {r1:.2} {r2:.2}");
    assert!(r1 > 12.0 && r1 < 20.0 && r2 > 12.0 && r2 < 20.0, "errors {e1:e} {e2:e} {e3:e}, ratios {r1} {r2}");
}

#[test]
fn energy_balance_closes() {
    // hydraulic: E_in = orifice + leakage + compression + piston work;
    // mechanical: ΔKE + ΔPE = piston − friction + end stops
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let currents = hold + Vec6::new(0.01, -0.004, 0.006, 0.002, -0.008, 0.005);
    let s = run_to(&plant, &s0, currents, 1e-4, 0.5);
    let e = s.energy;
    let hyd = e.hydraulic_in - (e.orifice_loss + e.leakage_loss + e.compression_work + e.piston_work);
    assert!(hyd.abs() < 1e-6 * e.hydraulic_in.abs(), "hydraulic residual {hyd} of {}", e.hydraulic_in);
    let body = plant.body();
    let mech = body.kinetic_energy(&s.pose, &s.twist) + body.potential_energy(&s.pose)
        - body.potential_energy(&s0.pose)
        - (e.piston_work - e.friction_loss + e.end_stop_work);
    assert!(mech.abs() < 1e-6 * e.piston_work.abs().max(1.0), "mechanical residual {mech} of {}", e.piston_work);
    assert!(e.orifice_loss > 0.0 && e.friction_loss > 0.0 && e.hydraulic_in > 0.0);
}

#[test]
fn equilibrium_holds_for_a_second() {
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let s = run_to(&plant, &s0, hold, 1e-4, 1.0);
    let drift = (s.pose.position - s0.pose.position).norm();
    assert!(drift < 1e-6, "drift {drift} m");
    assert!((s.pose.orientation.inverse() * s0.pose.orientation).angle() < 1e-6);
}

#[test]
fn open_loop_rises_sinks_and_creeps() {
    let plant = Plant::davliakos2008();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let z0 = s0.pose.position.z;
    let up = run_to(&plant, &s0, Vec6::repeat(0.005), 1e-4, 0.2);
    assert!(up.pose.position.z > z0 + 0.01, "positive currents rise: {}", up.pose.position.z - z0);
    let down = run_to(&plant, &s0, Vec6::repeat(-0.005), 1e-4, 0.2);
    assert!(down.pose.position.z < z0 - 0.01, "negative currents sink: {}", down.pose.position.z - z0);
    // zero current: the bridge's null pressures (about 900 N per leg) beat the
    // ~560 N weight share, so the platform creeps up as fast as the null leakage allows
    let rec = run_open_loop(&plant, s0, |_| Input::new(Vec6::zeros()), 1e-4, 2.0, 1000);
    let last = rec.last().unwrap().state;
    let creep = (last.pose.position.z - z0) / 2.0;
    assert!(creep > 0.0 && creep < 0.1, "creep {creep} m/s");
    assert!(hold.iter().all(|h| *h < 0.0));
    // chamber pressures sit near the null value (ps + pT)/2, shifted by the load
    let null = 0.5 * (70e5 + 1e5);
    for p in last.pressures {
        assert!((p[0] - null).abs() < 10e5 && (p[1] - null).abs() < 10e5, "{p:?}");
    }
}

#[test]
fn end_stops_at_rated_current_stay_bounded() {
    let plant = Plant::davliakos2008();
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    for i in [0.04, -0.04] {
        let rec = run_open_loop(&plant, s0, |_| Input::new(Vec6::repeat(i)), 1e-4, 2.0, 100);
        for r in &rec {
            assert!(r.state.is_finite());
            for p in r.state.pressures.iter().flatten() {
                assert!(*p >= 0.0 && *p < 1.5 * 70e5, "pressure {p} at t = {} (i = {i})", r.time);
            }
        }
        let last = rec.last().unwrap().state;
        let l = inverse_kinematics(plant.geometry(), &last.pose).lengths;
        let g = plant.geometry();
        for k in 0..6 {
            if i > 0.0 {
                assert!((l[k] - g.max_length()).abs() < 1e-3, "leg {k} at {}", l[k]);
            } else {
                assert!((l[k] - g.min_length()).abs() < 1e-3, "leg {k} at {}", l[k]);
            }
        }
        assert!(last.twist.linear.norm() < 1e-3);
    }
}
