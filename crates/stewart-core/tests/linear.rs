//! Linear models and hydraulic natural frequencies against independent
//! truths: finite differences of `derivative` written here at other steps,
//! the kinematics of the rotation vector, the forward dynamics of massive
//! legs, and the single-leg analytic frequency.

#[path = "common/legs.rs"]
mod legs;

use legs::{heavy_legs, off_neutral};
use nalgebra::DMatrix;
use stewart_core::dynamics::{mass_matrix, platform_acceleration_with_legs};
use stewart_core::hydraulics::{Accumulator, Friction, FrictionModel, SpoolDynamics, Valve};
use stewart_core::kinematics::{Geometry, inverse_kinematics};
use stewart_core::math::{Vec3, Vec6, skew, so3_exp};
use stewart_core::plant::{Input, Output, Plant, State, derivative, linearize};
use stewart_core::{Pose, Twist};

/// The plant's rates that `A`'s rows 6.. hold, from the state as the plant sees it.
fn rates(plant: &Plant, s: &State, input: &Input) -> Vec<f64> {
    let r = derivative(plant, s, input);
    let mut v: Vec<f64> = r.linear_acceleration.iter().chain(r.angular_acceleration.iter()).copied().collect();
    v.extend(r.pressure_rates.iter().flatten());
    v
}

/// A state off rest: the equilibrium at a tilted pose, then moving, with pressures off their hold.
fn moving_state(plant: &Plant) -> (State, Input) {
    let pose = off_neutral(plant.geometry());
    let (mut s, hold) = plant.equilibrium(&pose).unwrap();
    s.twist = Twist::new(Vec3::new(0.004, -0.003, 0.006), Vec3::new(0.02, -0.01, 0.03));
    for (i, p) in s.pressures.iter_mut().enumerate() {
        p[0] += 1e4 * (i as f64 + 1.0);
        p[1] -= 5e3 * (i as f64);
    }
    (s, Input::new(hold + Vec6::new(1e-4, -2e-4, 3e-4, 0.0, 1e-4, -1e-4)))
}

fn assert_columns_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let scale = want.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= tol * scale, "{what}, row {k}: {g} vs {w} (column scale {scale})");
    }
}

#[test]
fn state_columns_match_independent_differences_of_the_derivative() {
    for plant in [Plant::davliakos2008(), Plant::bose(0.2).unwrap()] {
        let (s0, input) = moving_state(&plant);
        let lin = linearize(&plant, &s0, &input, &[]).unwrap();
        assert_eq!(lin.a.shape(), (24, 24));
        let column = |j: usize| -> Vec<f64> { (6..24).map(|i| lin.a[(i, j)]).collect() };
        // each perturbation applied to the State directly, with a step unlike the model's
        let perturbed = |j: usize, h: f64| -> State {
            let mut s = s0;
            match j {
                0..=2 => s.pose.position[j] += h,
                3..=5 => {
                    let mut axis = Vec3::zeros();
                    axis[j - 3] = h;
                    s.pose.orientation = so3_exp(&axis) * s0.pose.orientation;
                }
                6..=8 => s.twist.linear[j - 6] += h,
                9..=11 => s.twist.angular[j - 9] += h,
                _ => s.pressures[(j - 12) / 2][(j - 12) % 2] += h,
            }
            s
        };
        for j in 0..24 {
            let h = match j {
                0..=5 => 2e-6,
                6..=11 => 2e-8,
                _ => 2.0,
            };
            let (up, down) = (rates(&plant, &perturbed(j, h), &input), rates(&plant, &perturbed(j, -h), &input));
            let want: Vec<f64> = up.iter().zip(&down).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            assert_columns_close(&format!("column {} ({})", j, lin.states[j]), &column(j), &want, 1e-5);
        }
        // the pose rows: ṗ = v, and δθ̇ = J_l⁻¹(δθ) ω, whose slope at δθ = 0 is ½ [ω]×
        let half_w = 0.5 * skew(&s0.twist.angular);
        for r in 0..3 {
            for c in 0..24 {
                let want_p = if c == r + 6 { 1.0 } else { 0.0 };
                let want_theta = match c {
                    3..=5 => half_w[(r, c - 3)],
                    9..=11 if c == r + 9 => 1.0,
                    _ => 0.0,
                };
                assert!((lin.a[(r, c)] - want_p).abs() < 1e-9, "ṗ row {r} col {c}: {}", lin.a[(r, c)]);
                assert!((lin.a[(r + 3, c)] - want_theta).abs() < 1e-7, "δθ̇ row {r} col {c}: {}", lin.a[(r + 3, c)]);
            }
        }
    }
}

