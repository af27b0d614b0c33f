//! The supply (docs/model.md §6.5): constant pressure with relief, or a pump
//! charging an accumulator.

use crate::error::{ParameterError, non_negative, positive};

/// Pressure-compensated pump charging an accumulator (optional supply dynamics).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Accumulator {
    /// hydraulic capacitance of accumulator and lines [m³/Pa]
    pub capacitance: f64,
    /// pump flow limit [m³/s]
    pub pump_max_flow: f64,
    /// the pump delivers its full flow below `ps` and none above `ps + band` [Pa]
    pub regulation_band: f64,
}

/// Constant-pressure supply with relief (`ps`), optionally with an
/// accumulator and pump flow limit, in which case the supply pressure is a
/// state (docs/model.md §6.5).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Supply {
    /// supply pressure ps [Pa absolute]
    pub pressure: f64,
    /// tank pressure pT [Pa absolute]
    pub tank_pressure: f64,
    pub accumulator: Option<Accumulator>,
}

impl Supply {
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("supply_pressure", self.pressure)?;
        non_negative("tank_pressure", self.tank_pressure)?;
        if self.tank_pressure >= self.pressure {
            return Err(ParameterError::new(
                "supply_pressure",
                self.pressure,
                format!("must exceed tank_pressure = {}", self.tank_pressure),
            ));
        }
        if let Some(a) = self.accumulator {
            positive("accumulator.capacitance", a.capacitance)?;
            positive("accumulator.pump_max_flow", a.pump_max_flow)?;
            positive("accumulator.regulation_band", a.regulation_band)?;
        }
        Ok(())
    }

    /// Pump flow at supply pressure `ps` [m³/s] (accumulator model only).
    #[inline]
    pub fn pump_flow(&self, ps: f64) -> f64 {
        match self.accumulator {
            None => 0.0,
            Some(a) => a.pump_max_flow * ((self.pressure + a.regulation_band - ps) / a.regulation_band).clamp(0.0, 1.0),
        }
    }
}
