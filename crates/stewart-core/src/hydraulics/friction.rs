//! Leg friction ([D&P] eq. 6–8, Fig. 6; docs/model.md §7).
//!
//! Viscous + Coulomb + breakaway, asymmetric between extension and
//! retraction; the values are magnitudes and the force always opposes the
//! leg speed. The default is the regularised Stribeck curve
//!
//! ```text
//! F(l̇) = b l̇ + (Fc + (Fs − Fc) e^(−(l̇/v_s)²)) tanh(l̇ / v_ε)
//! ```
//!
//! with `v_ε = 1 mm/s` and `v_s = 10 mm/s`. Its slope at rest, `Fs/v_ε`, over
//! a leg's share of the moving mass stays inside RK4's stability bound at
//! `dt = 1e-4 s` (see [`Friction::max_stable_dt`]). A LuGre bristle model per
//! leg is offered for true stick–slip; its bristle deflections are plant
//! state.

use crate::error::{ParameterError, non_negative, positive};

/// Friction parameters on one side of motion (magnitudes).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrictionSide {
    /// viscous coefficient b [N s/m]
    pub viscous: f64,
    /// Coulomb force Fc [N]
    pub coulomb: f64,
    /// static (breakaway) force Fs ≥ Fc [N]
    pub breakaway: f64,
}

/// How friction is modelled.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FrictionModel {
    /// the regularised Stribeck curve (default)
    Stribeck,
    /// LuGre: bristle stiffness σ0 [N/m] and bristle damping σ1 [N s/m]
    LuGre { stiffness: f64, damping: f64 },
}

/// Friction of one leg (the same for all six).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Friction {
    pub extension: FrictionSide,
    pub retraction: FrictionSide,
    /// Stribeck speed v_s [m/s]
    pub stribeck_speed: f64,
    /// regularisation speed v_ε of the tanh [m/s]
    pub regularisation_speed: f64,
    pub model: FrictionModel,
}

impl Default for Friction {
    /// [D&P] Fig. 6 values, docs/model.md §7.
    fn default() -> Self {
        Self {
            extension: FrictionSide { viscous: 760.0, coulomb: 71.0, breakaway: 245.0 },
            retraction: FrictionSide { viscous: 945.59, coulomb: 16.5, breakaway: 210.0 },
            stribeck_speed: 0.010,
            regularisation_speed: 0.001,
            model: FrictionModel::Stribeck,
        }
    }
}

impl Friction {
    /// No friction at all.
    pub fn none() -> Self {
        let zero = FrictionSide { viscous: 0.0, coulomb: 0.0, breakaway: 0.0 };
        Self { extension: zero, retraction: zero, ..Self::default() }
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        for (side, s) in [("extension", &self.extension), ("retraction", &self.retraction)] {
            non_negative(&format!("friction.{side}.viscous"), s.viscous)?;
            non_negative(&format!("friction.{side}.coulomb"), s.coulomb)?;
            non_negative(&format!("friction.{side}.breakaway"), s.breakaway)?;
            if s.breakaway < s.coulomb {
                return Err(ParameterError::new(
                    format!("friction.{side}.breakaway"),
                    s.breakaway,
                    format!("must be >= the Coulomb force {}", s.coulomb),
                ));
            }
        }
        positive("friction.stribeck_speed", self.stribeck_speed)?;
        positive("friction.regularisation_speed", self.regularisation_speed)?;
        if let FrictionModel::LuGre { stiffness, damping } = self.model {
            positive("friction.lugre.stiffness", stiffness)?;
            non_negative("friction.lugre.damping", damping)?;
        }
        Ok(())
    }

    #[inline]
    fn side(&self, speed: f64) -> &FrictionSide {
        if speed >= 0.0 { &self.extension } else { &self.retraction }
    }

    /// `Fc + (Fs − Fc) e^(−(v/v_s)²)` on the side of `speed` [N]: the
    /// steady-state sliding force without its viscous part.
    #[inline]
    pub fn stribeck_level(&self, speed: f64) -> f64 {
        let s = self.side(speed);
        let r = speed / self.stribeck_speed;
        // beyond 7 Stribeck speeds e^(−r²) < 1e-21: skip the exponential
        if r.abs() > 7.0 { s.coulomb } else { s.coulomb + (s.breakaway - s.coulomb) * (-r * r).exp() }
    }

