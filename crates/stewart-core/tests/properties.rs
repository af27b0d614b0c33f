//! Property tests (proptest, with shrinking) over inputs a hostile caller
//! can send: forward kinematics on any six f64 lengths, and the plant's
//! right-hand side on any admissible state and command.
//!
//! Each property runs `cases(n)` cases: `n` in the normal test command,
//! 10⁶ with `STEWART_SOAK=1` (docs/reliability.md), or `PROPTEST_CASES`.

#[allow(dead_code)]
mod common;

use proptest::prelude::*;
use proptest::test_runner::Config;
use stewart_core::cancel::Cancel;
use stewart_core::kinematics::forward_kinematics_many;
use stewart_core::math::{Quat, Vec3, Vec6};
use stewart_core::plant::{Input, Plant, State, derivative};
use stewart_core::{FkError, FkOptions, Geometry, Pose, Twist, forward_kinematics, leg_lengths};

/// Cases per property: `normal` unless a soak or an explicit count is asked for.
fn cases(normal: u32) -> Config {
    let soak = std::env::var("STEWART_SOAK").is_ok_and(|v| v == "1");
    let explicit = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok());
    let cases = explicit.unwrap_or(if soak { 1_000_000 } else { normal });
    // a failure is reported with its shrunk input; nothing is persisted next to the sources
    Config { cases, failure_persistence: None, ..Config::default() }
}

/// Any f64: every class (NaN, ±inf, subnormal, zero, huge) as often as normal values.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        proptest::num::f64::ANY,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(0.0),
        Just(-1.0),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        -1e6..1e6f64,
    ]
}

/// A rotation of up to `max_angle` [rad] about any axis.
fn rotation(max_angle: f64) -> impl Strategy<Value = Quat> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, 0.0..=max_angle).prop_map(|(x, y, z, angle)| {
        let axis = Vec3::new(x, y, z);
        let n = axis.norm();
        if n < 1e-6 { Quat::identity() } else { Quat::from_scaled_axis(axis / n * angle) }
    })
}

/// A pose of the davliakos2008 workspace: |x|, |y| ≤ 0.2 m, |z − 1.26| ≤ 0.1 m, rotations ≤ 30°.
fn workspace_pose() -> impl Strategy<Value = Pose> {
    (-0.2..0.2f64, -0.2..0.2f64, 1.16..1.36f64, rotation(30f64.to_radians()))
        .prop_map(|(x, y, z, q)| Pose::new(Vec3::new(x, y, z), q))
}

/// Lengths of a workspace pose with some legs replaced by any f64, or scaled.
fn hostile_lengths() -> impl Strategy<Value = Vec6> {
    let ik = |p: &Pose| leg_lengths(&Geometry::davliakos2008(), p);
    prop_oneof![
        proptest::array::uniform6(any_f64()).prop_map(Vec6::from),
        (workspace_pose(), 0..6usize, any_f64()).prop_map(move |(p, leg, v)| {
            let mut l = ik(&p);
            l[leg] = v;
            l
        }),
        (workspace_pose(), 0..6usize, -3.0..3.0f64).prop_map(move |(p, leg, e)| {
            let mut l = ik(&p);
            l[leg] *= 10f64.powf(e);
            l
        }),
    ]
}

/// The assembly-mode rule of forward kinematics (docs/model.md §4) for a
/// neutral pose above the base: the platform joints' centre above the base
/// joints' plane, the platform normal within 90° of the neutral one.
fn is_physical(g: &Geometry, pose: &Pose) -> bool {
    let a_z = g.base_joints().iter().map(|a| a.z).sum::<f64>() / 6.0;
    let b = g.platform_joints().iter().fold(Vec3::zeros(), |s, b| s + b) / 6.0;
    let normal = |p: &Pose| p.orientation * Vec3::z();
    (pose.position + pose.orientation * b).z - a_z > 0.0 && normal(pose).dot(&normal(g.neutral())) > 0.0
}

