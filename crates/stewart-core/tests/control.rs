//! The saturation QP against clipping and its optimality conditions, on
//! random cases built from the platform's own metric.

use stewart_core::control::{ForceAllocator, allocation_cost, clip_forces};
use stewart_core::control::{SplitMix64, allocation_metric};
use stewart_core::kinematics::Pose;
use stewart_core::math::{Vec3, Vec6, so3_exp};
use stewart_core::plant::Plant;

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
