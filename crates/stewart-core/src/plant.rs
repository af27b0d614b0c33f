//! The plant: a rigid platform on six hydraulic legs (docs/model.md §5–7).
//!
//! [`Plant`] holds validated, immutable parameters; [`State`] holds what
//! changes; [`derivative`] computes the state's rate in stages:
//! kinematics of the pose → leg speeds → valve flows and chamber pressure
//! rates → leg forces (with friction and end stops) → platform acceleration.
//! Nothing here allocates.
//!
//! The legs are massless unless [`PlantParameters::legs`] gives them mass
//! (docs/model.md §5). Massive legs change only the last stage: the slide force of
//! each leg (piston force minus friction plus end stop) drives the platform
//! and the legs together through the full joint reactions
//! ([`platform_acceleration_with_legs`], the forward counterpart of
//! [`crate::design::inverse_dynamics`]); the leg forces reported are then
//! the axial forces of the legs on the platform. Both friction models work
//! with massive legs (neither depends on the accelerations).

use crate::dynamics::{GRAVITY, LegInertia, MassProperties, platform_acceleration, platform_acceleration_with_legs};
use crate::error::ParameterError;
use crate::friction::{Friction, FrictionModel};
use crate::geometry::Geometry;
use crate::hydraulics::{
    BridgeFlows, Cylinder, IdealActuator, ProportionalValve, RK4_REAL_STABILITY, ServoValve, SpoolDynamics, Supply,
    VAPOUR_PRESSURE, Valve, max_stable_dt,
};
use crate::kinematics::inverse_kinematics;
use crate::math::{Lu6, Vec3, Vec6};
use crate::pose::{Pose, Twist};
use crate::trajectory::DesiredMotion;
use nalgebra::Quaternion;

/// How the legs produce force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Actuation {
    /// compressible chambers fed by the valve's four-orifice bridge (docs/model.md §6.1–6.2)
    Hydraulic,
    /// the controller's model: the incompressible two-orifice actuator of docs/model.md §6.4
    Ideal,
}

/// Every parameter of a plant, in SI units. Build a [`Plant`] from it to validate.
#[derive(Clone, Debug, PartialEq)]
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

/// A validated plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    params: PlantParameters,
    ideal: IdealActuator,
}

/// Running energy integrals [J] (docs/model.md §6).
/// With chamber volumes changing, `V p²/2β` is not a stored energy, so the
/// work of compressing the oil is its own integral.
///
/// Balances, hydraulic (hydraulic actuation):
///
/// ```text
/// hydraulic_in = orifice_loss + leakage_loss + compression_work + piston_work
/// ```
///
/// and mechanical:
///
/// ```text
/// Δ(KE + PE) = piston_work − friction_loss + end_stop_work
/// ```
///
/// where KE and PE are the platform's and, with massive legs, also the
/// legs' (their bodies' kinetic energy and `m g z`, [`crate::dynamics`]
/// module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `∫ (ps Q_s − pT Q_tank) dt`: hydraulic energy delivered at the valve ports
    pub hydraulic_in: f64,
    /// `∫ Σ Q_k Δp_k dt` over the orifices
    pub orifice_loss: f64,
    /// `∫ G_in (p1 − p2)² dt`
    pub leakage_loss: f64,
    /// `∫ Σ p V ṗ / β dt`: work stored in and returned by the oil's compression
    pub compression_work: f64,
    /// `∫ Σ F_p l̇ dt`: piston work on the legs
    pub piston_work: f64,
    /// `∫ Σ F_fr l̇ dt` ≥ 0
    pub friction_loss: f64,
    /// `∫ Σ F_stop l̇ dt`: work of the end stops on the legs
    pub end_stop_work: f64,
}

impl Energy {
    const N: usize = 7;
    fn to_array(self) -> [f64; Self::N] {
        [
            self.hydraulic_in,
            self.orifice_loss,
            self.leakage_loss,
            self.compression_work,
            self.piston_work,
            self.friction_loss,
            self.end_stop_work,
        ]
    }
    fn from_array(a: &[f64]) -> Self {
        Self {
            hydraulic_in: a[0],
            orifice_loss: a[1],
            leakage_loss: a[2],
            compression_work: a[3],
            piston_work: a[4],
            friction_loss: a[5],
            end_stop_work: a[6],
        }
    }
}