/// What every FK answer must be: a typed error, or a finite physical pose
/// whose leg lengths are the ones asked for.
fn check_fk_answer(g: &Geometry, l: &Vec6, r: &Result<stewart_core::FkSolution, FkError>) -> Result<(), TestCaseError> {
    if let Ok(s) = r {
        prop_assert!(s.pose.is_finite() && s.residual.is_finite(), "{l:?} gave {s:?}");
        prop_assert!(is_physical(g, &s.pose), "{l:?} gave another assembly {s:?}");
        let back = leg_lengths(g, &s.pose);
        prop_assert!((back - l).amax() <= 1e-9, "IK {back:?} of the FK pose is not {l:?}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(2000))]

    #[test]
    fn fk_of_any_lengths_is_a_typed_error_or_a_true_physical_pose(
        l in hostile_lengths(),
        guess in proptest::option::of(workspace_pose()),
    ) {
        let g = Geometry::davliakos2008();
        let r = forward_kinematics(&g, &l, guess.as_ref(), &FkOptions::default());
        check_fk_answer(&g, &l, &r)?;
    }

    #[test]
    fn fk_inverts_ik_over_the_workspace(pose in workspace_pose(), guess in proptest::option::of(workspace_pose())) {
        let g = Geometry::davliakos2008();
        let l = leg_lengths(&g, &pose);
        let r = forward_kinematics(&g, &l, guess.as_ref(), &FkOptions::default());
        prop_assert!(r.is_ok(), "{pose:?} from {guess:?}: {r:?}");
        check_fk_answer(&g, &l, &r)?;
    }

    #[test]
    fn warm_started_fk_batches_answer_every_row_truthfully(
        rows in proptest::collection::vec(hostile_lengths(), 1..8),
    ) {
        let g = Geometry::davliakos2008();
        let answers = forward_kinematics_many(&g, rows.iter().copied(), None, true, &FkOptions::default(), &Cancel::never())
            .expect("default options are valid and nothing cancels");
        prop_assert_eq!(answers.len(), rows.len());
        for (l, r) in rows.iter().zip(&answers) {
            check_fk_answer(&g, l, r)?;
        }
    }
}

static PLANTS: std::sync::LazyLock<Vec<Plant>> = std::sync::LazyLock::new(common::plants);

/// An admissible state of `plant`: a workspace pose whose legs are within
/// their strokes, a bounded twist, chamber pressures between vapour (0 Pa)
/// and twice the supply, valve and friction states in their ranges.
#[derive(Clone, Debug)]
struct Case {
    plant: usize,
    /// from the plant's neutral pose
    offset: Pose,
    twist: Twist,
    pressures: [[f64; 2]; 6],
    supply: f64,
    commands: Vec6,
    spool: Vec6,
    bristles: Vec6,
}

fn plant_case() -> impl Strategy<Value = Case> {
    let unit6 = || proptest::array::uniform6(-1.0..1.0f64).prop_map(Vec6::from);
    (
        0..PLANTS.len(),
        (-0.15..0.15f64, -0.15..0.15f64, -0.1..0.1f64, rotation(20f64.to_radians())),
        (proptest::array::uniform3(-1.0..1.0f64), proptest::array::uniform3(-2.0..2.0f64)),
        proptest::array::uniform6(proptest::array::uniform2(0.0..=2.0f64)),
        0.0..=1.5f64,
        (proptest::array::uniform6(-2.0..2.0f64), unit6(), unit6()),
    )
        .prop_map(|(plant, (x, y, z, q), (v, w), p, supply, (c, spool, bristles))| Case {
            plant,
            offset: Pose::new(Vec3::new(x, y, z), q),
            twist: Twist::new(Vec3::from(v), Vec3::from(w)),
            pressures: p,
            supply,
            commands: Vec6::from(c),
            spool,
            bristles,
        })
}

/// The pose of a case: its offset from the plant's neutral pose, halved
/// until every leg is within its stroke (the neutral pose is).
fn pose_of(plant: &Plant, offset: &Pose) -> Pose {
    let g = plant.geometry();
    let neutral = g.neutral();
    let mut f = 1.0;
    loop {
        let pose = Pose::new(
            neutral.position + f * offset.position,
            Quat::from_scaled_axis(f * offset.orientation.scaled_axis()) * neutral.orientation,
        );
        if leg_lengths(g, &pose).iter().all(|l| (g.min_length()..=g.max_length()).contains(l)) {
            return pose;
        }
        f *= 0.5;
    }
}

/// The state and input of a case, scaled to its plant: pressures and supply
/// as fractions of the nominal supply, commands of the rated command (up to
/// twice it), spool and bristles within their ranges.
fn state_of(plant: &Plant, c: &Case) -> (State, Input) {
    let ps = plant.supply().pressure;
    let pressures = c.pressures.map(|[a, b]| [a * ps, b * ps]);
    let mut state = plant.state(pose_of(plant, &c.offset), c.twist, pressures);
    state.supply_pressure = c.supply * ps;
    state.spool = c.spool * plant.valve().rated_command();
    state.bristles = c.bristles * 1e-4;
    (state, Input::new(c.commands * plant.valve().rated_command()))
}

proptest! {
    #![proptest_config(cases(1000))]

    #[test]
    fn the_plant_derivative_is_finite_on_every_admissible_state(c in plant_case()) {
        let plant = &PLANTS[c.plant];
        let (state, input) = state_of(plant, &c);
        let rate = derivative(plant, &state, &input);
        let finite = rate.to_array().iter().all(|v| v.is_finite());
        prop_assert!(finite, "{c:?} gave {rate:?}");
        prop_assert!(rate.leg_forces.iter().all(|f| f.is_finite()) && rate.hydraulic_power.is_finite());
    }
}