    /// The regularised Stribeck friction force at leg speed `speed` [N],
    /// signed like the speed (subtract it from the piston force).
    #[inline]
    pub fn force(&self, speed: f64) -> f64 {
        let a = speed.abs();
        // sliding well past both speeds (the usual case): tanh is ±1 and the
        // Stribeck term gone, as below, without the two divisions; the margins
        // (20 > 19.5, 7.5 > 7) keep rounding of the quotients out of the test
        if a > 20.0 * self.regularisation_speed && a > 7.5 * self.stribeck_speed {
            let s = self.side(speed);
            return s.viscous * speed + s.coulomb * 1.0_f64.copysign(speed);
        }
        let x = speed / self.regularisation_speed;
        // tanh(x) rounds to ±1 in f64 beyond |x| = 19.1
        let t = if x.abs() > 19.5 { x.signum() } else { x.tanh() };
        self.side(speed).viscous * speed + self.stribeck_level(speed) * t
    }

    /// LuGre: `(force, ż)` for bristle deflection `z` [m] at `speed`:
    /// `ż = v − σ0 |v| z / g(v)`, `F = σ0 z + σ1 ż + b v` with `g` the Stribeck level.
    #[inline]
    pub fn lugre(&self, speed: f64, z: f64) -> (f64, f64) {
        let (stiffness, damping) = match self.model {
            FrictionModel::LuGre { stiffness, damping } => (stiffness, damping),
            FrictionModel::Stribeck => return (self.force(speed), 0.0),
        };
        let g = self.stribeck_level(speed).max(1e-9);
        let z_dot = speed - stiffness * speed.abs() * z / g;
        (stiffness * z + damping * z_dot + self.side(speed).viscous * speed, z_dot)
    }

    /// Largest `dt` at which the curve's slope at rest keeps a leg carrying
    /// `mass` [kg] inside RK4's real-axis stability bound (|λ dt| ≤ 2.78).
    pub fn max_stable_dt(&self, mass: f64) -> f64 {
        let slope = self.extension.viscous.max(self.retraction.viscous)
            + self.extension.breakaway.max(self.retraction.breakaway) / self.regularisation_speed;
        let slope = match self.model {
            FrictionModel::Stribeck => slope,
            FrictionModel::LuGre { damping, .. } => slope.max(damping),
        };
        if slope > 0.0 { 2.78 * mass / slope } else { f64::INFINITY }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opposes_motion_with_paper_values() {
        let f = Friction::default();
        // well past the regularisation and Stribeck speeds: b v + Fc
        let v = 0.2;
        assert!((f.force(v) - (760.0 * v + 71.0)).abs() < 1e-6);
        assert!((f.force(-v) - (945.59 * -v - 16.5)).abs() < 1e-6);
        // near rest, the breakaway level on each side
        let v = 0.005;
        let want = 760.0 * v + (71.0 + 174.0 * (-0.25f64).exp()) * 5f64.tanh();
        assert!((f.force(v) - want).abs() < 1e-9);
        assert_eq!(f.force(0.0), 0.0);
        assert!(f.force(-1e-4) < 0.0 && f.force(1e-4) > 0.0);
    }

    #[test]
    fn the_sliding_shortcut_is_the_curve_to_the_bit() {
        // the curve with both divisions, as `force` computes it near rest
        let curve = |f: &Friction, v: f64| {
            let x = v / f.regularisation_speed;
            let t = if x.abs() > 19.5 { x.signum() } else { x.tanh() };
            f.side(v).viscous * v + f.stribeck_level(v) * t
        };
        let coulomb_free =
            Friction { extension: FrictionSide { viscous: 0.0, coulomb: 0.0, breakaway: 50.0 }, ..Friction::default() };
        for f in [Friction::default(), Friction::none(), coulomb_free] {
            // across both thresholds and far beyond them, both signs
            for k in 0..20_000 {
                let v = 1e-4 * 1.0007_f64.powi(k);
                for v in [v, -v] {
                    assert_eq!(f.force(v).to_bits(), curve(&f, v).to_bits(), "{v}");
                }
            }
        }
    }

    #[test]
    fn stable_at_paper_step() {
        // a leg's share of the 300 kg platform
        assert!(Friction::default().max_stable_dt(50.0) > 1e-4);
    }

    #[test]
    fn lugre_steady_state_is_stribeck() {
        let f = Friction { model: FrictionModel::LuGre { stiffness: 1e5, damping: 300.0 }, ..Friction::default() };
        let v = 0.05;
        let z_ss = f.stribeck_level(v) / 1e5;
        let (force, z_dot) = f.lugre(v, z_ss);
        assert!(z_dot.abs() < 1e-12);
        assert!((force - (760.0 * v + f.stribeck_level(v))).abs() < 1e-9);
    }

    #[test]
    fn rejects_bad_values() {
        let mut f = Friction::default();
        f.extension.breakaway = 10.0;
        assert_eq!(f.validate().unwrap_err().field, "friction.extension.breakaway");
        let mut f = Friction::default();
        f.retraction.viscous = -1.0;
        assert_eq!(f.validate().unwrap_err().field, "friction.retraction.viscous");
        let f = Friction { regularisation_speed: 0.0, ..Friction::default() };
        assert!(f.validate().is_err());
    }
}
