//! The design (sizing) module against hand calculations and independent
//! mechanics: pure heave kinematics and pump flow, static forces against
//! `J⁻ᵀ` of the weight, massive legs against the principle of virtual work,
//! the valve command against the plant's own equilibrium solver, the
//! [Bose] 49.91 L/min figure, and the layout search's constraints.

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use stewart_core::cancel::Cancel;
use stewart_core::design::{
    BOSE_REPORTED_PEAK_FLOW_LPM, Criterion, DesignOptions, InverseOptions, M3S_PER_LPM, SearchOptions, SearchSpace,
    basic_motion_times, inverse_analysis, search_geometry, size_design, solve_bridge, theta_s_for_heave_flow,
    uniform_times,
};
use stewart_core::dynamics::{GRAVITY, required_wrench};
use stewart_core::dynamics::{LegInertia, inverse_dynamics};
use stewart_core::hydraulics::Friction;
use stewart_core::hydraulics::{Cylinder, LPM_PER_SQRT_BAR, Valve};
use stewart_core::kinematics::BoseLayout;
use stewart_core::math::{Quat, Vec3, Vec6};
use stewart_core::plant::Plant;
use stewart_core::trajectory::{Axis, DesiredMotion, Envelope, PaperTrajectory, Trajectory};
use stewart_core::{BOSE_DEFAULT_THETA_S, Geometry, Pose, leg_lengths};

const A1: f64 = PI * 0.025 * 0.025 / 4.0;
const A2: f64 = A1 - PI * 0.012 * 0.012 / 4.0;

/// By hand from [Bose] eq. 3–4: leg i's joint centres `B_i`, `T_i` (in W, at
/// neutral) of the 0.5 / 0.3 m, 0.9 m, 0.1 m-arm layout.
fn bose_joints_by_hand(theta_s: f64) -> [(Vec3, Vec3); 6] {
    let mut out = [(Vec3::zeros(), Vec3::zeros()); 6];
    for k in 0..3 {
        let c = 2.0 * PI / 3.0 * k as f64;
        for (s, (top, bottom)) in
            [(c - theta_s, c + theta_s - PI / 3.0), (c + theta_s, c + PI / 3.0 - theta_s)].into_iter().enumerate()
        {
            let b = Vec3::new(0.5 * bottom.cos(), 0.5 * bottom.sin(), 0.0);
            let t = Vec3::new(0.3 * top.cos(), 0.3 * top.sin(), 0.9);
            let u = (t - b) / (t - b).norm();
            out[2 * k + s] = (b + 0.1 * u, t - 0.1 * u);
        }
    }
    out
}

fn heave_case() -> (Plant, Trajectory, Envelope) {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let env = Envelope::default();
    let m = env.basic_motion(*plant.geometry().neutral(), Axis::Heave, 0.0);
    (plant, Trajectory::Basic(m), env)
}

#[test]
fn pure_heave_leg_speeds_lengths_and_joint_angles_by_hand() {
    let (plant, traj, _) = heave_case();
    let joints = bose_joints_by_hand(BOSE_DEFAULT_THETA_S);
    // heave 0.15 m at 0.3 m/s and 3 m/s²: ramp to 0.1 s, cruise to 0.5 s, brake to 0.6 s
    let times = [0.05, 0.3, 0.55];
    let a = inverse_analysis(
        &plant,
        &LegInertia::bose(),
        "heave",
        &traj,
        &times,
        &InverseOptions::default(),
        &Cancel::never(),
    )
    .unwrap();
    for s in &a.samples {
        let t = s.time;
        let (z, zd, zdd) = if t < 0.1 {
            (1.5 * t * t, 3.0 * t, 3.0)
        } else if t < 0.5 {
            (0.015 + 0.3 * (t - 0.1), 0.3, 0.0)
        } else {
            let r = 0.6 - t;
            (0.15 - 1.5 * r * r, 3.0 * r, -3.0)
        };
        for i in 0..6 {
            let (b, t0) = joints[i];
            let d = t0 + Vec3::new(0.0, 0.0, z) - b;
            let l = d.norm();
            let uz = d.z / l;
            assert!((s.lengths[i] - l).abs() < 1e-12, "length leg {i} t {t}");
            // every leg's speed is the heave speed times its vertical direction cosine
            assert!((s.leg_speeds[i] - zd * uz).abs() < 1e-12, "speed leg {i} t {t}");
            // l̈ = z̈ u_z + ż² (1 − u_z²)/l
            let ldd = zdd * uz + zd * zd * (1.0 - uz * uz) / l;
            assert!((s.leg_accelerations[i] - ldd).abs() < 1e-10, "acceleration leg {i} t {t}");
            // joint angle: between the leg and its neutral axis (the same at both ends in a translation)
            let u0 = (t0 - b) / (t0 - b).norm();
            let angle = u0.cross(&(d / l)).norm().atan2(u0.dot(&(d / l)));
            assert!((s.base_joint_angles[i] - angle).abs() < 1e-9 && (s.platform_joint_angles[i] - angle).abs() < 1e-9);
            // the chamber flows are the areas times the speed
            assert!((s.cap_flows[i] - A1 * zd * uz).abs() < 1e-12 && (s.rod_flows[i] - A2 * zd * uz).abs() < 1e-12);
        }
    }
}

