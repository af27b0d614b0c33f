//! The platform's dynamics against independent truths: the Euler-angle view
//! against Newton–Euler, and massive legs in the plant's forward dynamics
//! (docs/model.md §5) against the inverse dynamics, the massless limit and
//! the legs' weight at rest by hand.

use stewart_core::dynamics::{
    GRAVITY, LegInertia, MassProperties, euler_view, inverse_dynamics, platform_acceleration,
    platform_acceleration_with_legs, required_wrench,
};
use stewart_core::kinematics::{
    BOSE_DEFAULT_THETA_S, euler_zyz_rate_matrix, euler_zyz_rate_matrix_dot, inverse_kinematics,
};
use stewart_core::math::{Mat3, Quat, Vec3, Vec6};
use stewart_core::plant::{Input, Plant, derivative};
use stewart_core::trajectory::DesiredMotion;
use stewart_core::{Geometry, Pose, Twist};

#[path = "common/legs.rs"]
mod legs;
use legs::{heavy_legs, off_neutral};

#[test]
fn euler_view_equals_newton_euler_at_random_poses() {
    let body = MassProperties::new(300.0, Mat3::new(25.0, 0.5, 0.0, 0.5, 28.0, -0.2, 0.0, -0.2, 50.0)).unwrap();
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..200 {
        let pos = Vec3::new(rnd(), rnd(), 1.0 + rnd());
        // keep q away from 0 (where the Euler view is singular)
        let ang = [3.0 * rnd(), 0.3 + 0.5 * (rnd() + 1.0), 3.0 * rnd()];
        let xd = Vec6::from_fn(|_, _| rnd());
        let wrench = Vec6::from_fn(|_, _| 1000.0 * rnd());
        let ev = euler_view(&body, &pos, ang, &xd);
        // generalised forces Γᵀ [f; n], then ẍ = M⁻¹ (Q − V − G)
        let q_gen = ev.twist_map.transpose() * wrench;
        let xdd = ev.mass_matrix.lu().solve(&(q_gen - ev.velocity_terms - ev.gravity)).unwrap();
        // Newton–Euler on the same state
        let pose = Pose::from_euler_zyz(pos, ang);
        let tw = Twist::from_vec6(&(ev.twist_map * xd));
        let (a, al) = platform_acceleration(&body, &pose, &tw, &wrench);
        // ω̇ = T θ̈ + Ṫ θ̇
        let t = euler_zyz_rate_matrix(ang[0], ang[1]);
        let td = euler_zyz_rate_matrix_dot(ang[0], ang[1], xd[3], xd[4]);
        let al_ev = t * Vec3::new(xdd[3], xdd[4], xdd[5]) + td * Vec3::new(xd[3], xd[4], xd[5]);
        assert!((Vec3::new(xdd[0], xdd[1], xdd[2]) - a).norm() < 1e-9);
        assert!((al_ev - al).norm() < 1e-7 * (1.0 + al.norm()), "{al_ev} vs {al}");
        // and inverse dynamics agrees
        assert!((required_wrench(&body, &pose, &tw, &a, &al) - wrench).norm() < 1e-7 * wrench.norm());
    }
}

/// Random states and slide forces, solved forward, then the design module's
/// inverse dynamics at the solved accelerations returns the same forces.
#[test]
fn forward_dynamics_inverts_the_design_inverse_dynamics() {
    let g = Geometry::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let body = MassProperties::bose();
    let mut seed = 11u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for legs in [heavy_legs(), LegInertia::bose()] {
        for _ in 0..100 {
            let pose = Pose::new(
                g.neutral().position + 0.05 * Vec3::new(rnd(), rnd(), rnd()),
                Quat::from_scaled_axis(0.1 * Vec3::new(rnd(), rnd(), rnd())),
            );
            let twist = Twist::new(0.3 * Vec3::new(rnd(), rnd(), rnd()), 0.8 * Vec3::new(rnd(), rnd(), rnd()));
            let slide = Vec6::from_fn(|_, _| 600.0 + 800.0 * rnd());
            let kin = inverse_kinematics(&g, &pose);
            let acc = platform_acceleration_with_legs(&body, &legs, &kin, &pose, &twist, &slide);
            let motion =
                DesiredMotion { pose, twist, linear_acceleration: acc.linear, angular_acceleration: acc.angular };
            let d = inverse_dynamics(&g, &body, |_| 0.0, &legs, &motion).unwrap();
            assert!((d.piston_forces - slide).amax() < 1e-9 * slide.amax(), "{} vs {slide}", d.piston_forces);
            assert!((d.axial_forces - acc.axial_forces).amax() < 1e-9 * slide.amax());
        }
    }
}

