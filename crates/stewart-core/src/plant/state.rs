//! What changes in a simulation ([`State`]), what drives it ([`Input`]), its
//! rate with the intermediates of the stages ([`StateRate`]) and the running
//! energy integrals ([`Energy`]).

use crate::kinematics::{Pose, Twist};
use crate::math::{Quat, Vec3, Vec6};
use nalgebra::{Quaternion, SVector};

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
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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

/// What changes in a simulation. The default is all zero at the identity
/// orientation; build a state with [`Plant::state`](crate::plant::Plant::state).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// slide force of each leg, the axial force of the cylinder body on the
    /// piston body: piston force − friction + end stop [N]
    pub slide_forces: Vec6,
    /// net axial force of each leg on the platform, after friction and end
    /// stops [N]: the slide force on massless legs; with massive legs also
    /// after the piston body's inertia and weight along the leg (the legs'
    /// transverse forces on the platform are not included)
    pub leg_forces: Vec6,
    /// `[net flow into cap chamber, net flow out of rod chamber]` per leg [m³/s]
    pub valve_flows: [[f64; 2]; 6],
    /// total flow drawn from the supply `Σ (Q_1 + Q_2)` [m³/s]
    pub supply_flow: f64,
    /// hydraulic power `(ps − pT) Q_s` [W] ([D&P] Fig. 10d)
    pub hydraulic_power: f64,
}

/// A quantity of the integrated state or of its rate: `LEN` scalars in a
/// fixed order.
trait Packed: Copy {
    const LEN: usize;
    fn pack(&self, out: &mut [f64]);
    fn unpack(a: &[f64]) -> Self;
}

/// A rate: RK4's weighted mean `(k1 + 2 k2 + 2 k3 + k4) / 6`.
trait Rate: Packed {
    fn rk4_mean(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self;
}

/// An integrated quantity: `self + h · rate`.
trait Integrated: Packed {
    type Rate: Rate;
    fn advanced(&self, rate: &Self::Rate, h: f64) -> Self;
}

impl Packed for f64 {
    const LEN: usize = 1;
    fn pack(&self, out: &mut [f64]) {
        out[0] = *self;
    }
    fn unpack(a: &[f64]) -> Self {
        a[0]
    }
}

impl Rate for f64 {
    #[inline]
    fn rk4_mean(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        (a + 2.0 * (b + c) + d) / 6.0
    }
}

impl Integrated for f64 {
    type Rate = f64;
    #[inline]
    fn advanced(&self, rate: &f64, h: f64) -> Self {
        self + h * rate
    }
}

impl<const D: usize> Packed for SVector<f64, D> {
    const LEN: usize = D;
    fn pack(&self, out: &mut [f64]) {
        out.copy_from_slice(self.as_slice());
    }
    fn unpack(a: &[f64]) -> Self {
        Self::from_column_slice(a)
    }
}

impl<const D: usize> Rate for SVector<f64, D> {
    #[inline]
    fn rk4_mean(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        (a + (b + c) * 2.0 + d) / 6.0
    }
}

impl<const D: usize> Integrated for SVector<f64, D> {
    type Rate = Self;
    #[inline]
    fn advanced(&self, rate: &Self, h: f64) -> Self {
        self + rate * h
    }
}

/// chamber pressures or their rates, `[cap, rod]` leg by leg
impl Packed for [[f64; 2]; 6] {
    const LEN: usize = 12;
    fn pack(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.iter().flatten()) {
            *o = *v;
        }
    }
    fn unpack(a: &[f64]) -> Self {
        std::array::from_fn(|i| [a[2 * i], a[2 * i + 1]])
    }
}

impl Rate for [[f64; 2]; 6] {
    #[inline]
    fn rk4_mean(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        std::array::from_fn(|i| std::array::from_fn(|j| f64::rk4_mean(&a[i][j], &b[i][j], &c[i][j], &d[i][j])))
    }
}

impl Integrated for [[f64; 2]; 6] {
    type Rate = Self;
    #[inline]
    fn advanced(&self, rate: &Self, h: f64) -> Self {
        std::array::from_fn(|i| [self[i][0].advanced(&rate[i][0], h), self[i][1].advanced(&rate[i][1], h)])
    }
}

/// the quaternion rate, (w, x, y, z)
impl Packed for Quaternion<f64> {
    const LEN: usize = 4;
    fn pack(&self, out: &mut [f64]) {
        out.copy_from_slice(&[self.w, self.i, self.j, self.k]);
    }
    fn unpack(a: &[f64]) -> Self {
        Quaternion::new(a[0], a[1], a[2], a[3])
    }
}

impl Rate for Quaternion<f64> {
    #[inline]
    fn rk4_mean(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        (a + (b + c) * 2.0 + d) / 6.0
    }
}

/// the orientation, (w, x, y, z); unpacked as it is (the callers renormalise)
impl Packed for Quat {
    const LEN: usize = 4;
    fn pack(&self, out: &mut [f64]) {
        self.quaternion().pack(out);
    }
    fn unpack(a: &[f64]) -> Self {
        Quat::new_unchecked(Quaternion::unpack(a))
    }
}