#[test]
fn heave_pump_flow_is_bore_area_times_speed_plus_leakage() {
    let (plant, traj, _) = heave_case();
    let Valve::Proportional(v) = *plant.valve() else { panic!("bose has a proportional valve") };
    let (ps, pt) = (50e5, 1e5);
    let a = inverse_analysis(
        &plant,
        &LegInertia::bose(),
        "heave",
        &traj,
        &[0.3],
        &InverseOptions::default(),
        &Cancel::never(),
    )
    .unwrap();
    let s = &a.samples[0];
    let mut displaced = 0.0;
    let mut supply = 0.0;
    for i in 0..6 {
        let ld = s.leg_speeds[i];
        displaced += A1 * ld;
        // extending: the main path supply→cap opens (e > e0); orifice 4 (cap→tank) and orifice 2
        // (supply→rod) leak with c_l, so the supply delivers A1 l̇ + c_l √(p1 − pT) + c_l √(ps − p2)
        assert!(s.commands[i] > v.dead_band && s.reachable[i]);
        let (p1, p2) = (s.cap_pressures[i], s.rod_pressures[i]);
        assert!(p1 - pt > v.transition_pressure && ps - p2 > v.transition_pressure);
        supply += A1 * ld + v.leakage_coefficient * ((p1 - pt).sqrt() + (ps - p2).sqrt());
        // and the metered orifice 1 alone passes A1 l̇ plus that cap-side leak
        let k_open = v.flow_coefficient * (s.commands[i] - v.dead_band) + v.leakage_coefficient;
        assert!((k_open * (ps - p1).sqrt() - v.leakage_coefficient * (p1 - pt).sqrt() - A1 * ld).abs() < 1e-10);
    }
    assert!((s.displaced_flow - displaced).abs() < 1e-15, "{} vs {displaced}", s.displaced_flow);
    assert!((s.supply_flow - supply).abs() < 1e-10 * supply, "{} vs {supply}", s.supply_flow);
    // the leakage is a fifth of a valve's rated pair flow: 2 c_l over c_v (e_max − e0) + 2 c_l
    assert!(
        (2.0 * v.leakage_coefficient / (v.flow_coefficient * 9.5 + 2.0 * v.leakage_coefficient) - 0.2).abs() < 1e-12
    );
}