#[test]
fn input_columns_and_outputs_match_independent_differences() {
    let plant = Plant::davliakos2008();
    let (s0, input) = moving_state(&plant);
    let outputs = [Output::Pose, Output::LegLengths, Output::LegSpeeds, Output::Pressures, Output::LegForces];
    let lin = linearize(&plant, &s0, &input, &outputs).unwrap();
    assert_eq!(lin.c.shape(), (36, 24));
    assert_eq!(lin.d.shape(), (36, 6));
    assert_eq!(lin.outputs[0], "x");
    assert_eq!(lin.outputs[6], "l1");
    assert_eq!(lin.outputs[35], "F6");
    for j in 0..6 {
        let h = 1e-7;
        let (mut up, mut down) = (input, input);
        up.commands[j] += h;
        down.commands[j] -= h;
        let (fu, fd) = (rates(&plant, &s0, &up), rates(&plant, &s0, &down));
        let want: Vec<f64> = fu.iter().zip(&fd).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        let got: Vec<f64> = (6..24).map(|i| lin.b[(i, j)]).collect();
        assert_columns_close(&format!("B column {j}"), &got, &want, 1e-5);
        // a command moves only the valve's own leg's pressures, at once nothing else
        for i in 0..24 {
            if i != 12 + 2 * j && i != 13 + 2 * j {
                assert!(lin.b[(i, j)].abs() < 1e-6 * lin.b[(12 + 2 * j, j)].abs(), "B[{i}, {j}] = {}", lin.b[(i, j)]);
            }
        }
    }
    // leg lengths: C = J in the pose columns (l̇ = J [v; ω] and δl = J δx)
    let j = inverse_kinematics(plant.geometry(), &s0.pose).jacobian();
    for r in 0..6 {
        for c in 0..6 {
            assert!((lin.c[(6 + r, c)] - j[(r, c)]).abs() < 1e-8, "∂l/∂x [{r}, {c}]");
            assert!((lin.c[(12 + r, 6 + c)] - j[(r, c)]).abs() < 1e-8, "∂l̇/∂v [{r}, {c}]");
        }
    }
    // pressures: the identity on their states; the pose block is the identity on the pose states
    for r in 0..12 {
        for c in 0..24 {
            let want = if c == 12 + r { 1.0 } else { 0.0 };
            assert!((lin.c[(18 + r, c)] - want).abs() < 1e-8, "pressure C [{r}, {c}] = {}", lin.c[(18 + r, c)]);
        }
    }
    for r in 0..6 {
        for c in 0..24 {
            let want = if c == r { 1.0 } else { 0.0 };
            assert!((lin.c[(r, c)] - want).abs() < 1e-9, "pose C [{r}, {c}] = {}", lin.c[(r, c)]);
        }
    }
    // leg forces on massless legs: A1 on p1 and −A2 on p2 (minus the friction slope on l̇)
    let cyl = plant.cylinder();
    for i in 0..6 {
        assert!((lin.c[(30 + i, 12 + 2 * i)] - cyl.cap_area).abs() < 1e-9 * cyl.cap_area);
        assert!((lin.c[(30 + i, 13 + 2 * i)] + cyl.rod_area).abs() < 1e-9 * cyl.cap_area);
    }
    assert!(lin.d.iter().all(|v| v.abs() < 1e-9), "no feed-through without spool dynamics");
}

#[test]
fn the_step_choice_is_accurate_to_the_stated_tolerance() {
    // the same columns at steps 4× larger and smaller agree, so truncation and
    // rounding are both small at the chosen step
    let plant = Plant::davliakos2008();
    let (s0, input) = moving_state(&plant);
    let lin = linearize(&plant, &s0, &input, &[]).unwrap();
    let f = |s: &State| rates(&plant, s, &input);
    for (h, tol) in [(4.0 * 6e-7, 1e-8), (6e-7 / 4.0, 1e-8)] {
        for axis in 0..3 {
            let (mut up, mut down) = (s0, s0);
            up.pose.position[axis] += h;
            down.pose.position[axis] -= h;
            let want: Vec<f64> = f(&up).iter().zip(&f(&down)).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            let got: Vec<f64> = (6..24).map(|i| lin.a[(i, axis)]).collect();
            assert_columns_close(&format!("position {axis} at h = {h}"), &got, &want, tol);
        }
    }
}

