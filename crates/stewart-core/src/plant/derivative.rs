//! The plant's derivative (docs/model.md §5–7), in stages: kinematics of the
//! pose → leg speeds → valve signals → valve flows and chamber pressure
//! rates → leg forces (piston, friction, end stops) → platform
//! acceleration; then the energy balance's rates. Nothing here allocates.

use super::parameters::{Actuation, Plant, PlantParameters};
use super::state::{Energy, Input, State, StateRate};
use crate::dynamics::{platform_acceleration, platform_acceleration_with_legs};
use crate::hydraulics::{FrictionModel, SpoolDynamics, VAPOUR_PRESSURE, Valve};
use crate::kinematics::{Legs, inverse_kinematics};
use crate::math::{Vec3, Vec6};
use nalgebra::Quaternion;

/// The state's rate under `input` (docs/model.md §5–7).
pub fn derivative(plant: &Plant, state: &State, input: &Input) -> StateRate {
    let p = &plant.params;
    // kinematics of the pose, then leg speeds and piston positions
    let legs = inverse_kinematics(&p.geometry, &state.pose);
    let leg_speeds = legs.rates(&state.twist);
    let pistons = legs.lengths.map(|l| l - p.geometry.min_length());

    let valve = valve_signals(&p.valve, state, input);
    let ps = if p.supply.accumulator.is_some() { state.supply_pressure } else { p.supply.pressure };
    // filled in place: the stage's arrays are not moved
    let mut actuators = Actuators::zero();
    match p.actuation {
        Actuation::Hydraulic => hydraulic_legs(&mut actuators, p, state, &valve.applied, &pistons, &leg_speeds, ps),
        Actuation::Ideal => ideal_legs(&mut actuators, plant, input, &valve.applied, &leg_speeds),
    }
    let forces = leg_forces(p, state, &actuators.piston_forces, &pistons, &leg_speeds);
    let (linear_acceleration, angular_acceleration, leg_forces) = platform_motion(p, &legs, state, &forces.slide);

    let supply_pressure_rate = match p.supply.accumulator {
        Some(a) => (p.supply.pump_flow(state.supply_pressure) - actuators.supply_flow) / a.capacitance,
        None => 0.0,
    };
    StateRate {
        velocity: state.twist.linear,
        quaternion_rate: quaternion_rate(state),
        linear_acceleration,
        angular_acceleration,
        pressure_rates: actuators.pressure_rates,
        spool_rate: valve.spool_rate,
        spool_acceleration: valve.spool_acceleration,
        supply_pressure_rate,
        bristle_rates: forces.bristle_rates,
        power: energy_rates(p, &actuators, &forces, &leg_speeds, ps),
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
    }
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
    /// what the energy balance needs of each hydraulic leg (zero for the ideal actuator)
    hydraulics: [LegHydraulics; 6],
}

impl Actuators {
    fn zero() -> Self {
        Self {
            piston_forces: Vec6::zeros(),
            pressure_rates: [[0.0; 2]; 6],
            valve_flows: [[0.0; 2]; 6],
            supply_flow: 0.0,
            hydraulics: [LegHydraulics::default(); 6],
        }
    }
}

/// One hydraulic leg's flows for the energy balance.
#[derive(Clone, Copy, Default)]
struct LegHydraulics {
    /// chamber pressures above the vapour floor `[p1, p2]` [Pa]
    pressures: [f64; 2],
    /// flows from the supply and to the tank [m³/s]
    supply: f64,
    tank: f64,
    /// power lost in the four orifices [W]
    orifice_loss: f64,
    /// internal leakage [m³/s] and the net compressing flows [m³/s]
    /// ([`ChamberRates`](crate::hydraulics::ChamberRates))
    leakage: f64,
    compressing_flows: [f64; 2],
}

