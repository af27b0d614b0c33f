//! The plant's parameters, their validation and the presets.

use super::state::{Energy, OptionalStates, State};
use crate::dynamics::{LegInertia, MassProperties};
use crate::error::ParameterError;
use crate::hydraulics::{
    Cylinder, Friction, FrictionModel, IdealActuator, ProportionalValve, RK4_REAL_STABILITY, ServoValve, SpoolDynamics,
    Supply, Valve, max_stable_dt,
};
use crate::kinematics::{Geometry, Pose, Preset, Twist};
use crate::math::Vec6;

/// How the legs produce force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Actuation {
    /// compressible chambers fed by the valve's four-orifice bridge (docs/model.md §6.1–6.2)
    Hydraulic,
    /// the controller's model: the incompressible two-orifice actuator of docs/model.md §6.4
    Ideal,
}

/// Every parameter of a plant, in SI units. Build a [`Plant`] from it to validate.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlantParameters {
    pub geometry: Geometry,
    pub body: MassProperties,
    /// the same cylinder on every leg; its stroke must equal the geometry's
    pub cylinder: Cylinder,
    pub valve: Valve,
    pub supply: Supply,
    pub friction: Friction,
    pub actuation: Actuation,
    /// mass properties of each leg (docs/model.md §5); [`LegInertia::massless`]
    /// keeps the massless model
    pub legs: LegInertia,
}

/// A validated plant. Serialised as its [`PlantParameters`] and validated
/// again by [`Plant::new`] when deserialised.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "PlantParameters", try_from = "PlantParameters")]
pub struct Plant {
    pub(super) params: PlantParameters,
    pub(super) ideal: IdealActuator,
    pub(super) optional: OptionalStates,
}

impl From<Plant> for PlantParameters {
    fn from(p: Plant) -> Self {
        p.params
    }
}

impl TryFrom<PlantParameters> for Plant {
    type Error = ParameterError;
    fn try_from(p: PlantParameters) -> Result<Self, ParameterError> {
        Plant::new(p)
    }
}

impl Plant {
    /// Validate and build. Checks every field (docs/model.md §10), that the
    /// cylinder's stroke matches the geometry's, and that the transition
    /// pressure keeps RK4 stable at some positive step.
    pub fn new(params: PlantParameters) -> Result<Self, ParameterError> {
        params.cylinder.validate()?;
        params.valve.validate()?;
        params.supply.validate()?;
        params.friction.validate()?;
        params.legs.validate()?;
        let g = &params.geometry;
        if (params.cylinder.stroke - g.stroke()).abs() > 1e-12 * g.stroke() {
            return Err(ParameterError::new(
                "stroke",
                params.cylinder.stroke,
                format!("cylinder stroke differs from the geometry's stroke {}", g.stroke()),
            ));
        }
        let (k1, k01) = match params.valve {
            Valve::Servo(v) => (v.k1, v.k01),
            // a proportional valve's ideal model: opening per volt and leakage, with no dead band
            Valve::Proportional(v) => (v.flow_coefficient, v.leakage_coefficient),
        };
        let ideal = IdealActuator::new(&params.cylinder, params.supply.pressure, params.supply.tank_pressure, k1, k01);
        let spool = params.valve.spool();
        let optional = OptionalStates {
            spool: spool != SpoolDynamics::None,
            spool_rate: matches!(spool, SpoolDynamics::SecondOrder { .. }),
            supply_pressure: params.supply.accumulator.is_some(),
            bristles: matches!(params.friction.model, FrictionModel::LuGre { .. }),
        };
        Ok(Self { params, ideal, optional })
    }

    /// A preset by name: `davliakos2008` (docs/model.md §6.6) or `bose`
    /// (docs/model.md §2.2, with design angle `theta_s` [rad]).
    pub fn preset(name: &str, theta_s: Option<f64>) -> Result<Self, ParameterError> {
        match Preset::from_name(name, theta_s)? {
            Preset::Davliakos2008 => Ok(Self::davliakos2008()),
            Preset::Bose { theta_s } => Self::bose(theta_s),
        }
    }