/// What changes in a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub pose: Pose,
    /// `[v; ω]`, both in W
    pub twist: Twist,
    /// chamber pressures `[cap, rod]` per leg [Pa absolute]
    pub pressures: [[f64; 2]; 6],
    /// effective valve signal per leg (spool state; current [A] or voltage [V]);
    /// used only with spool dynamics
    pub spool: Vec6,
    /// its rate (second-order spool only)
    pub spool_rate: Vec6,
    /// supply pressure [Pa] (a state only with an accumulator)
    pub supply_pressure: f64,
    /// LuGre bristle deflection per leg [m] (LuGre friction only)
    pub bristles: Vec6,
    pub energy: Energy,
}

/// The plant's input: one valve command per leg (current [A] for a
/// servovalve, voltage [V] for a proportional valve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    pub commands: Vec6,
    /// the ideal actuator's force where it is 0/0 (closed valve at rest):
    /// the force the controller commanded (docs/model.md §6.4); NaN entries mean
    /// the stall force of the branch
    pub at_rest_forces: Vec6,
}

impl Input {
    pub fn new(commands: Vec6) -> Self {
        Self { commands, at_rest_forces: Vec6::repeat(f64::NAN) }
    }
}

/// The rate of a [`State`], and the intermediate quantities of the stages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateRate {
    /// `ṗ = v` [m/s]
    pub velocity: Vec3,
    /// `q̇ = ½ [0, ω] ⊗ q` (w, x, y, z)
    pub quaternion_rate: Quaternion<f64>,
    /// `v̇` [m/s²]
    pub linear_acceleration: Vec3,
    /// `ω̇` [rad/s²]
    pub angular_acceleration: Vec3,
    /// `[ṗ1, ṗ2]` per leg [Pa/s]
    pub pressure_rates: [[f64; 2]; 6],
    pub spool_rate: Vec6,
    pub spool_acceleration: Vec6,
    pub supply_pressure_rate: f64,
    pub bristle_rates: Vec6,
    /// rates of the energy integrals [W]
    pub power: Energy,
    // intermediates
    /// leg lengths [m]
    pub leg_lengths: Vec6,
    /// leg speeds `l̇` [m/s]
    pub leg_speeds: Vec6,
    /// valve signal applied (after saturation and spool) [A or V]
    pub applied_commands: Vec6,
    /// piston force `A1 p1 − A2 p2` [N]
    pub piston_forces: Vec6,
    /// friction force (signed like the leg speed) [N]
    pub friction_forces: Vec6,
    /// net axial force of each leg on the platform, after friction and end
    /// stops [N]; with massive legs also after the piston body's inertia and
    /// weight along the leg (the legs' transverse forces on the platform are
    /// not included)
    pub leg_forces: Vec6,
    /// `[net flow into cap chamber, net flow out of rod chamber]` per leg [m³/s]
    pub valve_flows: [[f64; 2]; 6],
    /// total flow drawn from the supply `Σ (Q_1 + Q_2)` [m³/s]
    pub supply_flow: f64,
    /// hydraulic power `(ps − pT) Q_s` [W] ([D&P] Fig. 10d)
    pub hydraulic_power: f64,
}

/// Number of integrated scalars in a [`State`].
pub const STATE_LEN: usize = 3 + 4 + 3 + 3 + 12 + 6 + 6 + 1 + 6 + Energy::N;

impl State {
    /// The integrated scalars as one array (quaternion as w, x, y, z).
    pub fn to_array(&self) -> [f64; STATE_LEN] {
        let mut a = [0.0; STATE_LEN];
        let q = self.pose.orientation.quaternion();
        let mut k = 0;
        let mut put = |v: f64| {
            a[k] = v;
            k += 1;
        };
        self.pose.position.iter().for_each(|v| put(*v));
        [q.w, q.i, q.j, q.k].iter().for_each(|v| put(*v));
        self.twist.linear.iter().for_each(|v| put(*v));
        self.twist.angular.iter().for_each(|v| put(*v));
        self.pressures.iter().flatten().for_each(|v| put(*v));
        self.spool.iter().for_each(|v| put(*v));
        self.spool_rate.iter().for_each(|v| put(*v));
        put(self.supply_pressure);
        self.bristles.iter().for_each(|v| put(*v));
        self.energy.to_array().iter().for_each(|v| put(*v));
        a
    }