impl Integrated for Quat {
    type Rate = Quaternion<f64>;
    /// renormalised with one reciprocal instead of four divisions
    #[inline]
    fn advanced(&self, rate: &Quaternion<f64>, h: f64) -> Self {
        let q = self.quaternion() + rate * h;
        Quat::new_unchecked(q * (1.0 / q.norm()))
    }
}

/// The energy integrals in array order.
macro_rules! energy_fields {
    ($($field:ident),+ $(,)?) => {
        impl Packed for Energy {
            const LEN: usize = [$(stringify!($field)),+].len();
            fn pack(&self, out: &mut [f64]) {
                for (o, v) in out.iter_mut().zip([$(self.$field),+]) {
                    *o = v;
                }
            }
            fn unpack(a: &[f64]) -> Self {
                let mut a = a.iter().copied();
                Self { $($field: a.next().unwrap_or(f64::NAN)),+ }
            }
        }

        impl Rate for Energy {
            #[inline]
            fn rk4_mean(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
                Self { $($field: f64::rk4_mean(&a.$field, &b.$field, &c.$field, &d.$field)),+ }
            }
        }

        impl Integrated for Energy {
            type Rate = Self;
            #[inline]
            fn advanced(&self, rate: &Self, h: f64) -> Self {
                Self { $($field: self.$field.advanced(&rate.$field, h)),+ }
            }
        }
    };
}

energy_fields!(hydraulic_in, orifice_loss, leakage_loss, compression_work, piston_work, friction_loss, end_stop_work);

/// The integrated quantities in array order: the [`State`] field, its type,
/// its rate's field in [`StateRate`] and [`StageRate`], and, for the
/// quantities only some plants have, the [`OptionalStates`] flag that says
/// whether a plant integrates it. [`STATE_LEN`], the `to_array`s,
/// [`State::from_array`], [`State::advanced`], [`State::advanced_stage`] and
/// both `rk4_mean`s all follow this one list.
macro_rules! integrated_fields {
    ($($($field:ident).+ : $ty:ty => $rate:ident : $rty:ty $([if $flag:ident])?),+ $(,)?) => {
        /// Number of integrated scalars in a [`State`].
        pub const STATE_LEN: usize = 0 $(+ <$ty as Packed>::LEN)+;

        /// The rates of the integrated quantities of a [`State`] and nothing
        /// else: what an explicit Runge–Kutta stage needs
        /// ([`stage_rate`](crate::plant::stage_rate)). The fields mean what
        /// those of the same name in [`StateRate`] mean; those of the states
        /// a plant does not integrate ([`OptionalStates`]) are zero.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct StageRate {
            $(pub $rate: $rty,)+
        }

        impl State {
            /// The integrated scalars as one array (quaternion as w, x, y, z):
            /// position, orientation, linear and angular velocity, chamber
            /// pressures, energy integrals ([`CORE_STATE_LEN`] scalars), then
            /// spool, spool rate, supply pressure and bristles.
            pub fn to_array(&self) -> [f64; STATE_LEN] {
                let mut a = [0.0; STATE_LEN];
                let mut k = 0;
                $(
                    self.$($field).+.pack(&mut a[k..k + <$ty as Packed>::LEN]);
                    k += <$ty as Packed>::LEN;
                )+
                debug_assert_eq!(k, STATE_LEN);
                a
            }

            /// Inverse of [`State::to_array`]; the quaternion is renormalised.
            pub fn from_array(a: &[f64; STATE_LEN]) -> Self {
                let mut s = Self::default();
                let mut k = 0;
                $(
                    s.$($field).+ = <$ty as Packed>::unpack(&a[k..k + <$ty as Packed>::LEN]);
                    k += <$ty as Packed>::LEN;
                )+
                debug_assert_eq!(k, STATE_LEN);
                s.pose.orientation = Quat::new_normalize(s.pose.orientation.into_inner());
                s
            }

            /// `self + h · rate` on every integrated field; the quaternion is
            /// renormalised (an RK4 stage, or the step itself).
            #[inline]
            pub fn advanced(&self, rate: &StateRate, h: f64) -> State {
                let mut s = *self;
                $( s.$($field).+ = self.$($field).+.advanced(&rate.$rate, h); )+
                s
            }

            /// `self + h · rate` on the integrated fields of a plant with
            /// these optional states; the others are left as they are (their
            /// rates are zero, so [`State::advanced`] would leave them too).
            /// The quaternion is renormalised.
            #[inline]
            pub fn advanced_stage(&self, rate: &StageRate, h: f64, optional: OptionalStates) -> State {
                let mut s = *self;
                s.set_advanced_stage(self, rate, h, optional);
                s
            }

            /// [`State::advanced_stage`] of `base` in place: sets the
            /// integrated fields to `base + h · rate` and leaves the others
            /// as they are (the same as `base`'s when `self` was copied from
            /// it), so the stages of one step can share one state.
            #[inline]
            pub fn set_advanced_stage(&mut self, base: &State, rate: &StageRate, h: f64, optional: OptionalStates) {
                let _ = optional;
                $( $(if optional.$flag)? { self.$($field).+ = base.$($field).+.advanced(&rate.$rate, h); } )+
            }
        }

        impl StateRate {
            /// The rates of the integrated scalars, in [`State::to_array`] order.
            pub fn to_array(&self) -> [f64; STATE_LEN] {
                self.stage().to_array()
            }

            /// The integrated rates alone.
            #[inline]
            pub fn stage(&self) -> StageRate {
                StageRate { $($rate: self.$rate,)+ }
            }

            /// RK4's weighted mean `(k1 + 2 k2 + 2 k3 + k4) / 6` of the integrated
            /// rates; the intermediates are those of `k1`.
            #[inline]
            pub fn rk4_mean(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
                let mut mean = *k1;
                $( mean.$rate = Rate::rk4_mean(&k1.$rate, &k2.$rate, &k3.$rate, &k4.$rate); )+
                mean
            }
        }

        impl StageRate {
            /// The rates in [`State::to_array`] order.
            pub fn to_array(&self) -> [f64; STATE_LEN] {
                let mut a = [0.0; STATE_LEN];
                let mut k = 0;
                $(
                    self.$rate.pack(&mut a[k..k + <$ty as Packed>::LEN]);
                    k += <$ty as Packed>::LEN;
                )+
                debug_assert_eq!(k, STATE_LEN);
                a
            }

            /// RK4's weighted mean `(k1 + 2 k2 + 2 k3 + k4) / 6`, on the rates
            /// of a plant with these optional states (the others stay zero).
            /// Each entry is computed as [`StateRate::rk4_mean`] computes it.
            #[inline]
            pub fn rk4_mean(k1: &Self, k2: &Self, k3: &Self, k4: &Self, optional: OptionalStates) -> Self {
                let _ = optional;
                let mut mean = Self::default();
                $( $(if optional.$flag)? { mean.$rate = Rate::rk4_mean(&k1.$rate, &k2.$rate, &k3.$rate, &k4.$rate); } )+
                mean
            }
        }
    };
}

