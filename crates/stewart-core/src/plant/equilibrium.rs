//! Rest: the leg forces that hold the platform still and the hydraulic
//! equilibrium of each leg (docs/model.md §6.6).

use super::parameters::{Actuation, Plant};
use super::state::State;
use crate::dynamics::{GRAVITY, inverse_dynamics};
use crate::hydraulics::{Cylinder, Supply, Valve};
use crate::kinematics::{Pose, Twist, inverse_kinematics};
use crate::math::{Lu6, Vec3, Vec6};
use crate::trajectory::DesiredMotion;
use thiserror::Error;

/// The plant cannot rest at a pose.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EquilibriumError {
    /// The leg Jacobian is singular at the pose: no leg forces hold the platform.
    #[error("the pose is singular: no leg forces hold the platform (position {:?} m)", pose.position.as_slice())]
    Singular { pose: Pose },
    /// A leg's static force needs a valve command beyond the rated range
    /// (`leg` is the index 0..5).
    #[error("L{} static force {force:.1} N cannot be held at a valve command within the rated range", leg + 1)]
    Unreachable { leg: usize, force: f64 },
}

impl Plant {
    /// Piston forces that hold the platform still at `pose` (friction at
    /// rest carries nothing): on massless legs `F = J⁻ᵀ [0, 0, m g, 0, 0, 0]`;
    /// on massive legs the inverse dynamics at rest
    /// ([`inverse_dynamics`]), which adds the legs' weight.
    /// `None` at a singular pose.
    pub fn static_leg_forces(&self, pose: &Pose) -> Option<Vec6> {
        let p = &self.params;
        if p.legs.is_massless() {
            let legs = inverse_kinematics(&p.geometry, pose);
            let lu = Lu6::new(&legs.jacobian())?;
            Some(lu.solve_transpose(&Vec6::new(0.0, 0.0, p.body.mass() * GRAVITY, 0.0, 0.0, 0.0)))
        } else {
            let still = DesiredMotion {
                pose: *pose,
                twist: Twist::zero(),
                linear_acceleration: Vec3::zeros(),
                angular_acceleration: Vec3::zeros(),
            };
            inverse_dynamics(&p.geometry, &p.body, |v| p.friction.force(v), &p.legs, &still).map(|d| d.piston_forces)
        }
    }

    /// The hydraulic equilibrium at rest at `pose` (docs/model.md §6.6): per leg,
    /// the chamber pressures and the holding command at which both chambers
    /// are steady (`Q1 = Q2 = G_in (p1 − p2)`) and `A1 p1 − A2 p2` equals the
    /// static leg force. Returns the state (its spool, if any, already at the
    /// holding command) and the holding commands.
    pub fn equilibrium(&self, pose: &Pose) -> Result<(State, Vec6), EquilibriumError> {
        let forces = self.static_leg_forces(pose).ok_or(EquilibriumError::Singular { pose: *pose })?;
        let mut pressures = [[0.0; 2]; 6];
        let mut commands = Vec6::zeros();
        for i in 0..6 {
            let (p, c) = match self.params.actuation {
                Actuation::Hydraulic => {
                    self.leg_equilibrium(forces[i]).ok_or(EquilibriumError::Unreachable { leg: i, force: forces[i] })?
                }
                Actuation::Ideal => {
                    let p2 = 0.5 * (self.params.supply.pressure + self.params.supply.tank_pressure);
                    let c = self.params.cylinder;
                    ([(forces[i] + c.rod_area * p2) / c.cap_area, p2], -self.ideal.k01 / self.ideal.k1)
                }
            };
            pressures[i] = p;
            commands[i] = c;
        }
        let mut state = self.state(*pose, Twist::zero(), pressures);
        state.spool = commands;
        Ok((state, commands))
    }

    /// The holding commands of the equilibrium at the state's pose.
    pub fn holding_commands(&self, state: &State) -> Result<Vec6, EquilibriumError> {
        self.equilibrium(&state.pose).map(|(_, c)| c)
    }

    /// One leg's steady pressures and command for a static force ([`leg_equilibrium`]).
    fn leg_equilibrium(&self, force: f64) -> Option<([f64; 2], f64)> {
        leg_equilibrium(&self.params.cylinder, &self.params.valve, &self.params.supply, force)
    }
}

