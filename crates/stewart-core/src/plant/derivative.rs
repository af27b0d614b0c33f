//! The plant's derivative (docs/model.md §5–7), in stages: kinematics of the
//! pose → leg speeds → valve signals → valve flows and chamber pressure
//! rates → leg forces (piston, friction, end stops) → platform
//! acceleration; the energy balance's rates are summed along the way.
//! [`derivative`] returns them with the stages' intermediates (for records);
//! [`stage_rate`] the integrated rates alone (for the integrator's stages).
//! Nothing here allocates.

use super::parameters::{Actuation, Plant, PlantParameters};
use super::state::{Energy, Input, StageRate, State, StateRate};
use crate::dynamics::{platform_acceleration, platform_acceleration_with_legs};
use crate::hydraulics::{FrictionModel, SpoolDynamics, VAPOUR_PRESSURE, Valve};
use crate::kinematics::{Legs, inverse_kinematics};
use crate::math::{Vec3, Vec6};
use nalgebra::Quaternion;

/// The state's rate under `input` (docs/model.md §5–7), with the
/// intermediates of the stages.
pub fn derivative(plant: &Plant, state: &State, input: &Input) -> StateRate {
    let (rate, x) = evaluate(plant, state, input);
    StateRate {
        velocity: rate.velocity,
        quaternion_rate: rate.quaternion_rate,
        linear_acceleration: rate.linear_acceleration,
        angular_acceleration: rate.angular_acceleration,
        pressure_rates: rate.pressure_rates,
        spool_rate: rate.spool_rate,
        spool_acceleration: rate.spool_acceleration,
        supply_pressure_rate: rate.supply_pressure_rate,
        bristle_rates: rate.bristle_rates,
        power: rate.power,
        leg_lengths: x.leg_lengths,
        leg_speeds: x.leg_speeds,
        applied_commands: x.applied_commands,
        piston_forces: x.piston_forces,
        friction_forces: x.friction_forces,
        slide_forces: x.slide_forces,
        leg_forces: x.leg_forces,
        valve_flows: x.valve_flows,
        supply_flow: x.supply_flow,
        hydraulic_power: x.hydraulic_power,
    }
}

/// The rates of the integrated quantities alone: what a Runge–Kutta stage
/// needs. The same arithmetic as [`derivative`] (the two agree bit for bit,
/// [`StateRate::stage`]), without storing the intermediates.
#[inline]
pub fn stage_rate(plant: &Plant, state: &State, input: &Input) -> StageRate {
    evaluate(plant, state, input).0
}

/// What [`derivative`] returns beside the integrated rates.
struct Intermediates {
    leg_lengths: Vec6,
    leg_speeds: Vec6,
    applied_commands: Vec6,
    piston_forces: Vec6,
    friction_forces: Vec6,
    slide_forces: Vec6,
    leg_forces: Vec6,
    valve_flows: [[f64; 2]; 6],
    supply_flow: f64,
    hydraulic_power: f64,
}