// the quantities every plant integrates first, then the optional ones:
// the first `CORE_STATE_LEN` scalars of an array are a plant's whole state
// when it has none of the optional ones
integrated_fields! {
    pose.position: Vec3 => velocity: Vec3,
    pose.orientation: Quat => quaternion_rate: Quaternion<f64>,
    twist.linear: Vec3 => linear_acceleration: Vec3,
    twist.angular: Vec3 => angular_acceleration: Vec3,
    pressures: [[f64; 2]; 6] => pressure_rates: [[f64; 2]; 6],
    energy: Energy => power: Energy,
    spool: Vec6 => spool_rate: Vec6 [if spool],
    spool_rate: Vec6 => spool_acceleration: Vec6 [if spool_rate],
    supply_pressure: f64 => supply_pressure_rate: f64 [if supply_pressure],
    bristles: Vec6 => bristle_rates: Vec6 [if bristles],
}

/// Number of scalars at the start of [`State::to_array`] that every plant
/// integrates (pose, twist, chamber pressures, energy integrals); the
/// optional quantities ([`OptionalStates`]) follow them.
pub const CORE_STATE_LEN: usize = 3 + 4 + 3 + 3 + 12 + <Energy as Packed>::LEN;

/// Which of a [`State`]'s optional quantities a plant integrates
/// ([`Plant::optional_states`](crate::plant::Plant::optional_states)); the
/// others keep their value, their rates being zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OptionalStates {
    /// the spool position (first- or second-order spool dynamics)
    pub spool: bool,
    /// the spool's rate (second-order spool dynamics)
    pub spool_rate: bool,
    /// the supply pressure (an accumulator)
    pub supply_pressure: bool,
    /// the bristle deflections (LuGre friction)
    pub bristles: bool,
}

impl OptionalStates {
    /// Every quantity integrated, as [`State::advanced`] does.
    pub const ALL: Self = Self { spool: true, spool_rate: true, supply_pressure: true, bristles: true };
    /// None of them: the plant integrates the first [`CORE_STATE_LEN`]
    /// scalars of [`State::to_array`] alone.
    pub const NONE: Self = Self { spool: false, spool_rate: false, supply_pressure: false, bristles: false };
}

impl State {
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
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

    #[test]
    fn the_core_quantities_come_first() {
        let seven = Vec6::repeat(7.0);
        let mut s =
            State { spool: seven, spool_rate: seven, supply_pressure: 7.0, bristles: seven, ..State::default() };
        let a = s.to_array();
        assert_eq!(CORE_STATE_LEN, 32);
        assert!(a[..CORE_STATE_LEN].iter().all(|v| *v != 7.0));
        assert!(a[CORE_STATE_LEN..].iter().all(|v| *v == 7.0));
        s.energy.end_stop_work = 2.0;
        assert_eq!(s.to_array()[CORE_STATE_LEN - 1], 2.0);
    }
}
