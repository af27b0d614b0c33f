//! The saturation QP against clipping and its optimality conditions, on
//! random cases built from the platform's own metric.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stewart_core::control::{
    Controller, ControllerModel, CurrentLaw, ForceAllocator, Gains, Measurement, Mismatch, ModelBasedController,
    ModelBasedOptions, STALL_MARGIN, Saturation, Scheme, allocation_cost, clip_forces,
};
use stewart_core::control::{SplitMix64, allocation_metric};
use stewart_core::kinematics::{Pose, Twist};
use stewart_core::math::{Mat6, Vec3, Vec6, so3_exp};
use stewart_core::plant::Plant;
use stewart_core::trajectory::{DesiredMotion, Trajectory};

#[test]
fn qp_is_never_worse_than_clipping_and_satisfies_kkt() {
    let plant = Plant::davliakos2008();
    let g = plant.geometry();
    let act = plant.ideal_actuator();
    let mut rng = SplitMix64(42);
    let mut qp = ForceAllocator::new();
    let mut strictly_better = 0;
    for case in 0..300 {
        let pose = Pose::new(
            g.neutral().position + Vec3::new(0.2 * rng.symmetric(), 0.2 * rng.symmetric(), 0.1 * rng.symmetric()),
            so3_exp(&(Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 0.4)),
        );
        let jac = stewart_core::jacobian(g, &pose);
        let h = allocation_metric(&jac, plant.body(), &pose);
        let speeds = Vec6::from_fn(|_, _| 0.8 * rng.symmetric());
        let mut lo = Vec6::zeros();
        let mut hi = Vec6::zeros();
        for i in 0..6 {
            (lo[i], hi[i]) = act.force_bounds(speeds[i], 0.04);
            // every other case also inside the stall band, as the controller bounds them: two finite sides
            if case % 2 == 0 {
                let margin = 1e-3 * (act.stall_extend - act.stall_retract);
                lo[i] = lo[i].max(act.stall_retract + margin);
                hi[i] = hi[i].min(act.stall_extend - margin);
            }
        }
        let demand = Vec6::from_fn(|_, _| 20e3 * rng.symmetric());
        let a = qp.solve(&h, &demand, &lo, &hi);
        assert!(a.solved, "case {case}");
        let f = a.forces;
        for i in 0..6 {
            assert!(f[i] >= lo[i] && f[i] <= hi[i], "case {case}: leg {i} outside its range");
        }
        let clipped = clip_forces(&demand, &lo, &hi);
        let (c_qp, c_clip) = (allocation_cost(&h, &f, &demand), allocation_cost(&h, &clipped, &demand));
        assert!(c_qp <= c_clip * (1.0 + 1e-7) + 1e-9, "case {case}: QP {c_qp} > clip {c_clip}");
        if c_qp < 0.99 * c_clip {
            strictly_better += 1;
        }
        // KKT: gradient g = H (F − F_d); at a free leg g_i = 0, at an upper bound g_i ≤ 0, at a lower bound g_i ≥ 0
        let grad = h * (f - demand);
        let scale = (h * demand).amax().max(1.0);
        for i in 0..6 {
            let tol = 1e-5 * scale;
            let at_hi = hi[i].is_finite() && (hi[i] - f[i]).abs() <= 1e-6 * hi[i].abs().max(1.0);
            let at_lo = lo[i].is_finite() && (f[i] - lo[i]).abs() <= 1e-6 * lo[i].abs().max(1.0);
            if at_hi {
                assert!(grad[i] <= tol, "case {case}: leg {i} at upper bound with gradient {}", grad[i]);
            } else if at_lo {
                assert!(grad[i] >= -tol, "case {case}: leg {i} at lower bound with gradient {}", grad[i]);
            } else {
                assert!(grad[i].abs() <= tol, "case {case}: free leg {i} with gradient {} (scale {scale})", grad[i]);
            }
        }
    }
    // coupling through H makes the QP redistribute, not merely clip
    assert!(strictly_better > 30, "QP beat clipping by more than 1 % in only {strictly_better} of 300 cases");
}

