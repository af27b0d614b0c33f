//! Property tests of the kinematics over the workspace: forward kinematics
//! inverts inverse kinematics (cold and warm starts, 100 % convergence), and
//! the Jacobian, leg rates and statics agree with each other and with finite
//! differences.
//!
//! Workspace of `davliakos2008`: |x|, |y| ≤ 0.2 m, |z − 1.26| ≤ 0.1 m,
//! rotations up to 30° about any axis. Poses are drawn from a seeded
//! generator, so a failure names a reproducible pose.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use stewart_core::cancel::Cancel;
use stewart_core::math::{Quat, Vec3, Vec6, so3_exp};
use stewart_core::{
    FkError, FkOptions, Geometry, Pose, Twist, forward_kinematics, inverse_kinematics, jacobian, leg_lengths,
    leg_rates, statics,
};

const POSE_TOL_M: f64 = 1e-9;
const POSE_TOL_RAD: f64 = 1e-9;

fn unit_vector(rng: &mut StdRng) -> Vec3 {
    loop {
        let v = Vec3::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

/// Uniform in the box `centre ± half`, rotated by up to `max_angle` about a uniform random axis.
fn random_pose(rng: &mut StdRng, centre: Vec3, half: Vec3, max_angle: f64) -> Pose {
    let p = centre
        + Vec3::new(
            rng.random_range(-half.x..=half.x),
            rng.random_range(-half.y..=half.y),
            rng.random_range(-half.z..=half.z),
        );
    let angle = rng.random_range(0.0..=max_angle);
    Pose::new(p, Quat::from_scaled_axis(unit_vector(rng) * angle))
}

fn davliakos_pose(rng: &mut StdRng) -> Pose {
    random_pose(rng, Vec3::new(0.0, 0.0, 1.26), Vec3::new(0.2, 0.2, 0.1), 30f64.to_radians())
}

/// `pose` moved by `dist` [m] and turned by `angle` [rad], in random directions.
fn nearby(rng: &mut StdRng, pose: &Pose, dist: f64, angle: f64) -> Pose {
    let dp = dist * unit_vector(rng);
    let dr = angle * unit_vector(rng);
    Pose::new(pose.position + dp, Quat::from_scaled_axis(dr) * pose.orientation)
}

/// FK of IK(pose) from `guess`, checked against the pose.
fn check_round_trip(g: &Geometry, pose: &Pose, guess: Option<&Pose>, what: &str) -> u32 {
    let opts = FkOptions::default();
    let lengths = leg_lengths(g, pose);
    let s = forward_kinematics(g, &lengths, guess, &opts)
        .unwrap_or_else(|e| panic!("{what}: no convergence for {pose:?} from {guess:?}: {e}"));
    let dp = (s.pose.position - pose.position).norm();
    let dr = s.pose.orientation.angle_to(&pose.orientation);
    assert!(
        dp <= POSE_TOL_M && dr <= POSE_TOL_RAD,
        "{what}: {pose:?} gave {:?} (|dp| {dp:e} m, angle {dr:e} rad)",
        s.pose
    );
    assert!(s.residual <= opts.tolerance, "{what}: residual {}", s.residual);
    // the reported residual is the true one at the returned pose
    let true_residual = (leg_lengths(g, &s.pose) - lengths).amax();
    assert!(true_residual <= 2.0 * opts.tolerance, "{what}: reported {} true {true_residual}", s.residual);
    // NaN only when the guess already solved the problem and nothing was factorised
    assert!((s.pivot_ratio.is_finite() && s.pivot_ratio >= 1.0) || (s.iterations == 0 && s.pivot_ratio.is_nan()));
    s.iterations
}

#[test]
fn fk_inverts_ik_cold_start_over_the_workspace() {
    let g = Geometry::davliakos2008();
    let mut rng = StdRng::seed_from_u64(1);
    let n = 3000;
    let mut iterations = 0;
    for _ in 0..n {
        iterations += check_round_trip(&g, &davliakos_pose(&mut rng), None, "cold");
    }
    // the corners of the box at the largest rotation, about the coordinate axes and diagonals
    let axes = [Vec3::x(), Vec3::y(), Vec3::z(), Vec3::new(1.0, 1.0, 1.0).normalize(), Vec3::new(1.0, -1.0, 0.5)];
    for sx in [-0.2, 0.2] {
        for sy in [-0.2, 0.2] {
            for sz in [1.16, 1.36] {
                for axis in axes {
                    for sign in [-1.0, 1.0] {
                        let q = Quat::from_scaled_axis(axis.normalize() * sign * 30f64.to_radians());
                        check_round_trip(&g, &Pose::new(Vec3::new(sx, sy, sz), q), None, "corner");
                    }
                }
            }
        }
    }
    let mean = iterations as f64 / n as f64;
    assert!(mean < 10.0, "mean cold-start iterations {mean}");
}

#[test]
fn fk_inverts_ik_warm_start_over_the_workspace() {
    let g = Geometry::davliakos2008();
    let mut rng = StdRng::seed_from_u64(2);
    let n = 3000;
    let mut iterations = 0;
    for k in 0..n {
        let pose = davliakos_pose(&mut rng);
        // a control-loop step (1 mm, 0.1°) and a larger jump (2 cm, 3°)
        let (d, a) = if k % 2 == 0 { (1e-3, 0.1f64.to_radians()) } else { (2e-2, 3f64.to_radians()) };
        let guess = nearby(&mut rng, &pose, d, a);
        iterations += check_round_trip(&g, &pose, Some(&guess), "warm");
    }
    let mean = iterations as f64 / n as f64;
    assert!(mean < 5.0, "mean warm-start iterations {mean}");
    // a guess that already solves the problem takes no step
    let pose = davliakos_pose(&mut rng);
    assert_eq!(check_round_trip(&g, &pose, Some(&pose), "exact guess"), 0);
}

#[test]
fn fk_inverts_ik_on_the_bose_envelope() {
    // docs/model.md §2.2: surge, sway ±0.05 m, heave ±0.15 m, rotations ±10°
    let g = Geometry::bose(10f64.to_radians()).unwrap();
    let centre = g.neutral().position;
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..1000 {
        let pose = random_pose(&mut rng, centre, Vec3::new(0.05, 0.05, 0.15), 10f64.to_radians());
        check_round_trip(&g, &pose, None, "bose cold");
        let guess = nearby(&mut rng, &pose, 1e-3, 0.1f64.to_radians());
        check_round_trip(&g, &pose, Some(&guess), "bose warm");
    }
}

#[test]
fn fk_reports_unreachable_lengths() {
    let g = Geometry::davliakos2008();
    let o = FkOptions::default();
    for l in [0.05, 0.2, 0.4] {
        let r = forward_kinematics(&g, &Vec6::repeat(l), None, &o);
        assert!(matches!(r, Err(FkError::NotConverged { .. } | FkError::Singular { .. })), "{l}: {r:?}");
    }
    // equal long legs have a solution: the platform high above the base
    let high = forward_kinematics(&g, &Vec6::repeat(10.0), None, &o).unwrap();
    assert!(high.pose.position.z > 9.0 && high.residual <= o.tolerance);
    // one leg far too long for the others
    let mut l = leg_lengths(&g, g.neutral());
    l[3] += 1.5;
    assert!(forward_kinematics(&g, &l, None, &o).is_err());
    let mut l = leg_lengths(&g, g.neutral());
    l[0] = f64::INFINITY;
    assert!(matches!(forward_kinematics(&g, &l, None, &o), Err(FkError::InvalidLength { leg: 0, .. })));
}

#[test]
fn jacobian_rates_and_statics_agree_over_the_workspace() {
    let g = Geometry::davliakos2008();
    let mut rng = StdRng::seed_from_u64(4);
    let h = 1e-6;
    for _ in 0..200 {
        let pose = davliakos_pose(&mut rng);
        let j = jacobian(&g, &pose);
        let twist = Twist::new(0.3 * unit_vector(&mut rng), 0.5 * unit_vector(&mut rng));
        let xi = twist.to_vec6();
        // leg rates are J ξ, and match a central difference of the lengths along the twist
        let rates = leg_rates(&g, &pose, &twist);
        assert!((rates - j * xi).norm() < 1e-13);
        let moved = |s: f64| {
            let p = Pose::new(pose.position + s * twist.linear, so3_exp(&(s * twist.angular)) * pose.orientation);
            leg_lengths(&g, &p)
        };
        let fd = (moved(h) - moved(-h)) / (2.0 * h);
        assert!((fd - rates).norm() < 1e-8, "{fd} vs {rates}");
        // statics is Jᵀ F, and virtual work balances
        let forces = Vec6::from_fn(|_, _| rng.random_range(-5e3..5e3));
        let wrench = statics(&g, &pose, &forces);
        assert!((wrench - j.transpose() * forces).norm() < 1e-9);
        assert!((forces.dot(&rates) - wrench.dot(&xi)).abs() < 1e-8);
        // the platform-joint arms have the geometry's length in every pose
        let legs = inverse_kinematics(&g, &pose);
        for i in 0..6 {
            assert!((legs.arms_w[i].norm() - g.platform_joints()[i].norm()).abs() < 1e-14);
            assert!((legs.directions[i].norm() - 1.0).abs() < 1e-14);
        }
    }
}

/// The assembly-mode rule of the fk module, for a neutral pose above the
/// base: the platform joints' centre is above the base joints' plane and the
/// platform normal within 90° of the neutral one.
fn is_physical(g: &Geometry, pose: &Pose) -> bool {
    let a_z = g.base_joints().iter().map(|a| a.z).sum::<f64>() / 6.0;
    let b = g.platform_joints().iter().fold(Vec3::zeros(), |s, b| s + b) / 6.0;
    let normal = |p: &Pose| p.orientation * Vec3::z();
    (pose.position + pose.orientation * b).z - a_z > 0.0 && normal(pose).dot(&normal(g.neutral())) > 0.0
}

/// A length set of one of the kinds a hostile caller sends: random finite
/// magnitudes over the whole f64 range, reachable sets, sets with one leg
/// perturbed, and NaN / ±inf / 0 / negative entries.
/// Also says whether the set is IK of a workspace pose.
fn hostile_lengths(rng: &mut StdRng, g: &Geometry) -> (Vec6, bool) {
    let l = match rng.random_range(0..5) {
        0 => Vec6::from_fn(|_, _| 10f64.powf(rng.random_range(-300.0..308.0))),
        1 => Vec6::repeat(10f64.powf(rng.random_range(-300.0..308.25))),
        2 => return (leg_lengths(g, &davliakos_pose(rng)), true),
        3 => {
            let mut l = leg_lengths(g, &davliakos_pose(rng));
            l[rng.random_range(0..6)] *= 10f64.powf(rng.random_range(-3.0..3.0));
            l
        }
        _ => {
            let mut l = leg_lengths(g, &davliakos_pose(rng));
            let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.4, f64::MAX, f64::MIN_POSITIVE];
            l[rng.random_range(0..6)] = bad[rng.random_range(0..bad.len())];
            l
        }
    };
    (l, false)
}

#[test]
fn fk_on_hostile_lengths_is_an_error_or_a_true_physical_pose() {
    let g = Geometry::davliakos2008();
    let o = FkOptions::default();
    let mut rng = StdRng::seed_from_u64(10);
    let mut converged = 0;
    for case in 0..5000 {
        let (l, reachable) = hostile_lengths(&mut rng, &g);
        let guess = (case % 2 == 1).then(|| davliakos_pose(&mut rng));
        let r = forward_kinematics(&g, &l, guess.as_ref(), &o);
        assert!(r.is_ok() || !reachable, "case {case}: {l:?} gave {r:?}");
        let Ok(s) = r else { continue };
        converged += 1;
        assert!(s.pose.is_finite() && s.residual.is_finite(), "case {case}: {l:?} gave {s:?}");
        assert!(is_physical(&g, &s.pose), "case {case}: {l:?} gave another assembly {s:?}");
        let back = leg_lengths(&g, &s.pose);
        assert!((back - l).amax() <= 1e-9, "case {case}: IK {back:?} of the FK pose is not {l:?}");
    }
    assert!(converged > 1000, "{converged} converged");
}

#[test]
fn fk_of_huge_equal_lengths_is_a_typed_error() {
    let g = Geometry::davliakos2008();
    let o = FkOptions::default();
    for l in [1e308, f64::MAX, 1e200, 1e154, 1e7] {
        let r = forward_kinematics(&g, &Vec6::repeat(l), None, &o);
        assert!(matches!(r, Err(FkError::InvalidLength { leg: 0, .. })), "{l}: {r:?}");
    }
}

#[test]
fn fk_rejects_lengths_no_pose_can_realise_at_once() {
    // legs 0 and 3 differ by more than their joints' separations allow
    let g = Geometry::davliakos2008();
    let (a, b) = (g.base_joints(), g.platform_joints());
    let reach = (a[0] - a[3]).norm() + (b[0] - b[3]).norm();
    let mut l = leg_lengths(&g, g.neutral());
    l[3] = l[0] + reach * 1.01;
    let r = forward_kinematics(&g, &l, None, &FkOptions::default());
    assert!(matches!(r, Err(FkError::Unreachable { legs: [0, 3], .. })), "{r:?}");
}

#[test]
fn warm_started_fk_returns_the_physical_assembly() {
    // unrelated rows warm-started from each other, and guesses in the mirror
    // assembly (the platform reflected through the base plane): every solution
    // is the physical pose whose lengths were given
    let g = Geometry::davliakos2008();
    let o = FkOptions::default();
    let mut rng = StdRng::seed_from_u64(12);
    let poses: Vec<Pose> = (0..2000).map(|_| davliakos_pose(&mut rng)).collect();
    let rows: Vec<Vec6> = poses.iter().map(|p| leg_lengths(&g, p)).collect();
    let warm =
        stewart_core::kinematics::forward_kinematics_many(&g, rows.iter().copied(), None, true, &o, &Cancel::never())
            .unwrap();
    for (k, (s, pose)) in warm.iter().zip(&poses).enumerate() {
        let s = s.as_ref().unwrap_or_else(|e| panic!("row {k}: {e}"));
        assert!(is_physical(&g, &s.pose), "row {k}: another assembly {s:?}");
        assert!((s.pose.position - pose.position).norm() < 1e-9, "row {k}: {s:?} is not {pose:?}");
    }
    for k in 0..200 {
        let pose = &poses[k];
        // the reflection through the (planar) base: p_z → −p_z, R → M R M with M = diag(1, 1, −1)
        let q = pose.orientation.quaternion();
        let mirror = Pose::new(
            Vec3::new(pose.position.x, pose.position.y, -pose.position.z),
            Quat::new_normalize(nalgebra::Quaternion::new(q.w, -q.i, -q.j, q.k)),
        );
        assert!((leg_lengths(&g, &mirror) - rows[k]).amax() < 1e-12, "the mirror realises the same lengths");
        for guess in [mirror, Pose::from_position(-g.neutral().position)] {
            let s = forward_kinematics(&g, &rows[k], Some(&guess), &o).unwrap();
            assert!((s.pose.position - pose.position).norm() < 1e-9, "pose {k} from {guess:?}: {s:?}");
        }
    }
}

#[test]
fn warm_started_fk_on_random_stroke_lengths_is_physical() {
    // unrelated rows of random lengths inside the stroke, each warm-started
    // from the last converged one: every converged row is the physical mode
    let g = Geometry::davliakos2008();
    let o = FkOptions::default();
    let mut rng = StdRng::seed_from_u64(13);
    let rows: Vec<Vec6> =
        (0..3000).map(|_| Vec6::from_fn(|_, _| rng.random_range(g.min_length()..=g.max_length()))).collect();
    let warm =
        stewart_core::kinematics::forward_kinematics_many(&g, rows.iter().copied(), None, true, &o, &Cancel::never())
            .unwrap();
    let mut converged = 0;
    for (k, (s, l)) in warm.iter().zip(&rows).enumerate() {
        let Ok(s) = s else { continue };
        converged += 1;
        assert!(is_physical(&g, &s.pose), "row {k}: another assembly {s:?}");
        assert!((leg_lengths(&g, &s.pose) - l).amax() <= 1e-9, "row {k}");
    }
    assert!(converged > 300, "{converged} of {} converged", rows.len());
}