#[test]
fn bose_peak_heave_pump_flow_is_reproduced() {
    // the default θs is 5°, inferred from [Bose]'s figure (docs/design.md)
    assert!((BOSE_DEFAULT_THETA_S - 5f64.to_radians()).abs() < 1e-15);
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let options = DesignOptions { dt: 5e-3, ..DesignOptions::bose() };
    let report = size_design(&plant, &options, &Cancel::never()).unwrap();
    let heave = report.motion("heave").unwrap();
    // by hand: the peak is at the end of the cruise (z = +0.135 m, 0.3 m/s): 6 A1 · 0.3 · u_z
    let joints = bose_joints_by_hand(BOSE_DEFAULT_THETA_S);
    let (b, t0) = joints[0];
    let d = t0 + Vec3::new(0.0, 0.0, 0.135) - b;
    let hand = 6.0 * A1 * 0.3 * d.z / d.norm();
    let displaced = heave.peak_displaced_flow_m3s;
    assert!((displaced - hand).abs() < 1e-9 * hand, "{displaced} vs {hand} m³/s");
    // within a few per cent of [Bose] §VI (in fact within 0.1 %)
    let reported = BOSE_REPORTED_PEAK_FLOW_LPM * M3S_PER_LPM;
    let rel = displaced / reported - 1.0;
    assert!(rel.abs() < 1e-3, "{rel}");
    // with the valves' 20 % leakage the pump delivers far more: [Bose]'s figure is without leakage
    assert!(heave.peak_supply_flow_m3s > 1.3 * reported, "{}", heave.peak_supply_flow_m3s);
    // heave is the motion that needs the most flow, as [Bose] says
    for m in &report.motions {
        assert!(m.peak_displaced_flow_m3s <= displaced * (1.0 + 1e-12), "{}", m.name);
    }
    // the JSON keys of the CLI exist on every motion and overall; the default set is adequate
    assert_eq!(report.motions.len(), 6);
    assert!(report.adequate, "{:?}", report.checks.iter().filter(|c| !c.ok).collect::<Vec<_>>());
    assert!(report.overall.stroke_m > 0.0 && report.overall.peak_valve_command > 0.0);
}

#[test]
fn bose_theta_s_inverse_of_the_heave_flow() {
    let env = Envelope::default();
    let target = BOSE_REPORTED_PEAK_FLOW_LPM * M3S_PER_LPM;
    let ts = theta_s_for_heave_flow(&BoseLayout::bose(0.1), &env, A1, target, 1e-3).unwrap();
    assert!((ts.to_degrees() - 5.05).abs() < 0.01, "{}", ts.to_degrees());
    // by hand at that angle
    let (b, t0) = bose_joints_by_hand(ts)[0];
    let d = t0 + Vec3::new(0.0, 0.0, 0.135) - b;
    assert!((6.0 * A1 * 0.3 * d.z / d.norm() - target).abs() < 1e-9 * target);
    // the flow over all θs spans only 49.1–52.1 L/min: it pins θs weakly
    for deg in [0.5f64, 29.5] {
        let (b, t0) = bose_joints_by_hand(deg.to_radians())[0];
        let d = t0 + Vec3::new(0.0, 0.0, 0.135) - b;
        let q = 6.0 * A1 * 0.3 * d.z / d.norm() / M3S_PER_LPM;
        assert!(q > 48.8 && q < 52.2, "{deg}: {q}");
    }
}

/// The twist Jacobian by central differences of the leg lengths (independent of `Legs::jacobian`).
fn fd_jacobian(g: &Geometry, pose: &Pose) -> DMatrix<f64> {
    let h = 1e-6;
    let mut j = DMatrix::zeros(6, 6);
    for k in 0..6 {
        let shift = |s: f64| {
            let mut d = [0.0; 6];
            d[k] = s * h;
            let p = Pose::new(
                pose.position + Vec3::new(d[0], d[1], d[2]),
                Quat::from_scaled_axis(Vec3::new(d[3], d[4], d[5])) * pose.orientation,
            );
            leg_lengths(g, &p)
        };
        let col = (shift(1.0) - shift(-1.0)) / (2.0 * h);
        for i in 0..6 {
            j[(i, k)] = col[i];
        }
    }
    j
}

fn still(pose: Pose) -> DesiredMotion {
    Trajectory::Hold(pose).sample(0.0)
}