/// The stages, shared by [`derivative`] and [`stage_rate`]; inlined into
/// each, so that the stage path need not store the intermediates nobody
/// reads.
#[inline(always)]
fn evaluate(plant: &Plant, state: &State, input: &Input) -> (StageRate, Intermediates) {
    let p = &plant.params;
    // kinematics of the pose, then leg speeds and piston positions
    let legs = inverse_kinematics(&p.geometry, &state.pose);
    let leg_speeds = legs.rates(&state.twist);
    let pistons = legs.lengths.map(|l| l - p.geometry.min_length());

    let valve = valve_signals(&p.valve, state, input);
    let ps = if p.supply.accumulator.is_some() { state.supply_pressure } else { p.supply.pressure };
    let mut power = Energy::default();
    // filled in place: the stage's arrays are not moved
    let mut actuators = Actuators::zero();
    match p.actuation {
        Actuation::Hydraulic => {
            hydraulic_legs(&mut actuators, &mut power, p, state, &valve.applied, &pistons, &leg_speeds, ps)
        }
        Actuation::Ideal => ideal_legs(&mut actuators, &mut power, plant, input, &valve.applied, &leg_speeds),
    }
    let forces = leg_forces(&mut power, p, state, &actuators.piston_forces, &pistons, &leg_speeds);
    let (linear_acceleration, angular_acceleration, leg_forces) = platform_motion(p, &legs, state, &forces.slide);

    let supply_pressure_rate = match p.supply.accumulator {
        Some(a) => (p.supply.pump_flow(state.supply_pressure) - actuators.supply_flow) / a.capacitance,
        None => 0.0,
    };
    let rate = StageRate {
        velocity: state.twist.linear,
        quaternion_rate: quaternion_rate(state),
        linear_acceleration,
        angular_acceleration,
        pressure_rates: actuators.pressure_rates,
        spool_rate: valve.spool_rate,
        spool_acceleration: valve.spool_acceleration,
        supply_pressure_rate,
        bristle_rates: forces.bristle_rates,
        power,
    };
    let intermediates = Intermediates {
        leg_lengths: legs.lengths,
        leg_speeds,
        applied_commands: valve.applied,
        piston_forces: actuators.piston_forces,
        friction_forces: forces.friction,
        slide_forces: forces.slide,
        leg_forces,
        valve_flows: actuators.valve_flows,
        supply_flow: actuators.supply_flow,
        hydraulic_power: (ps - p.supply.tank_pressure) * actuators.supply_flow,
    };
    (rate, intermediates)
}

/// The valve signal of each leg and the spool's rates.
struct ValveSignals {
    /// the signal the valve acts on: the saturated command, or the spool state [A or V]
    applied: Vec6,
    spool_rate: Vec6,
    spool_acceleration: Vec6,
}

/// Valve signals: saturation, then the spool's lag (docs/model.md §6.2–6.3).
#[inline]
fn valve_signals(valve: &Valve, state: &State, input: &Input) -> ValveSignals {
    let spool = valve.spool();
    let mut out = ValveSignals { applied: Vec6::zeros(), spool_rate: Vec6::zeros(), spool_acceleration: Vec6::zeros() };
    for i in 0..6 {
        let command = valve.applied(input.commands[i]);
        if spool == SpoolDynamics::None {
            out.applied[i] = command;
        } else {
            out.applied[i] = state.spool[i];
            (out.spool_rate[i], out.spool_acceleration[i]) = spool.rates(command, state.spool[i], state.spool_rate[i]);
        }
    }
    out
}

/// What the actuators of the six legs do at one instant.
struct Actuators {
    /// piston force `A1 p1 − A2 p2` [N]
    piston_forces: Vec6,
    /// `[ṗ1, ṗ2]` per leg [Pa/s] (zero for the ideal actuator)
    pressure_rates: [[f64; 2]; 6],
    /// `[net flow into cap chamber, net flow out of rod chamber]` per leg [m³/s]
    valve_flows: [[f64; 2]; 6],
    /// total flow drawn from the supply [m³/s]
    supply_flow: f64,
}

impl Actuators {
    fn zero() -> Self {
        Self {
            piston_forces: Vec6::zeros(),
            pressure_rates: [[0.0; 2]; 6],
            valve_flows: [[0.0; 2]; 6],
            supply_flow: 0.0,
        }
    }
}

/// Valve flows and chamber pressure rates ([D&P] eq. 9–12), then the piston
/// forces, of compressible chambers fed by the valve's bridge; and the
/// hydraulic terms of the energy balance ([`Energy`]).
#[inline]
#[allow(clippy::too_many_arguments)]
fn hydraulic_legs(
    out: &mut Actuators,
    power: &mut Energy,
    p: &PlantParameters,
    state: &State,
    applied: &Vec6,
    pistons: &Vec6,
    speeds: &Vec6,
    ps: f64,
) {
    let cyl = &p.cylinder;
    let pt = p.supply.tank_pressure;
    for i in 0..6 {
        let [c1, c2] = state.pressures[i];
        let (p1, p2) = (c1.max(VAPOUR_PRESSURE), c2.max(VAPOUR_PRESSURE));
        let bridge = p.valve.flows(applied[i], p1, p2, &p.supply, ps);
        let chambers = cyl.pressure_rates(c1, c2, pistons[i], speeds[i], bridge.cap_in, bridge.rod_out);
        out.piston_forces[i] = cyl.piston_force(p1, p2);
        out.pressure_rates[i] = chambers.pressure_rates;
        out.valve_flows[i] = [bridge.cap_in, bridge.rod_out];
        out.supply_flow += bridge.supply;
        power.hydraulic_in += ps * bridge.supply - pt * bridge.tank;
        power.orifice_loss += bridge.loss;
        power.leakage_loss += chambers.leakage * (p1 - p2);
        // p V ṗ / β = p n: the work of compressing the oil
        let [n1, n2] = chambers.compressing_flows;
        power.compression_work += p1 * n1 + p2 * n2;
    }
}