    /// [D&P] platform with the project's hydraulic assumptions of docs/model.md
    /// §6.6: ps = 70 bar, pT = 1 bar, bore 32 mm, rod 18 mm, l_min = 1.05 m,
    /// stroke 0.95 m, dead volume 1.5e-4 m³ per chamber, β = 1.2 GPa,
    /// G_in = 1e-13 m³/(s Pa), i_max = 40 mA, p_tr = 0.5 bar, no spool lag,
    /// [D&P] friction (docs/model.md §7), massless legs ([D&P] has no leg masses).
    pub fn davliakos2008() -> Self {
        Self::new(PlantParameters {
            geometry: Geometry::davliakos2008(),
            body: MassProperties::davliakos2008(),
            cylinder: Cylinder::davliakos2008(),
            valve: Valve::Servo(ServoValve::davliakos2008()),
            supply: Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None },
            friction: Friction::default(),
            actuation: Actuation::Hydraulic,
            legs: LegInertia::massless(),
        })
        .expect("the davliakos2008 preset is valid")
    }

    /// [Bose] platform (docs/model.md §2.2): bore 25 mm, rod 12 mm, stroke 0.4 m,
    /// dead volume 5e-5 m³, β = 1.2 GPa, ps = 50 bar, pT = 1 bar, the
    /// proportional valve of [`ProportionalValve::bose`]. Assumptions where
    /// [Bose] is silent: no internal leakage, the [D&P] friction values, and
    /// massive legs of the project's estimate [`LegInertia::bose`] (3.0 kg
    /// cylinder and 0.8 kg piston body per leg, lumped at 0.25 m from their
    /// joints), as in the design analysis; set `legs` to
    /// [`LegInertia::massless`] for the [D&P] leg model.
    pub fn bose(theta_s: f64) -> Result<Self, ParameterError> {
        Self::new(PlantParameters {
            geometry: Geometry::bose(theta_s)?,
            body: MassProperties::bose(),
            cylinder: Cylinder::bose(),
            valve: Valve::Proportional(ProportionalValve::bose()),
            supply: Supply { pressure: 50e5, tank_pressure: 1e5, accumulator: None },
            friction: Friction::default(),
            actuation: Actuation::Hydraulic,
            legs: LegInertia::bose(),
        })
    }

    pub fn params(&self) -> &PlantParameters {
        &self.params
    }
    pub fn geometry(&self) -> &Geometry {
        &self.params.geometry
    }
    pub fn body(&self) -> &MassProperties {
        &self.params.body
    }
    pub fn cylinder(&self) -> &Cylinder {
        &self.params.cylinder
    }
    pub fn valve(&self) -> &Valve {
        &self.params.valve
    }
    pub fn supply(&self) -> &Supply {
        &self.params.supply
    }
    pub fn friction(&self) -> &Friction {
        &self.params.friction
    }
    pub fn actuation(&self) -> Actuation {
        self.params.actuation
    }
    pub fn legs(&self) -> &LegInertia {
        &self.params.legs
    }
    /// the §6.4 model of these legs
    pub fn ideal_actuator(&self) -> &IdealActuator {
        &self.ideal
    }

    /// Every parameter by name, in SI units (scalars as one-element lists;
    /// `inertia` is the diagonal `[Ixx, Iyy, Izz]` in P, `inertia_matrix`
    /// the full 3×3 row by row). Valve entries follow the valve kind.
    pub fn parameters(&self) -> Vec<(&'static str, Vec<f64>)> {
        let p = &self.params;
        let c = &p.cylinder;
        let i = p.body.inertia_p();
        let g = &p.geometry;
        let mut out: Vec<(&'static str, Vec<f64>)> = vec![
            ("mass", vec![p.body.mass()]),
            ("inertia", vec![i[(0, 0)], i[(1, 1)], i[(2, 2)]]),
            ("inertia_matrix", i.transpose().iter().copied().collect()),
            ("cap_area", vec![c.cap_area]),
            ("rod_area", vec![c.rod_area]),
            ("supply_pressure", vec![p.supply.pressure]),
            ("tank_pressure", vec![p.supply.tank_pressure]),
            ("bulk_modulus", vec![c.bulk_modulus]),
            ("dead_volume_cap", vec![c.dead_volume_cap]),
            ("dead_volume_rod", vec![c.dead_volume_rod]),
            ("min_length", vec![g.min_length()]),
            ("stroke", vec![g.stroke()]),
            ("internal_leakage", vec![c.internal_leakage]),
            ("end_stop_stiffness", vec![c.end_stop_stiffness]),
            ("end_stop_damping", vec![c.end_stop_damping]),
            ("friction_viscous_extension", vec![p.friction.extension.viscous]),
            ("friction_coulomb_extension", vec![p.friction.extension.coulomb]),
            ("friction_breakaway_extension", vec![p.friction.extension.breakaway]),
            ("friction_viscous_retraction", vec![p.friction.retraction.viscous]),
            ("friction_coulomb_retraction", vec![p.friction.retraction.coulomb]),
            ("friction_breakaway_retraction", vec![p.friction.retraction.breakaway]),
            ("friction_stribeck_speed", vec![p.friction.stribeck_speed]),
            ("friction_regularisation_speed", vec![p.friction.regularisation_speed]),
            ("leg_cylinder_mass", vec![p.legs.cylinder_mass]),
            ("leg_cylinder_centre", vec![p.legs.cylinder_centre]),
            ("leg_cylinder_inertia", vec![p.legs.cylinder_inertia]),
            ("leg_piston_mass", vec![p.legs.piston_mass]),
            ("leg_piston_centre", vec![p.legs.piston_centre]),
            ("leg_piston_inertia", vec![p.legs.piston_inertia]),
            ("transition_pressure", vec![p.valve.transition_pressure()]),
            ("base_joints", g.base_joints().iter().flat_map(|v| v.iter().copied().collect::<Vec<_>>()).collect()),
            (
                "platform_joints",
                g.platform_joints().iter().flat_map(|v| v.iter().copied().collect::<Vec<_>>()).collect(),
            ),
            ("neutral_position", g.neutral().position.iter().copied().collect()),
        ];
        match p.valve {
            Valve::Servo(v) => {
                out.push(("valve_k1", vec![v.k1]));
                out.push(("valve_k01", vec![v.k01]));
                out.push(("rated_current", vec![v.rated_current]));
            }
            Valve::Proportional(v) => {
                out.push(("valve_cv", vec![v.flow_coefficient]));
                out.push(("valve_cl", vec![v.leakage_coefficient]));
                out.push(("max_command", vec![v.max_command]));
                out.push(("dead_band", vec![v.dead_band]));
            }
        }
        out
    }

    /// The optional quantities of [`State`] this plant integrates (spool,
    /// spool rate, supply pressure, bristles); the rates of the others are
    /// always zero.
    pub fn optional_states(&self) -> OptionalStates {
        self.optional
    }

    /// The same plant driven by the ideal actuator.
    pub fn ideal(&self) -> Self {
        let mut p = self.params.clone();
        p.actuation = Actuation::Ideal;
        Self::new(p).expect("same parameters")
    }

    /// Largest RK4 step this plant tolerates [s]: the bound of the open
    /// orifices on the dead volumes (docs/model.md §6.2), of the friction curve's
    /// slope at rest over a leg's share of the mass (§7), and of the end
    /// stops' contact frequency.
    pub fn max_stable_dt(&self) -> f64 {
        let share = self.params.body.mass() / 6.0;
        let c = &self.params.cylinder;
        let stop = RK4_REAL_STABILITY / (c.end_stop_stiffness / share).sqrt();
        let stop_damp = RK4_REAL_STABILITY * share / c.end_stop_damping.max(1e-300);
        let fric = self.params.friction.max_stable_dt(share);
        let hyd = match self.params.actuation {
            Actuation::Hydraulic => max_stable_dt(c, &self.params.valve),
            Actuation::Ideal => f64::INFINITY,
        };
        hyd.min(fric).min(stop).min(stop_damp)
    }

    /// A state at `pose` with `twist` and given chamber pressures; valve
    /// states at rest, supply at its nominal pressure, energies zero.
    pub fn state(&self, pose: Pose, twist: Twist, pressures: [[f64; 2]; 6]) -> State {
        State {
            pose,
            twist,
            pressures,
            spool: Vec6::zeros(),
            spool_rate: Vec6::zeros(),
            supply_pressure: self.params.supply.pressure,
            bristles: Vec6::zeros(),
            energy: Energy::default(),
        }
    }
}

