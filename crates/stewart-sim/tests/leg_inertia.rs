//! Massive legs integrated over time (docs/model.md §5): energy conservation
//! of platform and legs, and the plant's equilibrium and energy balance.

use stewart_core::dynamics::inverse_dynamics;
use stewart_core::dynamics::{GRAVITY, LegInertia, MassProperties, platform_acceleration_with_legs};
use stewart_core::hydraulics::{Friction, FrictionModel};
use stewart_core::kinematics::BOSE_DEFAULT_THETA_S;
use stewart_core::kinematics::inverse_kinematics;
use stewart_core::math::{Quat, Vec3, Vec6};
use stewart_core::plant::{Input, Plant, State, derivative};
use stewart_core::trajectory::{DesiredMotion, Trajectory};
use stewart_core::{Geometry, Pose, Twist};
use stewart_sim::{rk4, step};

#[path = "../../stewart-core/tests/common/legs.rs"]
mod legs;
use legs::{heavy_legs, off_neutral};

fn body_state(x: &[f64; 13]) -> (Pose, Twist) {
    let q = Quat::new_normalize(nalgebra::Quaternion::new(x[3], x[4], x[5], x[6]));
    (Pose::new(Vec3::new(x[0], x[1], x[2]), q), Twist::new(Vec3::new(x[7], x[8], x[9]), Vec3::new(x[10], x[11], x[12])))
}

fn to_x(pose: &Pose, twist: &Twist) -> [f64; 13] {
    let (p, q, v, w) = (pose.position, pose.orientation.quaternion(), twist.linear, twist.angular);
    [p.x, p.y, p.z, q.w, q.i, q.j, q.k, v.x, v.y, v.z, w.x, w.y, w.z]
}

/// Platform and legs `[p, q(wxyz), v, ω]` under constant slide forces.
fn rate(g: &Geometry, body: &MassProperties, legs: &LegInertia, slide: &Vec6, x: &[f64; 13]) -> [f64; 13] {
    let (pose, tw) = body_state(x);
    let kin = inverse_kinematics(g, &pose);
    let acc = platform_acceleration_with_legs(body, legs, &kin, &pose, &tw, slide);
    let w = tw.angular;
    let qd = nalgebra::Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z) * pose.orientation.quaternion();
    let (a, al) = (acc.linear, acc.angular);
    [x[7], x[8], x[9], qd.w, qd.i, qd.j, qd.k, a.x, a.y, a.z, al.x, al.y, al.z]
}

/// The legs' kinetic and potential energy, by hand from the joint positions:
/// the cylinder body rotates about the base joint (`v_c = r_c u̇`), the
/// piston body slides and rotates (`v_p = l̇ u + r_p u̇`), both turn at `|u̇|`.
fn leg_energy(g: &Geometry, legs: &LegInertia, pose: &Pose, twist: &Twist) -> (f64, f64) {
    let r = pose.orientation.to_rotation_matrix();
    let (mut ke, mut pe) = (0.0, 0.0);
    for i in 0..6 {
        let base = g.base_joints()[i];
        let arm = r * g.platform_joints()[i];
        let d = pose.position + arm - base;
        let l = d.norm();
        let u = d / l;
        let v_top = twist.linear + twist.angular.cross(&arm);
        let ld = u.dot(&v_top);
        let ud = (v_top - ld * u) / l;
        let (rc, rp) = (legs.cylinder_centre, l - legs.piston_centre);
        let v_c = rc * ud;
        let v_p = ld * u + rp * ud;
        ke += 0.5 * legs.cylinder_mass * v_c.norm_squared()
            + 0.5 * legs.piston_mass * v_p.norm_squared()
            + 0.5 * (legs.cylinder_inertia + legs.piston_inertia) * ud.norm_squared();
        pe += GRAVITY * (legs.cylinder_mass * (base + rc * u).z + legs.piston_mass * (base + rp * u).z);
    }
    (ke, pe)
}

/// `KE + PE` of platform and legs, minus the work potential `Σ F_i l_i` of
/// constant slide forces.
fn total_energy(g: &Geometry, body: &MassProperties, legs: &LegInertia, slide: &Vec6, x: &[f64; 13]) -> f64 {
    let (pose, tw) = body_state(x);
    let (ke, pe) = leg_energy(g, legs, &pose, &tw);
    let work = inverse_kinematics(g, &pose).lengths.dot(slide);
    body.kinetic_energy(&pose, &tw) + body.potential_energy(&pose) + ke + pe - work
}

fn still(pose: Pose) -> DesiredMotion {
    Trajectory::Hold(pose).sample(0.0)
}

