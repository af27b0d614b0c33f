//! The single-rod, double-acting cylinder (docs/model.md §6.1, [D&P] eq. 9):
//! chamber volumes, pressure rates, piston force and end stops.

use crate::error::{ParameterError, non_negative, positive};

/// RK4's stability bound on the real axis: |λ dt| ≤ 2.785.
pub const RK4_REAL_STABILITY: f64 = 2.78;

/// Vapour-pressure floor of a chamber [Pa absolute].
pub const VAPOUR_PRESSURE: f64 = 0.0;

/// End-stop contact stiffness [N/m]: 56 µm of penetration at the 5.6 kN
/// stall force, and a contact frequency that RK4 at 1e-4 s resolves.
pub const END_STOP_STIFFNESS: f64 = 1e8;
/// End-stop contact damping [N s/m].
pub const END_STOP_DAMPING: f64 = 1e5;

/// The two chambers of a cylinder at one instant ([`Cylinder::pressure_rates`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChamberRates {
    /// `[ṗ1, ṗ2]` [Pa/s]
    pub pressure_rates: [f64; 2],
    /// the net flows that compress the oil, `V_k ṗ_k / β` [m³/s]
    pub compressing_flows: [f64; 2],
    /// internal leakage from cap to rod chamber `G_in (p1 − p2)` [m³/s]
    pub leakage: f64,
}

/// Single-rod, double-acting cylinder. Chamber 1 is the cap side (area
/// `A1`), chamber 2 the rod side (`A2 < A1`). Piston position
/// `s = l − l_min ∈ [0, stroke]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Cylinder {
    /// cap-side piston area A1 [m²]
    pub cap_area: f64,
    /// rod-side annulus area A2 [m²]
    pub rod_area: f64,
    /// cap-side dead volume V01 (ports, hoses) [m³]
    pub dead_volume_cap: f64,
    /// rod-side dead volume V02 [m³]
    pub dead_volume_rod: f64,
    /// stroke [m]
    pub stroke: f64,
    /// effective bulk modulus β [Pa]
    pub bulk_modulus: f64,
    /// internal leakage conductance G_in [m³/(s Pa)]
    pub internal_leakage: f64,
    /// end-stop contact stiffness [N/m]
    pub end_stop_stiffness: f64,
    /// end-stop contact damping [N s/m]
    pub end_stop_damping: f64,
}

impl Cylinder {
    /// The [D&P] platform's cylinder with the project's assumptions of
    /// docs/model.md §6.6: bore 32 mm, rod 18 mm, stroke 0.95 m, dead volume
    /// 1.5e-4 m³ per chamber, β = 1.2 GPa, G_in = 1e-13 m³/(s Pa).
    pub fn davliakos2008() -> Self {
        let (a1, a2) = Self::from_diameters(0.032, 0.018);
        Self {
            cap_area: a1,
            rod_area: a2,
            dead_volume_cap: 1.5e-4,
            dead_volume_rod: 1.5e-4,
            stroke: 0.95,
            bulk_modulus: 1.2e9,
            internal_leakage: 1e-13,
            end_stop_stiffness: END_STOP_STIFFNESS,
            end_stop_damping: END_STOP_DAMPING,
        }
    }

    /// The [Bose] cylinder (docs/model.md §2.2): bore 25 mm, rod 12 mm, stroke
    /// 0.4 m, dead volume 5e-5 m³, β = 1.2 GPa, no internal leakage (an
    /// assumption: [Bose] is silent).
    pub fn bose() -> Self {
        let (a1, a2) = Self::from_diameters(0.025, 0.012);
        Self {
            cap_area: a1,
            rod_area: a2,
            dead_volume_cap: 5e-5,
            dead_volume_rod: 5e-5,
            stroke: 0.4,
            bulk_modulus: 1.2e9,
            internal_leakage: 0.0,
            end_stop_stiffness: END_STOP_STIFFNESS,
            end_stop_damping: END_STOP_DAMPING,
        }
    }