impl Plant {
    /// Check that `state` is one this plant can be in, naming the first
    /// field that is not: every entry finite; chamber pressures and the
    /// supply pressure ≥ 0 Pa absolute; a unit orientation quaternion; every
    /// leg's length within the stroke `[min_length, max_length]` (a pose no
    /// leg reaches is refused).
    pub fn check_state(&self, state: &State) -> Result<(), ParameterError> {
        let finite = |field: &str, values: &[f64]| match values.iter().position(|v| !v.is_finite()) {
            Some(k) => Err(ParameterError::new(format!("{field}[{k}]"), values[k], "must be finite")),
            None => Ok(()),
        };
        let q = state.pose.orientation.quaternion();
        finite("pose.position", state.pose.position.as_slice())?;
        finite("pose.quaternion", &[q.w, q.i, q.j, q.k])?;
        finite("twist", state.twist.to_vec6().as_slice())?;
        finite("spool", state.spool.as_slice())?;
        finite("spool_rate", state.spool_rate.as_slice())?;
        finite("bristles", state.bristles.as_slice())?;
        let e = &state.energy;
        let energies = [
            e.hydraulic_in,
            e.orifice_loss,
            e.leakage_loss,
            e.compression_work,
            e.piston_work,
            e.friction_loss,
            e.end_stop_work,
        ];
        finite("energy", &energies)?;
        for (i, pair) in state.pressures.iter().enumerate() {
            for (j, p) in pair.iter().enumerate() {
                let field = format!("pressures[{i}][{j}]");
                if !p.is_finite() {
                    return Err(ParameterError::new(field, p, "must be finite"));
                }
                if *p < 0.0 {
                    return Err(ParameterError::new(field, p, "is a negative absolute pressure [Pa]"));
                }
            }
        }
        let ps = state.supply_pressure;
        if !(ps.is_finite() && ps >= 0.0) {
            return Err(ParameterError::new("supply_pressure", ps, "must be finite and >= 0 [Pa absolute]"));
        }
        if ((q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k).sqrt() - 1.0).abs() > 1e-9 {
            return Err(ParameterError::new("pose.quaternion", format!("{q:?}"), "must be a unit quaternion"));
        }
        let g = self.geometry();
        let (min, max) = (g.min_length(), g.max_length());
        let lengths = crate::kinematics::leg_lengths(g, &state.pose);
        if let Some(i) = (0..6).find(|&i| !(lengths[i] >= min && lengths[i] <= max)) {
            let p = state.pose.position;
            return Err(ParameterError::new(
                "pose",
                format!("position [{}, {}, {}]", p.x, p.y, p.z),
                format!("no leg reaches it: L{} would be {} m, outside the stroke [{min}, {max}] m", i + 1, lengths[i]),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_mismatched_stroke() {
        let mut p = Plant::davliakos2008().params().clone();
        p.cylinder.stroke = 0.5;
        assert_eq!(Plant::new(p).unwrap_err().field, "stroke");
    }
}