#[test]
fn static_forces_are_j_inverse_transpose_of_the_weight() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let g = plant.geometry();
    let m = plant.body().mass();
    let fr = Friction::default();
    // neutral, by symmetry: each leg carries m g / (6 u_z)
    let d = inverse_dynamics(g, plant.body(), |v| fr.force(v), &LegInertia::massless(), &still(*g.neutral())).unwrap();
    let (b, t0) = bose_joints_by_hand(BOSE_DEFAULT_THETA_S)[0];
    let uz = (t0 - b).z / (t0 - b).norm();
    for i in 0..6 {
        assert!((d.axial_forces[i] - m * GRAVITY / (6.0 * uz)).abs() < 1e-9, "leg {i}");
        // at rest the friction carries nothing and massless legs pass the force on unchanged
        assert_eq!(d.friction_forces[i], 0.0);
        assert!((d.piston_forces[i] - d.axial_forces[i]).abs() < 1e-12);
        assert!(d.transverse_forces_w[i].norm() < 1e-12);
    }
    // an offset, tilted pose: Jᵀ F = (0, 0, m g, 0, 0, 0) with J by finite differences
    let pose = Pose::new(
        g.neutral().position + Vec3::new(0.03, -0.02, 0.05),
        Quat::from_scaled_axis(Vec3::new(0.06, -0.08, 0.1)),
    );
    let j = fd_jacobian(g, &pose);
    let w = DVector::from_vec(vec![0.0, 0.0, m * GRAVITY, 0.0, 0.0, 0.0]);
    let f = j.transpose().lu().solve(&w).unwrap();
    let d = inverse_dynamics(g, plant.body(), |v| fr.force(v), &LegInertia::massless(), &still(pose)).unwrap();
    for i in 0..6 {
        assert!((d.axial_forces[i] - f[i]).abs() < 1e-5 * f.amax(), "leg {i}: {} vs {}", d.axial_forces[i], f[i]);
    }
    // the valve holds the piston force at rest (with the plant's own legs)
    // with the command the plant's own equilibrium solver finds
    let d = inverse_dynamics(g, plant.body(), |v| fr.force(v), plant.legs(), &still(pose)).unwrap();
    let (state, holding) = plant.equilibrium(&pose).unwrap();
    for i in 0..6 {
        let b = solve_bridge(plant.valve(), plant.cylinder(), plant.supply(), d.piston_forces[i], 0.0);
        assert!(b.reachable);
        assert!((b.command - holding[i]).abs() < 1e-6, "leg {i}: {} vs {}", b.command, holding[i]);
        assert!(
            (b.cap_pressure - state.pressures[i][0]).abs() < 1.0
                && (b.rod_pressure - state.pressures[i][1]).abs() < 1.0
        );
    }
}

#[test]
fn static_leg_weight_by_hand() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let g = plant.geometry();
    let legs = LegInertia::bose();
    let m = plant.body().mass();
    let pose = Pose::new(
        g.neutral().position + Vec3::new(-0.02, 0.01, 0.04),
        Quat::from_scaled_axis(Vec3::new(0.0, 0.05, 0.1)),
    );
    let d = inverse_dynamics(g, plant.body(), |v| Friction::default().force(v), &legs, &still(pose)).unwrap();
    let r = pose.orientation.to_rotation_matrix();
    let mut on_platform = Vec3::zeros();
    let mut moment = Vec3::zeros();
    let mut on_base = Vec3::zeros();
    for i in 0..6 {
        let base = g.base_joints()[i];
        let top = pose.position + r * g.platform_joints()[i];
        let l = (top - base).norm();
        let u = (top - base) / l;
        // a leg at rest: its weights' moment about the base joint, (m_c r_c + m_p r_p) g sin φ, is carried
        // by a transverse force l·F_t at the top
        let rp = l - legs.piston_centre;
        let sin_phi = u.cross(&Vec3::z()).norm();
        let hand = (legs.cylinder_mass * legs.cylinder_centre + legs.piston_mass * rp) * GRAVITY * sin_phi / l;
        assert!((d.transverse_forces_w[i].norm() - hand).abs() < 1e-9, "leg {i}");
        // the piston carries its own weight's axial share on top of the platform's
        assert!((d.piston_forces[i] - d.axial_forces[i] - legs.piston_mass * GRAVITY * u.z).abs() < 1e-9);
        on_platform += d.platform_joint_forces_w[i];
        moment += (top - pose.position).cross(&d.platform_joint_forces_w[i]);
        on_base += d.base_joint_forces_w[i];
    }
    // the platform is in equilibrium under the legs and its weight; the base carries everything
    assert!((on_platform - Vec3::new(0.0, 0.0, m * GRAVITY)).norm() < 1e-8, "{on_platform}");
    assert!(moment.norm() < 1e-8, "{moment}");
    assert!((on_base - Vec3::new(0.0, 0.0, (m + 6.0 * legs.mass()) * GRAVITY)).norm() < 1e-8, "{on_base}");
}

