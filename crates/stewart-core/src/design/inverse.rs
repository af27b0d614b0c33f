//! The inverse analysis of a desired motion, sample by sample (module docs
//! of [`crate::design`], steps 1–4).

use super::DesignError;
use super::bridge::solve_bridge;
use crate::cancel::Cancel;
use crate::dynamics::{LegInertia, inverse_dynamics};
use crate::error::{ParameterError, finite, positive};
use crate::kinematics::joint_angles;
use crate::math::Vec6;
use crate::plant::Plant;
use crate::trajectory::{BasicMotion, Trajectory};
use serde::Serialize;

/// Everything the inverse analysis computes at one sample. Arrays are per
/// leg (0..5); forces are those of the leg on the platform unless named
/// otherwise; pressures absolute.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InverseSample {
    /// time [s]
    pub time: f64,
    /// desired centre-of-mass position in W [m]
    pub position: [f64; 3],
    /// desired orientation, quaternion (w, x, y, z)
    pub orientation_wxyz: [f64; 4],
    /// leg lengths between the joint centres [m]
    pub lengths: [f64; 6],
    /// piston positions `l − l_min` [m] (0 fully retracted, stroke fully extended)
    pub piston_positions: [f64; 6],
    /// base joint angles against the neutral leg axis [rad]
    pub base_joint_angles: [f64; 6],
    /// platform joint angles against the neutral leg axis (moving with R) [rad]
    pub platform_joint_angles: [f64; 6],
    /// leg speeds `l̇` [m/s]
    pub leg_speeds: [f64; 6],
    /// leg accelerations `l̈` [m/s²]
    pub leg_accelerations: [f64; 6],
    /// axial force of each leg on the platform [N]
    pub leg_forces: [f64; 6],
    /// friction force, signed like the speed [N]
    pub friction_forces: [f64; 6],
    /// piston force `A1 p1 − A2 p2` the oil must deliver [N]
    pub piston_forces: [f64; 6],
    /// magnitude of the transverse force through the platform joint [N]
    pub transverse_forces: [f64; 6],
    /// magnitude of the full platform joint force [N]
    pub platform_joint_forces: [f64; 6],
    /// magnitude of the full base joint force [N]
    pub base_joint_forces: [f64; 6],
    /// cap-side chamber pressures [Pa absolute]
    pub cap_pressures: [f64; 6],
    /// rod-side chamber pressures [Pa absolute]
    pub rod_pressures: [f64; 6],
    /// valve commands [V or A]
    pub commands: [f64; 6],
    /// whether each leg's force is reachable by its valve
    pub reachable: [bool; 6],
    /// net flow into each cap chamber [m³/s]
    pub cap_flows: [f64; 6],
    /// net flow out of each rod chamber [m³/s]
    pub rod_flows: [f64; 6],
    /// flow each valve draws from the supply (leakage included) [m³/s]
    pub valve_supply_flows: [f64; 6],
    /// flow each valve returns to tank [m³/s]
    pub valve_tank_flows: [f64; 6],
    /// total flow the power pack delivers, `Σ (Q_1 + Q_2)` [m³/s]
    pub supply_flow: f64,
    /// total flow the motion displaces from the supply side, without valve
    /// leakage, `Σ max(A1 l̇, −A2 l̇)` ([Bose]'s pump flow, eq. 9d–9e) [m³/s]
    pub displaced_flow: f64,
    /// power pack pressure [Pa absolute]
    pub supply_pressure: f64,
    /// hydraulic power `(ps − pT) Q_s` [W]
    pub hydraulic_power: f64,
}

/// The inverse analysis of one motion, sample by sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InverseAnalysis {
    /// name of the motion, e.g. `heave+`
    pub name: String,
    pub samples: Vec<InverseSample>,
    /// false when the valve step was skipped: pressures, commands and
    /// valve flows are then zero
    pub valve_solved: bool,
}

/// How an inverse analysis is run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InverseOptions {
    /// solve the valve and chamber equations (step 4); off, only the
    /// mechanics and the displaced flow are computed
    pub solve_valve: bool,
}

impl Default for InverseOptions {
    fn default() -> Self {
        Self { solve_valve: true }
    }
}

/// Uniform sample times over `[start, end]` with step `dt` (the end
/// included).
pub fn uniform_times(start: f64, end: f64, dt: f64) -> Result<Vec<f64>, ParameterError> {
    finite("start", start)?;
    finite("end", end)?;
    positive("dt", dt)?;
    if end < start {
        return Err(ParameterError::new("end", end, format!("must not precede start = {start}")));
    }
    let n = ((end - start) / dt).ceil() as usize;
    if n > 10_000_000 {
        return Err(ParameterError::new("dt", dt, "gives more than 1e7 samples"));
    }
    let mut t: Vec<f64> = (0..n).map(|k| start + k as f64 * dt).collect();
    t.push(end);
    Ok(t)
}