    /// From bore and rod diameters [m] (areas `π D²/4` and `π (D² − d²)/4`).
    pub fn from_diameters(bore: f64, rod: f64) -> (f64, f64) {
        let a1 = std::f64::consts::PI * bore * bore / 4.0;
        (a1, a1 - std::f64::consts::PI * rod * rod / 4.0)
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("cap_area", self.cap_area)?;
        positive("rod_area", self.rod_area)?;
        if self.rod_area >= self.cap_area {
            return Err(ParameterError::new(
                "rod_area",
                self.rod_area,
                format!("must be smaller than cap_area = {}", self.cap_area),
            ));
        }
        positive("dead_volume_cap", self.dead_volume_cap)?;
        positive("dead_volume_rod", self.dead_volume_rod)?;
        positive("stroke", self.stroke)?;
        positive("bulk_modulus", self.bulk_modulus)?;
        non_negative("internal_leakage", self.internal_leakage)?;
        positive("end_stop_stiffness", self.end_stop_stiffness)?;
        non_negative("end_stop_damping", self.end_stop_damping)?;
        Ok(())
    }

    /// Chamber volumes `(V1, V2)` [m³]: `V01 + A1 s`, `V02 + A2 (stroke − s)`,
    /// with `s` held inside the stroke (past it the end stop carries the load).
    #[inline]
    pub fn volumes(&self, s: f64) -> (f64, f64) {
        let s = s.clamp(0.0, self.stroke);
        (self.dead_volume_cap + self.cap_area * s, self.dead_volume_rod + self.rod_area * (self.stroke - s))
    }

    /// Piston force `A1 p1 − A2 p2` [N] (positive extends).
    #[inline]
    pub fn piston_force(&self, p1: f64, p2: f64) -> f64 {
        self.cap_area * p1 - self.rod_area * p2
    }

    /// The chambers under [D&P] eq. 9 (docs/model.md §6.1):
    /// `ṗ1 = β/V1 (Q1 − A1 ṡ − G_in (p1 − p2))`,
    /// `ṗ2 = β/V2 (−Q2 + A2 ṡ + G_in (p1 − p2))`,
    /// `Q1` the net flow into chamber 1, `Q2` the net flow out of chamber 2,
    /// at chamber pressures `p1`, `p2` [Pa absolute], piston position `s`
    /// [m] and speed `ṡ` [m/s]. The pressures count from the vapour floor
    /// ([`VAPOUR_PRESSURE`]) up, and a chamber at the floor cannot lose more
    /// pressure: its net compressing flow is held at zero or above.
    #[inline]
    pub fn pressure_rates(&self, p1: f64, p2: f64, s: f64, s_dot: f64, q1: f64, q2: f64) -> ChamberRates {
        let (v1, v2) = self.volumes(s);
        let leakage = self.internal_leakage * (p1.max(VAPOUR_PRESSURE) - p2.max(VAPOUR_PRESSURE));
        let mut n1 = q1 - self.cap_area * s_dot - leakage;
        let mut n2 = -q2 + self.rod_area * s_dot + leakage;
        if p1 <= VAPOUR_PRESSURE && n1 < 0.0 {
            n1 = 0.0;
        }
        if p2 <= VAPOUR_PRESSURE && n2 < 0.0 {
            n2 = 0.0;
        }
        // β/V_k as one division: β/(V1 V2) times the other volume
        let inv = self.bulk_modulus / (v1 * v2);
        ChamberRates { pressure_rates: [inv * v2 * n1, inv * v1 * n2], compressing_flows: [n1, n2], leakage }
    }

    /// Hydraulic stiffness `k_h = β (A1²/V1 + A2²/V2)` [N/m].
    #[inline]
    pub fn hydraulic_stiffness(&self, s: f64) -> f64 {
        let (v1, v2) = self.volumes(s);
        self.bulk_modulus * (self.cap_area.powi(2) / v1 + self.rod_area.powi(2) / v2)
    }

    /// End-stop force on the piston [N]: a stiff spring-damper once `s`
    /// leaves `[0, stroke]`, which only pushes back into the stroke (it never
    /// pulls, so the piston does not stick to a stop).
    #[inline]
    pub fn end_stop_force(&self, s: f64, s_dot: f64) -> f64 {
        if s < 0.0 {
            (-self.end_stop_stiffness * s - self.end_stop_damping * s_dot).max(0.0)
        } else if s > self.stroke {
            (-self.end_stop_stiffness * (s - self.stroke) - self.end_stop_damping * s_dot).min(0.0)
        } else {
            0.0
        }
    }
}
