//! The plant's derivative (docs/model.md §5–7).

use super::parameters::{Actuation, Plant};
use super::state::{Energy, Input, State, StateRate};
use crate::dynamics::{platform_acceleration, platform_acceleration_with_legs};
use crate::hydraulics::{BridgeFlows, FrictionModel, SpoolDynamics, VAPOUR_PRESSURE};
use crate::kinematics::inverse_kinematics;
use crate::math::Vec6;
use nalgebra::Quaternion;

/// The state's rate under `input` (docs/model.md §5–7).
pub fn derivative(plant: &Plant, state: &State, input: &Input) -> StateRate {
    let p = &plant.params;
    let cyl = &p.cylinder;

    // kinematics of the pose, then leg speeds
    let legs = inverse_kinematics(&p.geometry, &state.pose);
    let leg_speeds = legs.rates(&state.twist);

    // the valve signal: saturation, then the spool's lag
    let spool = p.valve.spool();
    let mut applied = Vec6::zeros();
    let mut spool_rate = Vec6::zeros();
    let mut spool_acceleration = Vec6::zeros();
    for i in 0..6 {
        let cmd = p.valve.applied(input.commands[i]);
        if spool == SpoolDynamics::None {
            applied[i] = cmd;
        } else {
            applied[i] = state.spool[i];
            (spool_rate[i], spool_acceleration[i]) = spool.rates(cmd, state.spool[i], state.spool_rate[i]);
        }
    }

    // valve flows and chamber pressure rates, then piston forces
    let ps = if p.supply.accumulator.is_some() { state.supply_pressure } else { p.supply.pressure };
    let pt = p.supply.tank_pressure;
    let mut pressure_rates = [[0.0; 2]; 6];
    let mut valve_flows = [[0.0; 2]; 6];
    let mut piston_forces = Vec6::zeros();
    let mut power = Energy::default();
    let mut supply_flow = 0.0;
    for i in 0..6 {
        let s = legs.lengths[i] - p.geometry.min_length();
        let s_dot = leg_speeds[i];
        match p.actuation {
            Actuation::Hydraulic => {
                let p1 = state.pressures[i][0].max(VAPOUR_PRESSURE);
                let p2 = state.pressures[i][1].max(VAPOUR_PRESSURE);
                let f: BridgeFlows = p.valve.flows(applied[i], p1, p2, &p.supply, ps);
                // [D&P] eq. 9 (Cylinder::pressure_rates) written out to share the
                // net compressing flows n_k with the energy terms
                let (v1, v2) = cyl.volumes(s);
                let leak = cyl.internal_leakage * (p1 - p2);
                let mut n1 = f.cap_in - cyl.cap_area * s_dot - leak;
                let mut n2 = -f.rod_out + cyl.rod_area * s_dot + leak;
                // the vapour floor: a chamber at it cannot lose more pressure
                if state.pressures[i][0] <= VAPOUR_PRESSURE && n1 < 0.0 {
                    n1 = 0.0;
                }
                if state.pressures[i][1] <= VAPOUR_PRESSURE && n2 < 0.0 {
                    n2 = 0.0;
                }
                let inv = cyl.bulk_modulus / (v1 * v2);
                pressure_rates[i] = [inv * v2 * n1, inv * v1 * n2];
                valve_flows[i] = [f.cap_in, f.rod_out];
                piston_forces[i] = cyl.piston_force(p1, p2);
                supply_flow += f.supply;
                power.hydraulic_in += ps * f.supply - pt * f.tank;
                power.orifice_loss += f.loss;
                power.leakage_loss += leak * (p1 - p2);
                // p V ṗ / β = p n: the work of compressing the oil
                power.compression_work += p1 * n1 + p2 * n2;
            }
            Actuation::Ideal => {
                let at_rest = input.at_rest_forces[i];
                let at_rest = if at_rest.is_finite() { at_rest } else { plant.ideal.stall_extend };
                piston_forces[i] = plant.ideal.force(applied[i], s_dot, at_rest);
                // incompressible: the flows follow the piston
                let (q1, q2) = (cyl.cap_area * s_dot, cyl.rod_area * s_dot);
                valve_flows[i] = [q1, q2];
                let q_s = if s_dot >= 0.0 { q1 } else { -q2 };
                supply_flow += q_s;
                power.hydraulic_in += piston_forces[i] * s_dot;
            }
        }
        power.piston_work += piston_forces[i] * s_dot;
    }

    // friction and end stops give the net leg forces (the slide forces between
    // cylinder and piston: the axial forces on the platform if the legs are massless)
    let mut friction_forces = Vec6::zeros();
    let mut bristle_rates = Vec6::zeros();
    let mut leg_forces = Vec6::zeros();
    for i in 0..6 {
        let v = leg_speeds[i];
        friction_forces[i] = match p.friction.model {
            FrictionModel::Stribeck => p.friction.force(v),
            FrictionModel::LuGre { .. } => {
                let (f, z_dot) = p.friction.lugre(v, state.bristles[i]);
                bristle_rates[i] = z_dot;
                f
            }
        };
        let s = legs.lengths[i] - p.geometry.min_length();
        let stop = cyl.end_stop_force(s, v);
        leg_forces[i] = piston_forces[i] - friction_forces[i] + stop;
        power.friction_loss += friction_forces[i] * v;
        power.end_stop_work += stop * v;
    }

    // platform acceleration: massless legs pass their axial forces on;
    // massive legs drive the platform through their full joint reactions
    let (linear_acceleration, angular_acceleration) = if p.legs.is_massless() {
        let wrench = legs.wrench(&leg_forces);
        platform_acceleration(&p.body, &state.pose, &state.twist, &wrench)
    } else {
        let acc = platform_acceleration_with_legs(&p.body, &p.legs, &legs, &state.pose, &state.twist, &leg_forces);
        leg_forces = acc.axial_forces;
        (acc.linear, acc.angular)
    };
    let w = state.twist.angular;
    let quaternion_rate = Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z) * state.pose.orientation.quaternion();

    let supply_pressure_rate = match p.supply.accumulator {
        Some(a) => (p.supply.pump_flow(state.supply_pressure) - supply_flow) / a.capacitance,
        None => 0.0,
    };

    StateRate {
        velocity: state.twist.linear,
        quaternion_rate,
        linear_acceleration,
        angular_acceleration,
        pressure_rates,
        spool_rate,
        spool_acceleration,
        supply_pressure_rate,
        bristle_rates,
        power,
        leg_lengths: legs.lengths,
        leg_speeds,
        applied_commands: applied,
        piston_forces,
        friction_forces,
        leg_forces,
        valve_flows,
        supply_flow,
        hydraulic_power: (ps - pt) * supply_flow,
    }
}