/// One leg's steady pressures and command for a static force at the
/// supply's nominal pressure (docs/model.md §6.6): Newton on
/// `(p1, p2, command)` with a finite-difference Jacobian, scaled to bar,
/// L/min and kN.
pub fn leg_equilibrium(c: &Cylinder, v: &Valve, s: &Supply, force: f64) -> Option<([f64; 2], f64)> {
    let rated = v.rated_command();
    let residual = |x: &[f64; 3]| -> [f64; 3] {
        let (p1, p2, cmd) = (x[0] * 1e5, x[1] * 1e5, x[2] * rated);
        let f = v.flows(cmd, p1, p2, s, s.pressure);
        let leak = c.internal_leakage * (p1 - p2);
        [(f.cap_in - leak) * 6e4, (f.rod_out - leak) * 6e4, (c.piston_force(p1, p2) - force) * 1e-3]
    };
    let null = 0.5 * (s.pressure + s.tank_pressure);
    let mut x = [(force + c.rod_area * null) / c.cap_area * 1e-5, null * 1e-5, 0.0];
    // the proportional valve's dead band makes the residual flat near zero command
    if let Valve::Proportional(pv) = v {
        x[2] = if force >= c.piston_force(null, null) { 1.0 } else { -1.0 } * pv.dead_band / rated;
    }
    for _ in 0..100 {
        let r = residual(&x);
        if r.iter().all(|v| v.abs() < 1e-13) {
            break;
        }
        let mut jac = nalgebra::Matrix3::zeros();
        for k in 0..3 {
            let mut xp = x;
            let h = 1e-7 * x[k].abs().max(1e-3);
            xp[k] += h;
            let rp = residual(&xp);
            for r_i in 0..3 {
                jac[(r_i, k)] = (rp[r_i] - r[r_i]) / h;
            }
        }
        let dx = jac.lu().solve(&nalgebra::Vector3::new(-r[0], -r[1], -r[2]))?;
        for k in 0..3 {
            x[k] += dx[k];
        }
        x[0] = x[0].max(0.0);
        x[1] = x[1].max(0.0);
    }
    let r = residual(&x);
    let ok = r.iter().all(|v| v.abs() < 1e-9) && x[2].abs() <= 1.0 && x.iter().all(|v| v.is_finite());
    ok.then(|| ([x[0] * 1e5, x[1] * 1e5], x[2] * rated))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{Input, derivative};

    #[test]
    fn equilibrium_is_steady() {
        // docs/model.md §6.6: at the holding currents nothing moves
        let plant = Plant::davliakos2008();
        let (s, i) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let r = derivative(&plant, &s, &Input::new(i));
        assert!(r.linear_acceleration.norm() < 1e-9, "{}", r.linear_acceleration);
        assert!(r.angular_acceleration.norm() < 1e-9);
        for k in 0..6 {
            assert!(r.pressure_rates[k][0].abs() < 1e-3 && r.pressure_rates[k][1].abs() < 1e-3);
        }
        // ~560 N per leg against ~900 N of null force: a small negative holding current
        let f = plant.static_leg_forces(plant.geometry().neutral()).unwrap();
        assert!((f.sum() * plant.geometry().neutral_directions()[0].z - 300.0 * GRAVITY).abs() < 1e-6);
        assert!(i.iter().all(|c| *c < 0.0 && *c > -0.001), "{i}");
    }

    #[test]
    fn equilibrium_errors_name_the_pose_and_the_leg() {
        let plant = Plant::davliakos2008();
        // every platform joint level with its base joint: a flat, singular pose
        let flat = Pose::from_position(Vec3::zeros());
        assert!(matches!(plant.equilibrium(&flat), Err(EquilibriumError::Singular { .. })));
        // a body far beyond the cylinders' stall force
        let mut p = plant.params().clone();
        p.body = crate::dynamics::MassProperties::diagonal(1e5, [1e4, 1e4, 1e4]).unwrap();
        let e = Plant::new(p).unwrap().equilibrium(plant.geometry().neutral()).unwrap_err();
        assert!(matches!(e, EquilibriumError::Unreachable { leg: 0, .. }), "{e:?}");
        assert!(e.to_string().starts_with("L1 static force"), "{e}");
    }

    #[test]
    fn bose_equilibrium_with_dead_band() {
        let plant = Plant::bose(0.2).unwrap();
        let (s, e) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let r = derivative(&plant, &s, &Input::new(e));
        assert!(r.linear_acceleration.norm() < 1e-9);
    }
}