/// Positions of the two lumped leg bodies at a pose.
fn leg_bodies(g: &Geometry, legs: &LegInertia, pose: &Pose) -> [(Vec3, Vec3); 6] {
    let r = pose.orientation.to_rotation_matrix();
    let mut out = [(Vec3::zeros(), Vec3::zeros()); 6];
    for i in 0..6 {
        let base = g.base_joints()[i];
        let top = pose.position + r * g.platform_joints()[i];
        let u = (top - base).normalize();
        out[i] = (base + legs.cylinder_centre * u, top - legs.piston_centre * u);
    }
    out
}

#[test]
fn massive_legs_obey_virtual_work() {
    // d'Alembert: for every virtual twist ξ, Σ (F_p − F_fr)_i δl_i equals the virtual work of the
    // platform's and the leg bodies' inertia and weight; body accelerations by finite differences in
    // time, virtual displacements by finite differences in the pose
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let g = plant.geometry();
    let legs = LegInertia {
        cylinder_mass: 3.0,
        cylinder_centre: 0.2,
        piston_mass: 1.5,
        piston_centre: 0.15,
        ..LegInertia::massless()
    };
    let mut traj = PaperTrajectory::new(*g.neutral());
    traj.f1 = 0.9;
    traj.f2 = 0.7;
    let gz = Vec3::new(0.0, 0.0, GRAVITY);
    for t in [0.13, 0.61, 1.37] {
        let m = traj.sample(t);
        let d = inverse_dynamics(g, plant.body(), |v| plant.friction().force(v), &legs, &m).unwrap();
        let h = 1e-4;
        let (bm, b0, bp) = (
            leg_bodies(g, &legs, &traj.sample(t - h).pose),
            leg_bodies(g, &legs, &m.pose),
            leg_bodies(g, &legs, &traj.sample(t + h).pose),
        );
        let w = required_wrench(plant.body(), &m.pose, &m.twist, &m.linear_acceleration, &m.angular_acceleration);
        let e = 1e-6;
        for k in 0..6 {
            let mut xi = [0.0; 6];
            xi[k] = 1.0;
            let moved = |s: f64| {
                Pose::new(
                    m.pose.position + s * e * Vec3::new(xi[0], xi[1], xi[2]),
                    Quat::from_scaled_axis(s * e * Vec3::new(xi[3], xi[4], xi[5])) * m.pose.orientation,
                )
            };
            let (pm, pp) = (moved(-1.0), moved(1.0));
            let dl = (leg_lengths(g, &pp) - leg_lengths(g, &pm)) / (2.0 * e);
            let (qm, qp) = (leg_bodies(g, &legs, &pm), leg_bodies(g, &legs, &pp));
            let mut rhs = Vec6::from_column_slice(&xi).dot(&w);
            for i in 0..6 {
                let ac = (bp[i].0 - 2.0 * b0[i].0 + bm[i].0) / (h * h);
                let ap = (bp[i].1 - 2.0 * b0[i].1 + bm[i].1) / (h * h);
                let dxc = (qp[i].0 - qm[i].0) / (2.0 * e);
                let dxp = (qp[i].1 - qm[i].1) / (2.0 * e);
                rhs += legs.cylinder_mass * (ac + gz).dot(&dxc) + legs.piston_mass * (ap + gz).dot(&dxp);
            }
            let lhs: f64 = (0..6).map(|i| (d.piston_forces[i] - d.friction_forces[i]) * dl[i]).sum();
            assert!((lhs - rhs).abs() < 1e-4 * rhs.abs().max(100.0), "t {t} ξ{k}: {lhs} vs {rhs}");
        }
    }
}

#[test]
fn inverse_bridge_matches_the_forward_valve_model() {
    // whatever the sign of force and speed, the returned command, fed to the valve model, gives the
    // demanded force and the incompressible flows
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let (c, s, v) = (plant.cylinder(), plant.supply(), plant.valve());
    let c2: &Cylinder = c;
    for &(f, ld) in
        &[(900.0, 0.25), (-400.0, 0.2), (700.0, -0.25), (-900.0, -0.1), (300.0, 0.0), (-300.0, 0.0), (1500.0, 0.01)]
    {
        let b = solve_bridge(v, c, s, f, ld);
        assert!(b.reachable, "{f} {ld}");
        let q = v.flows(b.command, b.cap_pressure, b.rod_pressure, s, s.pressure);
        assert!(
            (q.cap_in - c2.cap_area * ld).abs() < 1e-12 && (q.rod_out - c2.rod_area * ld).abs() < 1e-12,
            "{f} {ld}"
        );
        assert!((c.piston_force(b.cap_pressure, b.rod_pressure) - f).abs() < 1e-4, "{f} {ld}");
        assert!((b.supply_flow - q.supply).abs() < 1e-15);
        // the main path follows the motion when the valve has to push or brake it
        if ld != 0.0 && f * ld > 0.0 {
            assert_eq!(b.command.signum(), ld.signum(), "{f} {ld}");
        }
    }
    // beyond the stall force no command realises the demand
    assert!(!solve_bridge(v, c, s, A1 * 50e5, 0.05).reachable);
    let Valve::Proportional(pv) = *v else { unreachable!() };
    assert!(pv.flow_coefficient / LPM_PER_SQRT_BAR > 0.26);
}