#[test]
fn tiny_legs_approach_the_massless_path() {
    let g = Geometry::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let body = MassProperties::bose();
    let tiny = LegInertia {
        cylinder_mass: 1e-9,
        cylinder_centre: 0.3,
        cylinder_inertia: 1e-10,
        piston_mass: 1e-9,
        piston_centre: 0.2,
        piston_inertia: 1e-10,
    };
    let pose = off_neutral(&g);
    let twist = Twist::new(Vec3::new(0.1, -0.2, 0.15), Vec3::new(0.5, 0.3, -0.4));
    let slide = Vec6::new(700.0, 450.0, 900.0, 520.0, 610.0, 830.0);
    let kin = inverse_kinematics(&g, &pose);
    let acc = platform_acceleration_with_legs(&body, &tiny, &kin, &pose, &twist, &slide);
    let (a, al) = platform_acceleration(&body, &pose, &twist, &kin.wrench(&slide));
    eprintln!(
        "tiny legs vs massless: Δa {:.2e} m/s², Δα {:.2e} rad/s²",
        (acc.linear - a).norm(),
        (acc.angular - al).norm()
    );
    assert!((acc.linear - a).norm() < 1e-9 && (acc.angular - al).norm() < 1e-9);
    assert!((acc.axial_forces - slide).amax() < 1e-6);

    // the same through the plant, against the massless preset at a moving state
    let massless = Plant::davliakos2008();
    let mut p = massless.params().clone();
    p.legs = tiny;
    let heavy = Plant::new(p).unwrap();
    let (mut s, hold) = massless.equilibrium(massless.geometry().neutral()).unwrap();
    s.twist = twist;
    let input = Input::new(hold + Vec6::repeat(0.005));
    let (r0, r1) = (derivative(&massless, &s, &input), derivative(&heavy, &s, &input));
    assert!((r0.linear_acceleration - r1.linear_acceleration).norm() < 1e-9);
    assert!((r0.angular_acceleration - r1.angular_acceleration).norm() < 1e-9);
    assert!((r0.leg_forces - r1.leg_forces).amax() < 1e-6);
    assert_eq!(r0.pressure_rates, r1.pressure_rates);
}