#[test]
fn constant_slide_forces_conserve_platform_and_leg_energy() {
    let g = Geometry::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let body = MassProperties::bose();
    let legs = heavy_legs();
    let pose = off_neutral(&g);
    // roughly holding forces, unbalanced by a few per cent so that everything moves
    let hold = inverse_dynamics(&g, &body, |_| 0.0, &legs, &still(pose)).unwrap().piston_forces;
    let slide = hold.component_mul(&Vec6::new(1.03, 0.98, 1.01, 0.97, 1.02, 0.99));
    let twist = Twist::new(Vec3::new(0.05, -0.03, 0.08), Vec3::new(0.2, -0.1, 0.3));
    let x0 = to_x(&pose, &twist);
    let e0 = total_energy(&g, &body, &legs, &slide, &x0);
    let duration = 0.5;
    // integrate under `model`'s dynamics, measure with `legs`' energy
    let run_model = |model: &LegInertia, dt: f64| {
        let mut x = x0;
        let mut drift: f64 = 0.0;
        let mut leg_swing: f64 = 0.0;
        let (ke0, pe0) = {
            let (p, t) = body_state(&x0);
            leg_energy(&g, &legs, &p, &t)
        };
        for _ in 0..(duration / dt).round() as usize {
            x = rk4(&x, dt, |s| rate(&g, &body, model, &slide, s));
            drift = drift.max((total_energy(&g, &body, &legs, &slide, &x) - e0).abs());
            let (p, t) = body_state(&x);
            let (ke, pe) = leg_energy(&g, &legs, &p, &t);
            leg_swing = leg_swing.max((ke + pe - ke0 - pe0).abs());
        }
        (drift, leg_swing, x)
    };
    let (d1, swing, x1) = run_model(&legs, 2e-3);
    let (d2, _, _) = run_model(&legs, 1e-3);
    // the cylinder body and the transverse inertias reach the platform only
    // through the transverse joint reaction: leave them out of the dynamics
    // (an axial-only model) and the energy is not conserved
    let axial_only = LegInertia { cylinder_mass: 0.0, cylinder_inertia: 0.0, piston_inertia: 0.0, ..legs };
    let (d_axial, _, _) = run_model(&axial_only, 2e-3);
    let (p1, t1) = body_state(&x1);
    eprintln!(
        "energy drift over {duration} s: {d1:.3e} J at dt = 2 ms, {d2:.3e} J at 1 ms (ratio {:.1}); \
         legs' own energy swings by {swing:.3} J; platform moved {:.1} mm, {:.2} m/s at the end; \
         without the transverse reaction of the cylinder body the drift is {d_axial:.3} J",
        d1 / d2,
        (p1.position - pose.position).norm() * 1e3,
        t1.linear.norm()
    );
    assert!(swing > 1.0, "legs' energy swing {swing} J");
    assert!(d_axial > 1e-2 * swing, "axial-only drift {d_axial} J");
    assert!(d2 < 1e-8 * swing, "drift {d2:e} J against a leg energy swing of {swing} J");
    // RK4: the drift falls with dt⁴
    assert!(d1 / d2 > 10.0, "drift {d1:e} → {d2:e} J when dt halves");
}

#[test]
fn massive_leg_equilibrium_holds() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    for pose in [*plant.geometry().neutral(), off_neutral(plant.geometry())] {
        let (s0, hold) = plant.equilibrium(&pose).unwrap();
        let r = derivative(&plant, &s0, &Input::new(hold));
        assert!(r.linear_acceleration.norm() < 1e-9 && r.angular_acceleration.norm() < 1e-9);
        let mut s = s0;
        for _ in 0..5000 {
            s = step(&plant, &s, &Input::new(hold), 1e-4);
        }
        let drift = (s.pose.position - s0.pose.position).norm();
        let turn = (s.pose.orientation.inverse() * s0.pose.orientation).angle();
        eprintln!("massive-leg equilibrium after 0.5 s: {drift:.2e} m, {turn:.2e} rad");
        assert!(drift < 1e-6 && turn < 1e-6, "drift {drift} m, {turn} rad");
    }
    // the massless holding forces would not do: the legs' weight pulls the platform down
    let mut p = plant.params().clone();
    p.legs = LegInertia::massless();
    let (s0, hold) = Plant::new(p).unwrap().equilibrium(plant.geometry().neutral()).unwrap();
    let r = derivative(&plant, &s0, &Input::new(hold));
    assert!(r.linear_acceleration.z < -0.1, "{}", r.linear_acceleration);
}

fn mechanical_residual(plant: &Plant, s0: &State, s: &State) -> (f64, f64) {
    let (g, b, legs) = (plant.geometry(), plant.body(), plant.legs());
    let (ke0, pe0) = leg_energy(g, legs, &s0.pose, &s0.twist);
    let (ke, pe) = leg_energy(g, legs, &s.pose, &s.twist);
    let platform = b.kinetic_energy(&s.pose, &s.twist) + b.potential_energy(&s.pose)
        - b.kinetic_energy(&s0.pose, &s0.twist)
        - b.potential_energy(&s0.pose);
    let e = s.energy;
    let work = e.piston_work - e.friction_loss + e.end_stop_work;
    (platform + (ke + pe - ke0 - pe0) - work, ke + pe - ke0 - pe0)
}

#[test]
fn mechanical_energy_balance_includes_the_legs() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let mut p = plant.params().clone();
    p.friction = Friction { model: FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 }, ..Friction::default() };
    let lugre = Plant::new(p).unwrap();
    for plant in [plant, lugre] {
        let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let input = Input::new(hold + Vec6::new(2.0, -1.5, 1.8, 1.0, -2.0, 1.4));
        let mut s = s0;
        for _ in 0..3000 {
            s = step(&plant, &s, &input, 1e-4);
        }
        let (residual, legs) = mechanical_residual(&plant, &s0, &s);
        let work = s.energy.piston_work.abs();
        eprintln!(
            "{:?}: mechanical residual {residual:.3e} J of {work:.3} J piston work; legs' share {legs:.3} J",
            plant.friction().model
        );
        assert!(residual.abs() < 1e-6 * work, "residual {residual} J");
        assert!(legs.abs() > 1e4 * residual.abs(), "the legs' share {legs} J is not resolved");
        let e = s.energy;
        let hyd = e.hydraulic_in - (e.orifice_loss + e.leakage_loss + e.compression_work + e.piston_work);
        assert!(hyd.abs() < 1e-6 * e.hydraulic_in.abs());
    }
}