#[test]
fn optional_states_extend_the_layout() {
    let mut p = Plant::davliakos2008().params().clone();
    if let Valve::Servo(v) = &mut p.valve {
        v.spool = SpoolDynamics::SecondOrder { natural_frequency: 600.0, damping: 0.7 };
    }
    p.friction = Friction { model: FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 }, ..Friction::default() };
    p.supply.accumulator = Some(Accumulator { capacitance: 1e-11, pump_max_flow: 1e-3, regulation_band: 5e5 });
    let plant = Plant::new(p).unwrap();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let lin = linearize(&plant, &s0, &Input::new(hold), &[Output::LegForces]).unwrap();
    assert_eq!(lin.a.shape(), (43, 43));
    assert_eq!(lin.states[24], "spool1");
    assert_eq!(lin.states[30], "spool_rate1");
    assert_eq!(lin.states[36], "supply_pressure");
    assert_eq!(lin.states[37], "bristle1");
    // the spool: a second-order lag, so the command drives the spool's rate only and
    // the spool's rate row holds −ω_n² and −2 ζ ω_n
    let (wn, zeta) = (600.0_f64, 0.7);
    for k in 0..6 {
        assert!((lin.a[(24 + k, 30 + k)] - 1.0).abs() < 1e-6);
        assert!((lin.a[(30 + k, 24 + k)] + wn * wn).abs() < 1e-6 * wn * wn, "{}", lin.a[(30 + k, 24 + k)]);
        assert!((lin.a[(30 + k, 30 + k)] + 2.0 * zeta * wn).abs() < 1e-6 * wn, "{}", lin.a[(30 + k, 30 + k)]);
        assert!((lin.b[(30 + k, k)] - wn * wn).abs() < 1e-6 * wn * wn);
        assert!(lin.b[(12 + 2 * k, k)].abs() < 1e-6, "the command reaches the flows through the spool only");
    }
    // LuGre: the bristles carry force, so leg forces depend on them
    assert!(lin.c[(0, 37)].abs() > 1e5);
}