#[test]
fn massless_legs_keep_the_axial_wrench_path_exactly() {
    // massless with other centres still takes the J^T path, bit for bit
    let mut p = Plant::davliakos2008().params().clone();
    p.legs = LegInertia { cylinder_centre: 0.4, piston_centre: 0.3, ..LegInertia::massless() };
    let plant = Plant::new(p).unwrap();
    let (mut s, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    s.twist = Twist::new(Vec3::new(0.1, -0.2, 0.15), Vec3::new(0.5, 0.3, -0.4));
    let r = derivative(&plant, &s, &Input::new(hold + Vec6::repeat(0.005)));
    let kin = inverse_kinematics(plant.geometry(), &s.pose);
    let (a, al) = platform_acceleration(plant.body(), &s.pose, &s.twist, &kin.wrench(&r.leg_forces));
    assert_eq!((r.linear_acceleration, r.angular_acceleration), (a, al));
    assert_eq!(r.leg_forces, r.piston_forces - r.friction_forces);
    assert_eq!(derivative(&Plant::davliakos2008(), &s, &Input::new(hold + Vec6::repeat(0.005))), r);
}

/// At the symmetric neutral pose every leg carries the same piston force:
/// the platform's share `m g / 6` plus what the leg's weight adds at the top
/// joint. At rest the leg's moment about its base joint, `S_B g u × e_z`
/// (`S_B = m_c r_c + m_p r_p`), needs a transverse force `S_B g (1 − u_z²)/l`
/// down on the platform's side; the platform's vertical balance then wants
/// `F u_z = m g/6 + S_B g (1 − u_z²)/l`, and the piston adds its own weight
/// along the leg, `m_p g u_z`.
#[test]
fn static_piston_forces_carry_the_legs_weight() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    assert_eq!(*plant.legs(), LegInertia::bose());
    let g = plant.geometry();
    let legs = plant.legs();
    let f = plant.static_leg_forces(g.neutral()).unwrap();
    let kin = inverse_kinematics(g, g.neutral());
    let m = plant.body().mass();
    for i in 0..6 {
        let (l, uz) = (kin.lengths[i], kin.directions[i].z);
        let s_b = legs.cylinder_mass * legs.cylinder_centre + legs.piston_mass * (l - legs.piston_centre);
        let want = (m * GRAVITY / 6.0 + s_b * GRAVITY * (1.0 - uz * uz) / l) / uz + legs.piston_mass * GRAVITY * uz;
        assert!((f[i] - want).abs() < 1e-9 * want, "leg {i}: {} vs {want}", f[i]);
        // more than the massless legs' J⁻ᵀ of the platform's weight, by at least the piston's weight along the leg
        assert!(f[i] - m * GRAVITY / (6.0 * uz) > legs.piston_mass * GRAVITY * uz);
    }
}

/// The plant's derivative at a moving state agrees with the design module's
/// inverse dynamics (Stribeck friction inside it): piston plus end-stop forces
/// are the required piston forces, and the reported leg forces the axial ones.
#[test]
fn plant_derivative_matches_inverse_dynamics() {
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let (mut s, hold) = plant.equilibrium(&off_neutral(plant.geometry())).unwrap();
    s.twist = Twist::new(Vec3::new(0.05, 0.1, -0.08), Vec3::new(0.2, -0.3, 0.1));
    let r = derivative(&plant, &s, &Input::new(hold + Vec6::new(2.0, -1.5, 1.0, 0.8, -2.0, 1.2)));
    let motion = DesiredMotion {
        pose: s.pose,
        twist: s.twist,
        linear_acceleration: r.linear_acceleration,
        angular_acceleration: r.angular_acceleration,
    };
    let d =
        inverse_dynamics(plant.geometry(), plant.body(), |v| plant.friction().force(v), plant.legs(), &motion).unwrap();
    // no end stop is touched here
    assert!((d.piston_forces - r.piston_forces).amax() < 1e-9 * r.piston_forces.amax(), "{}", d.piston_forces);
    assert!((d.axial_forces - r.leg_forces).amax() < 1e-9 * r.piston_forces.amax());
    assert_eq!(d.friction_forces, r.friction_forces);
    // the piston body's inertia and weight make the axial force differ from the slide force
    assert!((r.leg_forces - (r.piston_forces - r.friction_forces)).amax() > 1.0);
}

#[test]
fn leg_inertia_is_validated_and_listed() {
    let mut p = Plant::davliakos2008().params().clone();
    p.legs = LegInertia { piston_mass: -1.0, ..LegInertia::bose() };
    assert_eq!(Plant::new(p.clone()).unwrap_err().field, "legs.piston_mass");
    p.legs = LegInertia { cylinder_centre: f64::NAN, ..LegInertia::bose() };
    assert_eq!(Plant::new(p).unwrap_err().field, "legs.cylinder_centre");
    let plant = Plant::bose(BOSE_DEFAULT_THETA_S).unwrap();
    let params = plant.parameters();
    let get = |k: &str| params.iter().find(|(n, _)| *n == k).map(|(_, v)| v[0]);
    assert_eq!(get("leg_cylinder_mass"), Some(3.0));
    assert_eq!(get("leg_piston_mass"), Some(0.8));
    assert_eq!(get("leg_piston_centre"), Some(0.25));
    assert_eq!(Plant::davliakos2008().legs(), &LegInertia::massless());
}