/// Valve flows and chamber pressure rates ([D&P] eq. 9–12), then the piston
/// forces, of compressible chambers fed by the valve's bridge.
#[inline]
fn hydraulic_legs(
    out: &mut Actuators,
    p: &PlantParameters,
    state: &State,
    applied: &Vec6,
    pistons: &Vec6,
    speeds: &Vec6,
    ps: f64,
) {
    let cyl = &p.cylinder;
    for i in 0..6 {
        let [c1, c2] = state.pressures[i];
        let (p1, p2) = (c1.max(VAPOUR_PRESSURE), c2.max(VAPOUR_PRESSURE));
        let bridge = p.valve.flows(applied[i], p1, p2, &p.supply, ps);
        let chambers = cyl.pressure_rates(c1, c2, pistons[i], speeds[i], bridge.cap_in, bridge.rod_out);
        out.piston_forces[i] = cyl.piston_force(p1, p2);
        out.pressure_rates[i] = chambers.pressure_rates;
        out.valve_flows[i] = [bridge.cap_in, bridge.rod_out];
        out.supply_flow += bridge.supply;
        out.hydraulics[i] = LegHydraulics {
            pressures: [p1, p2],
            supply: bridge.supply,
            tank: bridge.tank,
            orifice_loss: bridge.loss,
            leakage: chambers.leakage,
            compressing_flows: chambers.compressing_flows,
        };
    }
}

/// The ideal actuator's piston forces (docs/model.md §6.4); incompressible,
/// so the flows follow the piston.
#[inline]
fn ideal_legs(out: &mut Actuators, plant: &Plant, input: &Input, applied: &Vec6, speeds: &Vec6) {
    let cyl = &plant.params.cylinder;
    for i in 0..6 {
        let s_dot = speeds[i];
        let at_rest = input.at_rest_forces[i];
        let at_rest = if at_rest.is_finite() { at_rest } else { plant.ideal.stall_extend };
        out.piston_forces[i] = plant.ideal.force(applied[i], s_dot, at_rest);
        let (q1, q2) = (cyl.cap_area * s_dot, cyl.rod_area * s_dot);
        out.valve_flows[i] = [q1, q2];
        out.supply_flow += if s_dot >= 0.0 { q1 } else { -q2 };
    }
}

/// The axial forces inside each leg.
struct LegForces {
    /// friction force, signed like the leg speed [N]
    friction: Vec6,
    /// LuGre bristle deflection rates [m/s] (zero for the Stribeck curve)
    bristle_rates: Vec6,
    /// end-stop force [N]
    end_stops: Vec6,
    /// piston force − friction + end stop: the force between cylinder and
    /// piston body [N]
    slide: Vec6,
}

/// Leg forces: the piston force less friction ([D&P] eq. 6–8) plus the end
/// stops.
#[inline]
fn leg_forces(p: &PlantParameters, state: &State, piston_forces: &Vec6, pistons: &Vec6, speeds: &Vec6) -> LegForces {
    let mut out = LegForces {
        friction: Vec6::zeros(),
        bristle_rates: Vec6::zeros(),
        end_stops: Vec6::zeros(),
        slide: Vec6::zeros(),
    };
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
        out.end_stops[i] = p.cylinder.end_stop_force(pistons[i], v);
        out.slide[i] = piston_forces[i] - out.friction[i] + out.end_stops[i];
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

/// Rates of the energy integrals ([`Energy`]).
#[inline]
fn energy_rates(p: &PlantParameters, actuators: &Actuators, forces: &LegForces, speeds: &Vec6, ps: f64) -> Energy {
    let pt = p.supply.tank_pressure;
    let mut power = Energy::default();
    for i in 0..6 {
        let v = speeds[i];
        match p.actuation {
            Actuation::Hydraulic => {
                let leg = &actuators.hydraulics[i];
                let [p1, p2] = leg.pressures;
                power.hydraulic_in += ps * leg.supply - pt * leg.tank;
                power.orifice_loss += leg.orifice_loss;
                power.leakage_loss += leg.leakage * (p1 - p2);
                // p V ṗ / β = p n: the work of compressing the oil
                power.compression_work += p1 * leg.compressing_flows[0] + p2 * leg.compressing_flows[1];
            }
            Actuation::Ideal => power.hydraulic_in += actuators.piston_forces[i] * v,
        }
        power.piston_work += actuators.piston_forces[i] * v;
        power.friction_loss += forces.friction[i] * v;
        power.end_stop_work += forces.end_stops[i] * v;
    }
    power
}
