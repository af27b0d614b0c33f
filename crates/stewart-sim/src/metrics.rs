//! Metrics of a run.

use crate::simulate::Run;
use serde::Serialize;

/// Summary of a run. Keys are those of `stewart simulate --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    pub rms_position_error_m: f64,
    pub max_position_error_m: f64,
    pub rms_orientation_error_rad: f64,
    pub max_orientation_error_rad: f64,
    /// start of the after-transient window [s]; the four `after_transient`
    /// figures are NaN (JSON `null`) when the run is shorter
    pub transient_s: f64,
    pub rms_position_error_after_transient_m: f64,
    pub max_position_error_after_transient_m: f64,
    pub rms_orientation_error_after_transient_rad: f64,
    pub max_orientation_error_after_transient_rad: f64,
    /// earliest time after which the position error stays within 5 % of its
    /// peak and the orientation error within 5 % of its peak (docs/model.md §8);
    /// null when the errors never settle
    pub settling_time_s: Option<f64>,
    pub peak_current_a: f64,
    /// net axial leg force after friction [N]
    pub peak_leg_force_n: f64,
    pub peak_supply_flow_m3s: f64,
    pub peak_supply_flow_lpm: f64,
    pub peak_power_w: f64,
    pub mean_power_w: f64,
    /// hydraulic energy delivered at the valve ports [J]
    pub energy_j: f64,
    /// time during which the controller saturated [s]
    pub saturated_time_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    /// share of the loop's wall time spent in RK4 plant steps
    pub plant_time_fraction: f64,
    pub duration_s: f64,
    pub steps: u64,
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() { 0.0 } else { (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt() }
}

fn max(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, f64::max)
}

/// A statistic of the after-transient window; NaN (JSON `null`) when the
/// run ends before the window starts.
fn window(v: &[f64], f: impl Fn(&[f64]) -> f64) -> f64 {
    if v.is_empty() { f64::NAN } else { f(v) }
}

/// The earliest sample time after which `e` stays within `fraction` of its peak.
pub fn settling_time(times: &[f64], e: &[f64], fraction: f64) -> Option<f64> {
    let peak = max(e.iter().copied());
    if peak == 0.0 {
        return times.first().copied();
    }
    let band = fraction * peak;
    // the last sample outside the band; settled from the next one on
    match e.iter().rposition(|x| *x > band) {
        None => times.first().copied(),
        Some(k) if k + 1 < times.len() => Some(times[k + 1]),
        Some(_) => None,
    }
}

impl Metrics {
    pub fn of(run: &Run, transient: f64) -> Self {
        let r = &run.records;
        let times: Vec<f64> = r.iter().map(|x| x.time).collect();
        let ep: Vec<f64> = r.iter().map(|x| x.position_error.norm()).collect();
        let eo: Vec<f64> = r.iter().map(|x| x.orientation_error.norm()).collect();
        let after = r.iter().position(|x| x.time >= transient).unwrap_or(r.len());
        let settling = match (settling_time(&times, &ep, 0.05), settling_time(&times, &eo, 0.05)) {
            (Some(a), Some(b)) => Some(a.max(b)),
            _ => None,
        };
        let dt_rec = if r.len() > 1 { r[1].time - r[0].time } else { 0.0 };
        let peak_flow = max(r.iter().map(|x| x.supply_flow.abs()));
        let mean_power = if r.is_empty() { 0.0 } else { r.iter().map(|x| x.power).sum::<f64>() / r.len() as f64 };
        Self {
            rms_position_error_m: rms(&ep),
            max_position_error_m: max(ep.iter().copied()),
            rms_orientation_error_rad: rms(&eo),
            max_orientation_error_rad: max(eo.iter().copied()),
            transient_s: transient,
            rms_position_error_after_transient_m: window(&ep[after..], rms),
            max_position_error_after_transient_m: window(&ep[after..], |v| max(v.iter().copied())),
            rms_orientation_error_after_transient_rad: window(&eo[after..], rms),
            max_orientation_error_after_transient_rad: window(&eo[after..], |v| max(v.iter().copied())),
            settling_time_s: settling,
            peak_current_a: max(r.iter().flat_map(|x| x.currents.iter().map(|c| c.abs()))),
            peak_leg_force_n: max(r.iter().flat_map(|x| x.leg_forces.iter().map(|c| c.abs()))),
            peak_supply_flow_m3s: peak_flow,
            peak_supply_flow_lpm: peak_flow * 60e3,
            peak_power_w: max(r.iter().map(|x| x.power.abs())),
            mean_power_w: mean_power,
            energy_j: run.energy_in,
            saturated_time_s: r.iter().filter(|x| x.saturated).count() as f64 * dt_rec,
            wall_time_s: run.wall_time,
            real_time_factor: if run.wall_time > 0.0 { run.duration / run.wall_time } else { f64::INFINITY },
            plant_time_fraction: if run.wall_time > 0.0 { run.plant_time / run.wall_time } else { 0.0 },
            duration_s: run.duration,
            steps: run.steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_by_hand() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        assert_eq!(settling_time(&t, &[1.0, 0.5, 0.04, 0.06, 0.01], 0.05), Some(0.4));
        assert_eq!(settling_time(&t, &[1.0, 0.04, 0.03, 0.02, 0.01], 0.05), Some(0.1));
        assert_eq!(settling_time(&t, &[0.0, 0.0, 0.0, 0.0, 1.0], 0.05), None);
    }
}