/// The QP's global optimum by brute force, independent of the active-set
/// method: each leg free, at its lower or at its upper bound (3⁶ faces);
/// each face's minimiser solved with nalgebra's LU; the cheapest feasible
/// one is the optimum of the convex QP.
fn qp_by_enumeration(h: &Mat6, f_d: &Vec6, lo: &Vec6, hi: &Vec6) -> Vec6 {
    let mut best: Option<(f64, Vec6)> = None;
    for face in 0..729usize {
        let side = |i: usize| (face / 3usize.pow(i as u32)) % 3; // 0 free, 1 lower, 2 upper
        let mut x = Vec6::zeros();
        let free: Vec<usize> = (0..6).filter(|&i| side(i) == 0).collect();
        // a leg is held only at a finite bound
        if (0..6).any(|i| (side(i) == 1 && !lo[i].is_finite()) || (side(i) == 2 && !hi[i].is_finite())) {
            continue;
        }
        for i in 0..6 {
            x[i] = match side(i) {
                1 => lo[i],
                2 => hi[i],
                _ => 0.0,
            };
        }
        if !free.is_empty() {
            // H_FF x_F = (H (F_d − x_B))_F with x_B the held legs
            let n = free.len();
            let rhs = h * (f_d - x);
            let sub = nalgebra::DMatrix::from_fn(n, n, |r, c| h[(free[r], free[c])]);
            let b = nalgebra::DVector::from_fn(n, |r, _| rhs[free[r]]);
            let Some(y) = sub.lu().solve(&b) else { continue };
            for (k, &i) in free.iter().enumerate() {
                x[i] = y[k];
            }
        }
        if (0..6).any(|i| !(x[i] >= lo[i] - 1e-9 * lo[i].abs().max(1.0) && x[i] <= hi[i] + 1e-9 * hi[i].abs().max(1.0)))
        {
            continue;
        }
        let cost = allocation_cost(h, &x, f_d);
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, x));
        }
    }
    best.expect("clipping's face is feasible").1
}

#[test]
fn qp_is_the_optimum_found_by_enumerating_every_face() {
    let plant = Plant::davliakos2008();
    let g = plant.geometry();
    let act = plant.ideal_actuator();
    let mut rng = SplitMix64(7);
    let mut qp = ForceAllocator::new();
    let mut held_after_release = 0;
    for case in 0..200 {
        let pose = Pose::new(
            g.neutral().position + Vec3::new(0.2 * rng.symmetric(), 0.2 * rng.symmetric(), 0.1 * rng.symmetric()),
            so3_exp(&(Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 0.4)),
        );
        let h = allocation_metric(&stewart_core::jacobian(g, &pose), plant.body(), &pose);
        let mut lo = Vec6::zeros();
        let mut hi = Vec6::zeros();
        for i in 0..6 {
            (lo[i], hi[i]) = act.force_bounds(0.8 * rng.symmetric(), 0.04);
            if case % 2 == 0 {
                lo[i] = lo[i].max(act.stall_retract);
                hi[i] = hi[i].min(act.stall_extend);
            }
        }
        let demand = Vec6::from_fn(|_, _| 30e3 * rng.symmetric());
        let a = qp.solve(&h, &demand, &lo, &hi);
        assert!(a.solved, "case {case}");
        let want = qp_by_enumeration(&h, &demand, &lo, &hi);
        let scale = demand.amax().max(1.0);
        assert!((a.forces - want).amax() <= 1e-7 * scale, "case {case}: {:?} against {:?}", a.forces, want);
        let (c, c_want) = (allocation_cost(&h, &a.forces, &demand), allocation_cost(&h, &want, &demand));
        assert!(c <= c_want * (1.0 + 1e-9) + 1e-12, "case {case}: cost {c} against the optimum's {c_want}");
        // a bound held at the start (clipping) and free at the optimum, or the reverse: more than clipping
        if (0..6).any(|i| (demand[i] < lo[i] || demand[i] > hi[i]) != (a.forces[i] == lo[i] || a.forces[i] == hi[i])) {
            held_after_release += 1;
        }
    }
    assert!(held_after_release > 20, "only {held_after_release} of 200 cases changed the held set");
}

/// The leg speed beyond which full current cannot hold any force inside the
/// controller's stall band: `Ac l̇²/(K1 i_max + K01)² = (F_ext − F_ret)(1 − margin)`.
fn empty_range_speed(plant: &Plant) -> f64 {
    let act = plant.ideal_actuator();
    let i_max = rated_current(plant);
    let k = act.k1 * i_max + act.k01;
    k * ((act.stall_extend - act.stall_retract) * (1.0 - STALL_MARGIN) / act.ac).sqrt()
}

fn rated_current(plant: &Plant) -> f64 {
    ControllerModel::from_plant(plant, Mismatch::NONE).unwrap().valve.rated_current
}