/// Sample times of a basic motion: uniform with step `dt`, plus the instants
/// where the trapezoid changes phase and their left limits, so that the
/// peaks of speed and acceleration are sampled exactly.
pub fn basic_motion_times(motion: &BasicMotion, dt: f64) -> Result<Vec<f64>, ParameterError> {
    let p = motion.profile;
    let duration = p.duration();
    let mut t = uniform_times(motion.start, motion.start + duration, dt)?;
    let peak = p.max_speed.min((p.distance.abs() * p.acceleration).sqrt());
    let ramp = peak / p.acceleration;
    for b in [ramp, duration - ramp] {
        let tb = motion.start + b;
        t.push(tb);
        t.push(tb - 1e-9 * tb.abs().max(1.0));
    }
    t.retain(|x| *x >= motion.start && *x <= motion.start + duration);
    t.sort_by(f64::total_cmp);
    t.dedup();
    Ok(t)
}

fn arr(v: &Vec6) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

/// Inverse analysis of `trajectory` at the given times (module docs);
/// `cancel` is checked at every sample.
pub fn inverse_analysis(
    plant: &Plant,
    legs: &LegInertia,
    name: &str,
    trajectory: &Trajectory,
    times: &[f64],
    options: &InverseOptions,
    cancel: &Cancel,
) -> Result<InverseAnalysis, DesignError> {
    legs.validate()?;
    let p = plant.params();
    let g = &p.geometry;
    let cyl = &p.cylinder;
    let (ps, pt) = (p.supply.pressure, p.supply.tank_pressure);
    let mut samples = Vec::with_capacity(times.len());
    for (k, &t) in times.iter().enumerate() {
        finite(&format!("times[{k}]"), t)?;
        cancel.check()?;
        let m = trajectory.sample(t);
        let dynamics = inverse_dynamics(g, &p.body, |v| p.friction.force(v), legs, &m)
            .ok_or_else(|| DesignError::Singular { motion: name.to_string(), time: t })?;
        let ja = joint_angles(g, &m.pose);
        let mut s = InverseSample {
            time: t,
            position: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
            orientation_wxyz: m.pose.quaternion_wxyz(),
            lengths: arr(&dynamics.lengths),
            piston_positions: arr(&dynamics.lengths.add_scalar(-g.min_length())),
            base_joint_angles: ja.base,
            platform_joint_angles: ja.platform,
            leg_speeds: arr(&dynamics.speeds),
            leg_accelerations: arr(&dynamics.accelerations),
            leg_forces: arr(&dynamics.axial_forces),
            friction_forces: arr(&dynamics.friction_forces),
            piston_forces: arr(&dynamics.piston_forces),
            transverse_forces: [0.0; 6],
            platform_joint_forces: [0.0; 6],
            base_joint_forces: [0.0; 6],
            cap_pressures: [0.0; 6],
            rod_pressures: [0.0; 6],
            commands: [0.0; 6],
            reachable: [false; 6],
            cap_flows: [0.0; 6],
            rod_flows: [0.0; 6],
            valve_supply_flows: [0.0; 6],
            valve_tank_flows: [0.0; 6],
            supply_flow: 0.0,
            displaced_flow: 0.0,
            supply_pressure: ps,
            hydraulic_power: 0.0,
        };
        for i in 0..6 {
            s.transverse_forces[i] = dynamics.transverse_forces_w[i].norm();
            s.platform_joint_forces[i] = dynamics.platform_joint_forces_w[i].norm();
            s.base_joint_forces[i] = dynamics.base_joint_forces_w[i].norm();
            let v = dynamics.speeds[i];
            s.displaced_flow += (cyl.cap_area * v).max(-cyl.rod_area * v);
            if options.solve_valve {
                let b = solve_bridge(&p.valve, cyl, &p.supply, dynamics.piston_forces[i], v);
                s.cap_pressures[i] = b.cap_pressure;
                s.rod_pressures[i] = b.rod_pressure;
                s.commands[i] = b.command;
                s.reachable[i] = b.reachable;
                s.cap_flows[i] = b.cap_flow;
                s.rod_flows[i] = b.rod_flow;
                s.valve_supply_flows[i] = b.supply_flow;
                s.valve_tank_flows[i] = b.tank_flow;
                s.supply_flow += b.supply_flow;
            } else {
                // the incompressible chamber flows are known without the valve
                s.cap_flows[i] = cyl.cap_area * v;
                s.rod_flows[i] = cyl.rod_area * v;
            }
        }
        s.hydraulic_power = (ps - pt) * s.supply_flow;
        samples.push(s);
    }
    Ok(InverseAnalysis { name: name.to_string(), samples, valve_solved: options.solve_valve })
}
