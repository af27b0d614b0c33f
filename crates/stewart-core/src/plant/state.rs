//! What changes in a simulation ([`State`]), what drives it ([`Input`]), its
//! rate with the intermediates of the stages ([`StateRate`]) and the running
//! energy integrals ([`Energy`]).

use crate::kinematics::{Pose, Twist};
use crate::math::{Vec3, Vec6};
use nalgebra::Quaternion;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::Plant;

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
}