fn measurement_at(plant: &Plant, pose: Pose, twist: Twist, speeds: Vec6) -> Measurement {
    let legs = stewart_core::inverse_kinematics(plant.geometry(), &pose);
    let (s0, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    Measurement { lengths: legs.lengths, speeds, pose, twist, pressures: s0.pressures }
}

#[test]
fn an_empty_reachable_range_saturates_at_full_current_in_the_direction_of_motion() {
    let plant = Plant::davliakos2008();
    let act = plant.ideal_actuator();
    let i_max = rated_current(&plant);
    let pose = *plant.geometry().neutral();
    let desired = Trajectory::Hold(pose).sample(0.0);
    for sign in [1.0, -1.0] {
        let speed = sign * 1.5 * empty_range_speed(&plant);
        let m = measurement_at(&plant, pose, Twist::zero(), Vec6::repeat(speed));
        // full current reaches at most this force extending (at least, retracting)
        let (lo, hi) = act.force_bounds(speed, i_max);
        for law in [CurrentLaw::Paper, CurrentLaw::Compressible] {
            for saturation in [Saturation::Qp, Saturation::Clip] {
                let model = ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
                let options = ModelBasedOptions { scheme: Scheme::Os, law, saturation, ..Default::default() };
                let mut c = ModelBasedController::new(model, options).unwrap();
                let out = c.update(0.0, &desired, &m).unwrap();
                assert!(out.saturated);
                for i in 0..6 {
                    assert_eq!(out.currents[i], sign * i_max, "{law:?} {saturation:?} leg {i}: {:?}", out.currents);
                    // the commanded force is one the leg can make at this speed
                    assert!(
                        out.forces[i] >= lo && out.forces[i] <= hi,
                        "leg {i}: {} not in [{lo}, {hi}]",
                        out.forces[i]
                    );
                }
            }
        }
    }
}

#[test]
fn random_speeds_demands_and_model_errors_never_panic_and_stay_within_rated_current() {
    let plant = Plant::davliakos2008();
    let g = plant.geometry();
    let i_max = rated_current(&plant);
    let v_empty = empty_range_speed(&plant);
    let mut rng = StdRng::seed_from_u64(10);
    let mut empty_cases = 0;
    for case in 0..400 {
        let mismatch = match case % 3 {
            0 => Mismatch::NONE,
            1 => Mismatch {
                bulk_modulus: rng.random_range(-0.6..1.0),
                dead_volume: rng.random_range(-0.6..1.0),
                ..Mismatch::uniform(rng.random_range(-0.6..1.0))
            },
            _ => Mismatch::random(rng.random_range(0.0..0.9), rng.random()),
        };
        let Ok(model) = ControllerModel::from_plant(&plant, mismatch) else { continue };
        let scheme = [Scheme::Oejf, Scheme::Js, Scheme::Os][(case / 2) % 3];
        let law = [CurrentLaw::Paper, CurrentLaw::Compressible, CurrentLaw::ForceLoop, CurrentLaw::ObserverForceLoop]
            [(case / 3) % 4];
        let saturation = [Saturation::Qp, Saturation::Clip][(case / 9) % 2];
        let gains = Gains { natural_frequency: rng.random_range(0.5..200.0), damping: rng.random_range(0.1..3.0) };
        let options = ModelBasedOptions { scheme, law, saturation, gains, ..Default::default() };
        let mut c = ModelBasedController::new(model, options).unwrap();
        let mut sym = |s: f64| rng.random_range(-s..s);
        let pose = Pose::new(
            g.neutral().position + Vec3::new(sym(0.2), sym(0.2), sym(0.1)),
            so3_exp(&Vec3::new(sym(0.4), sym(0.4), sym(0.4))),
        );
        let twist = Twist::new(Vec3::new(sym(2.0), sym(2.0), sym(2.0)), Vec3::new(sym(3.0), sym(3.0), sym(3.0)));
        let desired = DesiredMotion {
            pose: Pose::new(
                pose.position + Vec3::new(sym(0.3), sym(0.3), sym(0.3)),
                so3_exp(&Vec3::new(sym(0.5), sym(0.5), sym(0.5))),
            ),
            twist: Twist::new(Vec3::new(sym(3.0), sym(3.0), sym(3.0)), Vec3::new(sym(3.0), sym(3.0), sym(3.0))),
            linear_acceleration: Vec3::new(sym(100.0), sym(100.0), sym(100.0)),
            angular_acceleration: Vec3::new(sym(100.0), sym(100.0), sym(100.0)),
        };
        let mut m = measurement_at(&plant, pose, twist, Vec6::zeros());
        for k in 0..4 {
            // leg speeds up to three times the speed at which a range empties
            m.speeds = Vec6::from_fn(|_, _| rng.random_range(-3.0 * v_empty..3.0 * v_empty));
            if m.speeds.iter().any(|v| v.abs() > v_empty) {
                empty_cases += 1;
            }
            let Ok(out) = c.update(k as f64 * 1e-3, &desired, &m) else { continue };
            for i in 0..6 {
                let (f, cur) = (out.forces[i], out.currents[i]);
                assert!(f.is_finite(), "case {case} update {k}: leg {i} force {f}");
                assert!(cur.is_finite() && cur.abs() <= i_max, "case {case} update {k}: leg {i} current {cur}");
            }
        }
    }
    assert!(empty_cases > 500, "only {empty_cases} updates had an empty range");
}

#[test]
fn random_allocations_never_panic_and_keep_each_force_in_its_range() {
    let plant = Plant::davliakos2008();
    let g = plant.geometry();
    let act = plant.ideal_actuator();
    let i_max = rated_current(&plant);
    let v_empty = empty_range_speed(&plant);
    let mut rng = StdRng::seed_from_u64(11);
    let mut qp = ForceAllocator::new();
    for case in 0..500 {
        let pose = Pose::new(
            g.neutral().position + Vec3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), 0.0),
            so3_exp(&Vec3::new(rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4), 0.0)),
        );
        let jac = stewart_core::jacobian(g, &pose);
        let h = allocation_metric(&jac, plant.body(), &pose);
        let demand = Vec6::from_fn(|_, _| rng.random_range(-1e5..1e5));
        let mut lo = Vec6::zeros();
        let mut hi = Vec6::zeros();
        for i in 0..6 {
            (lo[i], hi[i]) = act.force_bounds(rng.random_range(-3.0 * v_empty..3.0 * v_empty), i_max);
            let margin = STALL_MARGIN * (act.stall_extend - act.stall_retract);
            lo[i] = lo[i].max(act.stall_retract + margin);
            hi[i] = hi[i].min(act.stall_extend - margin);
        }
        // an empty range (lower > upper) is pinned to its upper end by both
        let a = qp.solve(&h, &demand, &lo, &hi);
        let clipped = clip_forces(&demand, &lo, &hi);
        for i in 0..6 {
            for (name, f) in [("qp", a.forces[i]), ("clip", clipped[i])] {
                assert!(f.is_finite(), "case {case}: {name} leg {i} force {f}");
                if lo[i] <= hi[i] {
                    assert!(f >= lo[i] && f <= hi[i], "case {case}: {name} leg {i}: {f} not in [{}, {}]", lo[i], hi[i]);
                } else {
                    assert_eq!(f, hi[i], "case {case}: {name} leg {i} with an empty range");
                }
            }
        }
    }
}