/// The ideal actuator's piston forces (docs/model.md §6.4); incompressible,
/// so the flows follow the piston, and the power in is the piston's.
#[inline]
fn ideal_legs(out: &mut Actuators, power: &mut Energy, plant: &Plant, input: &Input, applied: &Vec6, speeds: &Vec6) {
    let cyl = &plant.params.cylinder;
    for i in 0..6 {
        let s_dot = speeds[i];
        let at_rest = input.at_rest_forces[i];
        let at_rest = if at_rest.is_finite() { at_rest } else { plant.ideal.stall_extend };
        out.piston_forces[i] = plant.ideal.force(applied[i], s_dot, at_rest);
        let (q1, q2) = (cyl.cap_area * s_dot, cyl.rod_area * s_dot);
        out.valve_flows[i] = [q1, q2];
        out.supply_flow += if s_dot >= 0.0 { q1 } else { -q2 };
        power.hydraulic_in += out.piston_forces[i] * s_dot;
    }
}

/// The axial forces inside each leg.
struct LegForces {
    /// friction force, signed like the leg speed [N]
    friction: Vec6,
    /// LuGre bristle deflection rates [m/s] (zero for the Stribeck curve)
    bristle_rates: Vec6,
    /// piston force − friction + end stop: the force between cylinder and
    /// piston body [N]
    slide: Vec6,
}

/// Leg forces: the piston force less friction ([D&P] eq. 6–8) plus the end
/// stops; and their terms of the energy balance ([`Energy`]).
#[inline(always)]
fn leg_forces(
    power: &mut Energy,
    p: &PlantParameters,
    state: &State,
    piston_forces: &Vec6,
    pistons: &Vec6,
    speeds: &Vec6,
) -> LegForces {
    let mut out = LegForces { friction: Vec6::zeros(), bristle_rates: Vec6::zeros(), slide: Vec6::zeros() };
    for i in 0..6 {
        let v = speeds[i];
        out.friction[i] = match p.friction.model {
            FrictionModel::Stribeck => p.friction.force(v),
            FrictionModel::LuGre { .. } => {
                let (f, z_dot) = p.friction.lugre(v, state.bristles[i]);
                out.bristle_rates[i] = z_dot;
                f
            }
        };
        let end_stop = p.cylinder.end_stop_force(pistons[i], v);
        out.slide[i] = piston_forces[i] - out.friction[i] + end_stop;
        power.piston_work += piston_forces[i] * v;
        power.friction_loss += out.friction[i] * v;
        power.end_stop_work += end_stop * v;
    }
    out
}

/// Platform acceleration `(v̇, ω̇)` and the axial force of each leg on the
/// platform: massless legs pass their slide forces on; massive legs drive
/// the platform through their full joint reactions (docs/model.md §5).
#[inline]
fn platform_motion(p: &PlantParameters, legs: &Legs, state: &State, slide: &Vec6) -> (Vec3, Vec3, Vec6) {
    if p.legs.is_massless() {
        let (linear, angular) = platform_acceleration(&p.body, &state.pose, &state.twist, &legs.wrench(slide));
        (linear, angular, *slide)
    } else {
        let acc = platform_acceleration_with_legs(&p.body, &p.legs, legs, &state.pose, &state.twist, slide);
        (acc.linear, acc.angular, acc.axial_forces)
    }
}

/// `q̇ = ½ [0, ω] ⊗ q`.
#[inline]
fn quaternion_rate(state: &State) -> Quaternion<f64> {
    let w = state.twist.angular;
    Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z) * state.pose.orientation.quaternion()
}