    /// Inverse of [`State::to_array`]; the quaternion is renormalised.
    pub fn from_array(a: &[f64; STATE_LEN]) -> Self {
        let v3 = |k: usize| Vec3::new(a[k], a[k + 1], a[k + 2]);
        let v6 = |k: usize| Vec6::from_fn(|i, _| a[k + i]);
        let q = Quaternion::new(a[3], a[4], a[5], a[6]);
        let mut pressures = [[0.0; 2]; 6];
        for (i, p) in pressures.iter_mut().enumerate() {
            *p = [a[13 + 2 * i], a[14 + 2 * i]];
        }
        Self {
            pose: Pose::new(v3(0), crate::math::Quat::new_normalize(q)),
            twist: Twist::new(v3(7), v3(10)),
            pressures,
            spool: v6(25),
            spool_rate: v6(31),
            supply_pressure: a[37],
            bristles: v6(38),
            energy: Energy::from_array(&a[44..]),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// `self + h · rate` on every integrated field; the quaternion is
    /// renormalised (an RK4 stage, or the step itself).
    #[inline]
    pub fn advanced(&self, rate: &StateRate, h: f64) -> State {
        let q = self.pose.orientation.quaternion() + rate.quaternion_rate * h;
        let mut pressures = self.pressures;
        for (p, d) in pressures.iter_mut().zip(rate.pressure_rates.iter()) {
            p[0] += h * d[0];
            p[1] += h * d[1];
        }
        let e = &self.energy;
        let de = &rate.power;
        State {
            // one reciprocal instead of four divisions
            pose: Pose::new(
                self.pose.position + rate.velocity * h,
                crate::math::Quat::new_unchecked(q * (1.0 / q.norm())),
            ),
            twist: Twist::new(
                self.twist.linear + rate.linear_acceleration * h,
                self.twist.angular + rate.angular_acceleration * h,
            ),
            pressures,
            spool: self.spool + rate.spool_rate * h,
            spool_rate: self.spool_rate + rate.spool_acceleration * h,
            supply_pressure: self.supply_pressure + rate.supply_pressure_rate * h,
            bristles: self.bristles + rate.bristle_rates * h,
            energy: Energy {
                hydraulic_in: e.hydraulic_in + h * de.hydraulic_in,
                orifice_loss: e.orifice_loss + h * de.orifice_loss,
                leakage_loss: e.leakage_loss + h * de.leakage_loss,
                compression_work: e.compression_work + h * de.compression_work,
                piston_work: e.piston_work + h * de.piston_work,
                friction_loss: e.friction_loss + h * de.friction_loss,
                end_stop_work: e.end_stop_work + h * de.end_stop_work,
            },
        }
    }
}

impl StateRate {
    /// RK4's weighted mean `(k1 + 2 k2 + 2 k3 + k4) / 6` of the integrated
    /// rates; the intermediates are those of `k1`.
    #[inline]
    pub fn rk4_mean(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        let w = |a: f64, b: f64, c: f64, d: f64| (a + 2.0 * (b + c) + d) / 6.0;
        let v3 = |a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3| (a + (b + c) * 2.0 + d) / 6.0;
        let v6 = |a: &Vec6, b: &Vec6, c: &Vec6, d: &Vec6| (a + (b + c) * 2.0 + d) / 6.0;
        let mut pressure_rates = [[0.0; 2]; 6];
        for i in 0..6 {
            for j in 0..2 {
                pressure_rates[i][j] = w(
                    k1.pressure_rates[i][j],
                    k2.pressure_rates[i][j],
                    k3.pressure_rates[i][j],
                    k4.pressure_rates[i][j],
                );
            }
        }
        let (a, b, c, d) = (&k1.power, &k2.power, &k3.power, &k4.power);
        StateRate {
            velocity: v3(&k1.velocity, &k2.velocity, &k3.velocity, &k4.velocity),
            quaternion_rate: (k1.quaternion_rate
                + (k2.quaternion_rate + k3.quaternion_rate) * 2.0
                + k4.quaternion_rate)
                / 6.0,
            linear_acceleration: v3(
                &k1.linear_acceleration,
                &k2.linear_acceleration,
                &k3.linear_acceleration,
                &k4.linear_acceleration,
            ),
            angular_acceleration: v3(
                &k1.angular_acceleration,
                &k2.angular_acceleration,
                &k3.angular_acceleration,
                &k4.angular_acceleration,
            ),
            pressure_rates,
            spool_rate: v6(&k1.spool_rate, &k2.spool_rate, &k3.spool_rate, &k4.spool_rate),
            spool_acceleration: v6(
                &k1.spool_acceleration,
                &k2.spool_acceleration,
                &k3.spool_acceleration,
                &k4.spool_acceleration,
            ),
            supply_pressure_rate: w(
                k1.supply_pressure_rate,
                k2.supply_pressure_rate,
                k3.supply_pressure_rate,
                k4.supply_pressure_rate,
            ),
            bristle_rates: v6(&k1.bristle_rates, &k2.bristle_rates, &k3.bristle_rates, &k4.bristle_rates),
            power: Energy {
                hydraulic_in: w(a.hydraulic_in, b.hydraulic_in, c.hydraulic_in, d.hydraulic_in),
                orifice_loss: w(a.orifice_loss, b.orifice_loss, c.orifice_loss, d.orifice_loss),
                leakage_loss: w(a.leakage_loss, b.leakage_loss, c.leakage_loss, d.leakage_loss),
                compression_work: w(a.compression_work, b.compression_work, c.compression_work, d.compression_work),
                piston_work: w(a.piston_work, b.piston_work, c.piston_work, d.piston_work),
                friction_loss: w(a.friction_loss, b.friction_loss, c.friction_loss, d.friction_loss),
                end_stop_work: w(a.end_stop_work, b.end_stop_work, c.end_stop_work, d.end_stop_work),
            },
            ..*k1
        }
    }

    /// The rates of the integrated scalars, in [`State::to_array`] order.
    pub fn to_array(&self) -> [f64; STATE_LEN] {
        let mut a = [0.0; STATE_LEN];
        let q = self.quaternion_rate;
        let mut k = 0;
        let mut put = |v: f64| {
            a[k] = v;
            k += 1;
        };
        self.velocity.iter().for_each(|v| put(*v));
        [q.w, q.i, q.j, q.k].iter().for_each(|v| put(*v));
        self.linear_acceleration.iter().for_each(|v| put(*v));
        self.angular_acceleration.iter().for_each(|v| put(*v));
        self.pressure_rates.iter().flatten().for_each(|v| put(*v));
        self.spool_rate.iter().for_each(|v| put(*v));
        self.spool_acceleration.iter().for_each(|v| put(*v));
        put(self.supply_pressure_rate);
        self.bristle_rates.iter().for_each(|v| put(*v));
        self.power.to_array().iter().for_each(|v| put(*v));
        a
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
        Ok(Self { params, ideal })
    }

    /// A preset by name: `davliakos2008` (docs/model.md §6.6) or `bose`
    /// (docs/model.md §2.2, with design angle `theta_s` [rad]).
    pub fn preset(name: &str, theta_s: Option<f64>) -> Result<Self, ParameterError> {
        match name {
            "davliakos2008" => {
                if let Some(t) = theta_s {
                    return Err(ParameterError::new("theta_s", t, "applies only to the bose preset"));
                }
                Ok(Self::davliakos2008())
            }
            "bose" => Self::bose(theta_s.unwrap_or(crate::geometry::BOSE_DEFAULT_THETA_S)),
            other => Err(ParameterError::new("preset", other, "unknown preset; expected davliakos2008 or bose")),
        }
    }

    /// [D&P] platform with the project's hydraulic assumptions of docs/model.md
    /// §6.6: ps = 70 bar, pT = 1 bar, bore 32 mm, rod 18 mm, l_min = 1.05 m,
    /// stroke 0.95 m, dead volume 1.5e-4 m³ per chamber, β = 1.2 GPa,
    /// G_in = 1e-13 m³/(s Pa), i_max = 40 mA, p_tr = 0.5 bar, no spool lag,
    /// [D&P] friction (docs/model.md §7), massless legs ([D&P] has no leg masses).
    pub fn davliakos2008() -> Self {
        let (a1, a2) = Cylinder::from_diameters(0.032, 0.018);
        Self::new(PlantParameters {
            geometry: Geometry::davliakos2008(),
            body: MassProperties::davliakos2008(),
            cylinder: Cylinder {
                cap_area: a1,
                rod_area: a2,
                dead_volume_cap: 1.5e-4,
                dead_volume_rod: 1.5e-4,
                stroke: 0.95,
                bulk_modulus: 1.2e9,
                internal_leakage: 1e-13,
                end_stop_stiffness: END_STOP_STIFFNESS,
                end_stop_damping: END_STOP_DAMPING,
            },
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
        let (a1, a2) = Cylinder::from_diameters(0.025, 0.012);
        Self::new(PlantParameters {
            geometry: Geometry::bose(theta_s)?,
            body: MassProperties::bose(),
            cylinder: Cylinder {
                cap_area: a1,
                rod_area: a2,
                dead_volume_cap: 5e-5,
                dead_volume_rod: 5e-5,
                stroke: 0.4,
                bulk_modulus: 1.2e9,
                internal_leakage: 0.0,
                end_stop_stiffness: END_STOP_STIFFNESS,
                end_stop_damping: END_STOP_DAMPING,
            },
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

    /// Piston forces that hold the platform still at `pose` (friction at
    /// rest carries nothing): on massless legs `F = J⁻ᵀ [0, 0, m g, 0, 0, 0]`;
    /// on massive legs the inverse dynamics at rest
    /// ([`crate::design::inverse_dynamics`]), which adds the legs' weight.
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
            crate::design::inverse_dynamics(&p.geometry, &p.body, &p.friction, &p.legs, &still).map(|d| d.piston_forces)
        }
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

    /// The hydraulic equilibrium at rest at `pose` (docs/model.md §6.6): per leg,
    /// the chamber pressures and the holding command at which both chambers
    /// are steady (`Q1 = Q2 = G_in (p1 − p2)`) and `A1 p1 − A2 p2` equals the
    /// static leg force. Returns the state (its spool, if any, already at the
    /// holding command) and the holding commands.
    pub fn equilibrium(&self, pose: &Pose) -> Result<(State, Vec6), ParameterError> {
        let forces = self.static_leg_forces(pose).ok_or_else(|| {
            ParameterError::new("pose", format!("{pose:?}"), "is singular: no leg forces hold the platform")
        })?;
        let mut pressures = [[0.0; 2]; 6];
        let mut commands = Vec6::zeros();
        for i in 0..6 {
            let (p, c) = match self.params.actuation {
                Actuation::Hydraulic => self.leg_equilibrium(forces[i]).ok_or_else(|| {
                    ParameterError::new(
                        format!("pose (leg {i})"),
                        forces[i],
                        "static leg force cannot be held at a valve command within the rated range",
                    )
                })?,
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
    pub fn holding_commands(&self, state: &State) -> Result<Vec6, ParameterError> {
        self.equilibrium(&state.pose).map(|(_, c)| c)
    }

    /// One leg's steady pressures and command for a static force: Newton on
    /// `(p1, p2, command)` with a finite-difference Jacobian, scaled to bar,
    /// L/min and kN.
    fn leg_equilibrium(&self, force: f64) -> Option<([f64; 2], f64)> {
        let c = &self.params.cylinder;
        let s = &self.params.supply;
        let v = &self.params.valve;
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
}

/// End-stop contact stiffness [N/m]: 56 µm of penetration at the 5.6 kN
/// stall force, and a contact frequency that RK4 at 1e-4 s resolves.
pub const END_STOP_STIFFNESS: f64 = 1e8;
/// End-stop contact damping [N s/m].
pub const END_STOP_DAMPING: f64 = 1e5;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_round_trip() {
        let plant = Plant::davliakos2008();
        let (mut s, _) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        s.twist = Twist::new(Vec3::new(0.1, 0.2, 0.3), Vec3::new(-0.1, 0.05, 0.2));
        s.energy.friction_loss = 3.0;
        s.bristles[5] = 1e-6;
        let back = State::from_array(&s.to_array());
        assert_eq!(back.to_array(), s.to_array());
    }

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
    fn bose_equilibrium_with_dead_band() {
        let plant = Plant::bose(0.2).unwrap();
        let (s, e) = plant.equilibrium(plant.geometry().neutral()).unwrap();
        let r = derivative(&plant, &s, &Input::new(e));
        assert!(r.linear_acceleration.norm() < 1e-9);
    }

    #[test]
    fn rejects_mismatched_stroke() {
        let mut p = Plant::davliakos2008().params().clone();
        p.cylinder.stroke = 0.5;
        assert_eq!(Plant::new(p).unwrap_err().field, "stroke");
    }
}