/// Each kind of model error changes its own parameters of the controller's
/// copy and no other; `mismatch` is the dynamic and the kinematic together.
#[test]
fn each_kind_of_mismatch_changes_only_its_parameters() {
    let plant = Plant::davliakos2008();
    let (g, c) = (plant.geometry(), plant.cylinder());
    let copy = |m: Mismatch| ControllerModel::from_plant(&plant, m).unwrap();
    let f = 0.05;
    let scaled = |joints: &[Vec3; 6], s: f64| joints.map(|v| v * s);

    let dynamic = copy(Mismatch { dynamic: f, ..Mismatch::NONE });
    assert_eq!(dynamic.geometry.base_joints(), g.base_joints());
    assert_eq!(dynamic.geometry.platform_joints(), g.platform_joints());
    assert!((dynamic.body.mass() - 1.05 * plant.body().mass()).abs() < 1e-12 * plant.body().mass());
    assert!((dynamic.body.inertia_p() - plant.body().inertia_p() * 1.05).norm() < 1e-12);
    assert_eq!(dynamic.cylinder, *c);

    let kinematic = copy(Mismatch { kinematic: f, ..Mismatch::NONE });
    assert_eq!(*kinematic.geometry.base_joints(), scaled(g.base_joints(), 1.05));
    assert_eq!(*kinematic.geometry.platform_joints(), scaled(g.platform_joints(), 1.05));
    assert_eq!(kinematic.body, *plant.body());

    let both = copy(Mismatch::uniform(f));
    assert_eq!((both.geometry.base_joints(), both.body), (kinematic.geometry.base_joints(), dynamic.body));

    let hydraulic = copy(Mismatch { bulk_modulus: -0.2, dead_volume: 0.2, ..Mismatch::NONE });
    assert_eq!(hydraulic.cylinder.bulk_modulus, 0.8 * c.bulk_modulus);
    assert_eq!(hydraulic.cylinder.dead_volume_cap, 1.2 * c.dead_volume_cap);
    assert_eq!(hydraulic.cylinder.dead_volume_rod, 1.2 * c.dead_volume_rod);
    assert_eq!((hydraulic.cylinder.cap_area, hydraulic.cylinder.stroke), (c.cap_area, c.stroke));
    assert_eq!((hydraulic.geometry.base_joints(), hydraulic.body), (g.base_joints(), *plant.body()));
    // the stiffness the compressible law divides by follows: k_h ∝ β, and ∝ 1/V at the stroke's ends
    let ratio = hydraulic.cylinder.hydraulic_stiffness(0.3) / c.hydraulic_stiffness(0.3);
    assert!(ratio < 0.8 && ratio > 0.8 / 1.2, "{ratio}");
}