#[test]
fn search_constraints_by_hand_and_criterion() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let base = BoseLayout::bose(BOSE_DEFAULT_THETA_S);
    let mut o = SearchOptions::bose(&base);
    o.space = SearchSpace {
        theta_s: [2.0f64, 6.0, 10.0, 20.0].map(f64::to_radians).to_vec(),
        height: vec![0.9],
        stroke: vec![0.4],
        base_radius: vec![0.5],
        platform_radius: vec![0.3],
    };
    o.dt = 2e-2;
    let r = search_geometry(&plant, &base, &o, &Cancel::never()).unwrap();
    // θs = 2°: the disc's mounting points of a pair are 2 · 0.3 · sin 2° = 20.9 mm apart < 40 mm
    let gap = 2.0 * 0.3 * 2f64.to_radians().sin();
    assert!((r.candidates[0].min_leg_distance_m - gap).abs() < 1e-9 && !r.candidates[0].feasible);
    // θs = 20°: l_min = √(0.34 − 0.3 cos 20° + 0.81) − 0.2 − 0.2 < 0.4 + 0.15
    let lmin = (0.34 - 0.3 * 20f64.to_radians().cos() + 0.81).sqrt() - 0.4;
    assert!((r.candidates[3].retracted_length_m - lmin).abs() < 1e-12 && lmin < 0.55 && !r.candidates[3].feasible);
    assert!(r.candidates[1].feasible && r.candidates[2].feasible);
    // least pump flow: u_z grows with θs in (0, 30°), so the smaller feasible angle wins
    assert_eq!(r.best, Some(1));
    o.criterion = Criterion::LeastForce;
    let r2 = search_geometry(&plant, &base, &o, &Cancel::never()).unwrap();
    let k = r2.best.unwrap();
    for c in r2.candidates.iter().filter(|c| c.feasible) {
        assert!(r2.candidates[k].peak_piston_force_n <= c.peak_piston_force_n);
    }
}

#[test]
fn bad_input_is_a_parameter_error() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let e = size_design(&plant, &DesignOptions { dt: 0.0, ..DesignOptions::bose() }, &Cancel::never()).unwrap_err();
    assert!(e.to_string().contains("dt"), "{e}");
    let legs = LegInertia { piston_mass: -1.0, ..LegInertia::bose() };
    let e = size_design(&plant, &DesignOptions { legs, ..DesignOptions::bose() }, &Cancel::never()).unwrap_err();
    assert!(e.to_string().contains("legs.piston_mass"), "{e}");
    let e = BoseLayout { theta_s: 0.0, ..BoseLayout::bose(0.1) }.geometry().unwrap_err();
    assert_eq!(e.field, "layout.theta_s");
    let e = BoseLayout { stroke: 2.0, ..BoseLayout::bose(0.1) }.geometry().unwrap_err();
    assert_eq!(e.field, "layout.stroke");
    assert_eq!(uniform_times(1.0, 0.0, 0.1).unwrap_err().field, "end");
    let m = Envelope::default().basic_motion(*plant.geometry().neutral(), Axis::Yaw, 0.0);
    assert_eq!(basic_motion_times(&m, f64::NAN).unwrap_err().field, "dt");
    let e = inverse_analysis(
        &plant,
        &LegInertia::bose(),
        "x",
        &Trajectory::Basic(m),
        &[f64::INFINITY],
        &InverseOptions::default(),
        &Cancel::never(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("times[0]"), "{e}");
}