#[test]
fn bad_states_and_outputs_are_errors_naming_the_field() {
    let plant = Plant::davliakos2008();
    let (mut s, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    s.pressures[2][1] = f64::NAN;
    assert_eq!(linearize(&plant, &s, &Input::new(hold), &[]).unwrap_err().field, "pressures[2][1]");
    let (s, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let mut bad = hold;
    bad[4] = f64::INFINITY;
    assert_eq!(linearize(&plant, &s, &Input::new(bad), &[]).unwrap_err().field, "commands[4]");
    assert_eq!(Output::from_name("forces").unwrap_err().field, "outputs");
    assert_eq!(Output::from_name("leg_forces").unwrap(), Output::LegForces);
}

#[test]
fn massive_leg_mass_matrix_is_the_forward_dynamics_response() {
    // at rest, x(S) − x(0) = M⁻¹ Jᵀ S: the forward dynamics is affine in the slide forces
    let g = Geometry::bose(0.2).unwrap();
    let body = *Plant::bose(0.2).unwrap().body();
    let legs = heavy_legs();
    let pose = off_neutral(&g);
    let k = inverse_kinematics(&g, &pose);
    let m = mass_matrix(&body, &legs, &k, &pose);
    assert!((m - m.transpose()).norm() < 1e-12 * m.norm(), "symmetric");
    let at = |s: &Vec6| {
        let a = platform_acceleration_with_legs(&body, &legs, &k, &pose, &Twist::zero(), s);
        Vec6::new(a.linear.x, a.linear.y, a.linear.z, a.angular.x, a.angular.y, a.angular.z)
    };
    let s = Vec6::new(300.0, -200.0, 150.0, 400.0, -100.0, 250.0);
    let dx = at(&s) - at(&Vec6::zeros());
    let lhs = m * dx;
    let rhs = k.jacobian().transpose() * s;
    assert!((lhs - rhs).norm() < 1e-9 * rhs.norm(), "{lhs} vs {rhs}");
    // massless legs: diag(m I, I_W)
    let m0 = mass_matrix(&body, &stewart_core::dynamics::LegInertia::massless(), &k, &pose);
    assert!((m0[(0, 0)] - body.mass()).abs() < 1e-12 && m0[(0, 3)] == 0.0);
    assert!((m0.fixed_view::<3, 3>(3, 3) - body.inertia_w(&pose.orientation)).norm() < 1e-12);
}

/// The undamped mechanical–hydraulic block of a linear model at rest: pose,
/// twist and pressures, without the friction's and the valve's damping
/// blocks; `δẍ = (A_vx + A_vp A_pv) δx`.
fn undamped_frequencies_hz(a: &DMatrix<f64>) -> Vec<f64> {
    let a_vx = a.view((6, 0), (6, 6));
    let a_vp = a.view((6, 12), (6, 12));
    let a_pv = a.view((12, 6), (12, 6));
    let k = -(a_vx + a_vp * a_pv);
    let mut w: Vec<f64> = k
        .complex_eigenvalues()
        .iter()
        .map(|l| {
            assert!(l.im.abs() < 1e-6 * l.re.abs(), "ω² must be real: {l}");
            l.re.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
        })
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

#[test]
fn natural_frequencies_match_the_linearisation() {
    for plant in [Plant::davliakos2008(), Plant::bose(0.2).unwrap()] {
        for pose in [*plant.geometry().neutral(), off_neutral(plant.geometry())] {
            let modes = plant.natural_frequencies(&pose).unwrap();
            let (s, hold) = plant.equilibrium(&pose).unwrap();
            let lin = linearize(&plant, &s, &Input::new(hold), &[]).unwrap();
            let want = undamped_frequencies_hz(&lin.a);
            let worst = modes.frequencies.iter().zip(&want).map(|(f, w)| (f - w).abs() / w).fold(0.0, f64::max);
            eprintln!("{:?} Hz {:?}; linearisation {want:?}, worst {worst:e}", modes.frequencies, modes.dominant);
            for (k, (f, w)) in modes.frequencies.iter().zip(&want).enumerate() {
                assert!((f - w).abs() < 0.01 * w, "mode {k} ({}): {f} Hz vs linearisation {w} Hz", modes.dominant[k]);
            }
            // the generalised eigenproblem itself: K φ = ω² M φ
            for k in 0..6 {
                let w = 2.0 * std::f64::consts::PI * modes.frequencies[k];
                let phi = modes.shapes[k];
                let r = modes.stiffness * phi - w * w * (modes.mass * phi);
                assert!(r.norm() < 1e-8 * (modes.stiffness * phi).norm(), "mode {k} residual {r}");
            }
        }
    }
}

#[test]
fn heave_of_near_vertical_legs_is_the_single_leg_frequency() {
    // six legs within 0.5° of vertical, a layout of three-fold symmetry with
    // mirror planes: heave is a mode by symmetry, each leg carrying a sixth
    // of the mass, so ω = √(β (A1²/V1 + A2²/V2) / (m/6)) up to cos² 0.5°
    let plant = Plant::davliakos2008();
    let g0 = plant.geometry();
    let (rb, rp, h) = (0.5, 0.5, g0.neutral().position.z);
    let angle = |k: usize, sign: f64| (k as f64) * 2.0 * std::f64::consts::PI / 3.0 + sign * 0.3;
    let tilt = 0.5_f64.to_radians() * h;
    let base: [Vec3; 6] = std::array::from_fn(|i| {
        let a = angle(i / 2, if i % 2 == 0 { -1.0 } else { 1.0 });
        Vec3::new(rb * a.cos(), rb * a.sin(), 0.0)
    });
    // platform joints turned by a small angle so the legs lean a little and the layout is not singular
    let platform: [Vec3; 6] = std::array::from_fn(|i| {
        let a = angle(i / 2, if i % 2 == 0 { -1.0 } else { 1.0 }) + if i % 2 == 0 { 1.0 } else { -1.0 } * tilt / rp;
        Vec3::new(rp * a.cos(), rp * a.sin(), 0.0)
    });
    let geometry = g0.with_joints(base, platform).unwrap();
    let mut p = plant.params().clone();
    p.geometry = geometry;
    let plant = Plant::new(p).unwrap();
    let pose = *plant.geometry().neutral();
    let modes = plant.natural_frequencies(&pose).unwrap();
    let heave = modes.dominant.iter().position(|d| *d == "heave").unwrap();
    let c = plant.cylinder();
    let l = (pose.position + platform[0] - base[0]).norm();
    let (v1, v2) = c.volumes(l - plant.geometry().min_length());
    let single = (c.bulk_modulus * (c.cap_area.powi(2) / v1 + c.rod_area.powi(2) / v2) / (plant.body().mass() / 6.0))
        .sqrt()
        / (2.0 * std::f64::consts::PI);
    let f = modes.frequencies[heave];
    eprintln!("heave {f} Hz, single leg {single} Hz, {:e}", (f - single) / single);
    assert!((f - single).abs() < 1e-3 * single, "heave {f} Hz vs single leg {single} Hz");
    assert!(modes.dominant_share[heave] > 0.999, "{}", modes.dominant_share[heave]);
}

#[test]
fn natural_frequencies_refuse_the_ideal_actuator_and_unreachable_poses() {
    let plant = Plant::davliakos2008();
    assert_eq!(plant.ideal().natural_frequencies(plant.geometry().neutral()).unwrap_err().field, "actuation");
    let far = Pose::new(Vec3::new(0.0, 0.0, 5.0), so3_exp(&Vec3::zeros()));
    assert_eq!(plant.natural_frequencies(&far).unwrap_err().field, "pose");
}