/// A seeded draw: the mass factor does not depend on the kinematic bound
/// (the joints are drawn first whatever it is), the joints not on the
/// dynamic one, and each stays within its bound.
#[test]
fn seeded_draws_of_the_two_kinds_are_independent() {
    let plant = Plant::davliakos2008();
    let g = plant.geometry();
    let copy = |m: Mismatch| ControllerModel::from_plant(&plant, m).unwrap();
    let both = copy(Mismatch::random(0.05, 9));
    let dynamic = copy(Mismatch { dynamic: 0.05, seed: Some(9), ..Mismatch::NONE });
    let kinematic = copy(Mismatch { kinematic: 0.05, seed: Some(9), ..Mismatch::NONE });
    assert_eq!(dynamic.body, both.body);
    assert_ne!(dynamic.body, *plant.body());
    assert_eq!(dynamic.geometry.base_joints(), g.base_joints());
    assert_eq!(kinematic.geometry.platform_joints(), both.geometry.platform_joints());
    assert_eq!(kinematic.body, *plant.body());
    let ratio = both.body.mass() / plant.body().mass();
    assert!((ratio - 1.0).abs() <= 0.05, "{ratio}");
    for (a, b) in both.geometry.base_joints().iter().zip(g.base_joints()) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 0.05 * b[k].abs() + 1e-15, "{a} vs {b}");
        }
    }
    // a bound out of range names its kind
    for (m, field) in [
        (Mismatch { kinematic: 1.0, seed: Some(1), ..Mismatch::NONE }, "kinematic_mismatch"),
        (Mismatch { dynamic: -1.0, ..Mismatch::NONE }, "dynamic_mismatch"),
        (Mismatch { bulk_modulus: -1.0, ..Mismatch::NONE }, "bulk_modulus_mismatch"),
        (Mismatch { dead_volume: f64::NAN, ..Mismatch::NONE }, "dead_volume_mismatch"),
    ] {
        assert_eq!(ControllerModel::from_plant(&plant, m).unwrap_err().field, field);
    }
}

/// Gains so large that `Kp = ω²` or `Kv = 2ζω` overflow are refused by
/// name when the controller is built, not found as NaN currents at its
/// first update; the largest allowed commands finite currents.
#[test]
fn gains_that_overflow_are_refused_when_the_controller_is_built() {
    let plant = Plant::davliakos2008();
    let model = || ControllerModel::from_plant(&plant, Mismatch::NONE).unwrap();
    for (gains, name) in [
        (Gains { natural_frequency: 1e308, damping: 1.0 }, "natural_frequency"),
        (Gains { natural_frequency: 1e7, damping: 1.0 }, "natural_frequency"),
        (Gains { natural_frequency: 10.0, damping: 1e308 }, "damping"),
    ] {
        let options = ModelBasedOptions { gains, ..Default::default() };
        let e = ModelBasedController::new(model(), options).unwrap_err();
        assert_eq!(e.field, name, "{e}");
        assert!(e.reason.contains("at most 1e6"), "{e}");
    }
    let options = ModelBasedOptions { gains: Gains { natural_frequency: 1e6, damping: 1e6 }, ..Default::default() };
    let mut c = ModelBasedController::new(model(), options).unwrap();
    let pose = *plant.geometry().neutral();
    let m = measurement_at(&plant, pose, Twist::zero(), Vec6::zeros());
    let desired = Trajectory::Hold(Pose::new(pose.position + Vec3::new(0.0, 0.0, 1e-3), pose.orientation)).sample(0.0);
    let out = c.update(0.0, &desired, &m).unwrap();
    assert!(out.currents.iter().all(|i| i.is_finite()), "{:?}", out.currents);
}
