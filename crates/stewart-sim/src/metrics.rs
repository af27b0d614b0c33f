//! Metrics of a run, accumulated record by record.
//!
//! [`Accumulator`] takes the records as they are made, so a run's metrics
//! need none of its records in memory: its state is a few sums and peaks
//! and, for the settling time, two stacks of candidates (below).

use crate::simulate::{Record, Run};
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
    /// the errors as the controller estimates them (`Record::estimated_*`):
    /// with a kinematic model error they differ from the true ones above
    pub rms_estimated_position_error_m: f64,
    pub max_estimated_position_error_m: f64,
    pub rms_estimated_orientation_error_rad: f64,
    pub max_estimated_orientation_error_rad: f64,
    pub rms_estimated_position_error_after_transient_m: f64,
    pub max_estimated_position_error_after_transient_m: f64,
    pub rms_estimated_orientation_error_after_transient_rad: f64,
    pub max_estimated_orientation_error_after_transient_rad: f64,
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
    /// time during which the controller saturated [s]: the intervals from
    /// each saturated record to the next (at most `duration_s`)
    pub saturated_time_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    /// share of the loop's wall time spent in RK4 plant steps
    pub plant_time_fraction: f64,
    pub duration_s: f64,
    /// integration steps taken (the accepted ones of an adaptive run)
    pub steps: u64,
    /// steps the adaptive integrator rejected (0 for RK4)
    pub rejected_steps: u64,
    /// evaluations of the plant's rates, the records' included
    pub derivative_evaluations: u64,
    /// samples per second as realised: the asked rate rounded to whole RK4 steps
    pub record_rate_hz: f64,
    /// controller updates per second as realised (rounded to whole RK4
    /// steps); null for a law evaluated at every RK4 stage
    pub control_rate_hz: Option<f64>,
}

/// The band of the settling time: 5 % of the peak.
const SETTLING_BAND: f64 = 0.05;

/// Sum of squares, count and peak of a non-negative series.
#[derive(Clone, Copy, Debug)]
struct Moments {
    /// `Σ x²`, summed in sample order (as `Iterator::sum` does, from −0)
    squares: f64,
    count: u64,
    /// `max(0, x…)` as `f64::max` folds it (NaN samples ignored)
    peak: f64,
}

impl Moments {
    const EMPTY: Self = Self { squares: -0.0, count: 0, peak: 0.0 };

    fn push(&mut self, x: f64) {
        self.squares += x * x;
        self.count += 1;
        self.peak = self.peak.max(x);
    }

    fn rms(&self) -> f64 {
        if self.count == 0 { 0.0 } else { (self.squares / self.count as f64).sqrt() }
    }

    /// `(rms, peak)`, NaN when no sample was pushed (a window the run never reached)
    fn window(&self) -> (f64, f64) {
        if self.count == 0 { (f64::NAN, f64::NAN) } else { (self.rms(), self.peak) }
    }
}

/// The settling time of one error series, exactly, online: the earliest
/// sample time after which the error stays within 5 % of its final peak.
///
/// The answer is the time of the sample after the last one above the band.
/// Only a sample greater than every later one can be that one, and only if
/// it exceeds 5 % of the peak so far (the peak only grows). `candidates`
/// holds those samples, as (error, time of the next sample), strictly
/// decreasing in error from the bottom. Its length is at most the number of
/// samples whose error exceeds both 5 % of the peak before them and every
/// later error (16 B each): one per sample in the worst case (an error
/// decaying slowly and monotonically from its peak), a few in a tracking
/// run whose error oscillates.
#[derive(Clone, Debug, Default)]
pub struct Settling {
    candidates: Vec<(f64, f64)>,
    /// the latest sample, whose next time is not known yet
    last: Option<(f64, f64)>,
    first_time: Option<f64>,
    peak: f64,
    /// the largest number of candidates held at once
    most: usize,
}

impl Settling {
    /// Take the next sample, at `time` with error `e`.
    pub fn push(&mut self, time: f64, e: f64) {
        self.first_time.get_or_insert(time);
        self.peak = self.peak.max(e);
        let band = SETTLING_BAND * self.peak;
        if let Some((previous, _)) = self.last.take() {
            // NaN is never above the band, so never a candidate
            if previous > band {
                self.candidates.push((previous, time));
            }
        }
        // a later sample at least as large, or the grown band, rules a candidate out
        while self.candidates.last().is_some_and(|&(c, _)| c <= e || c <= band) {
            self.candidates.pop();
        }
        self.most = self.most.max(self.candidates.len());
        self.last = Some((e, time));
    }

    /// The settling time: `None` when the last sample is above the band,
    /// the first sample's time when no sample is (or the peak is 0).
    pub fn time(&self) -> Option<f64> {
        let band = SETTLING_BAND * self.peak;
        if self.peak == 0.0 {
            return self.first_time;
        }
        if self.last.is_some_and(|(e, _)| e > band) {
            return None;
        }
        match self.candidates.iter().rev().find(|&&(c, _)| c > band) {
            Some(&(_, next)) => Some(next),
            None => self.first_time,
        }
    }

    /// The largest number of candidates held so far (its memory is 16 B each).
    pub fn most_candidates(&self) -> usize {
        self.most
    }
}

/// The metrics of a run, fed one record at a time in the order of the run;
/// [`Accumulator::finish`] gives exactly what the same computation over all
/// records at once gives.
#[derive(Clone, Debug)]
pub struct Accumulator {
    transient: f64,
    position: Moments,
    orientation: Moments,
    position_after: Moments,
    orientation_after: Moments,
    /// the estimated errors: position, orientation, and after the transient
    estimated: [Moments; 4],
    after: bool,
    position_settling: Settling,
    orientation_settling: Settling,
    peak_current: f64,
    peak_leg_force: f64,
    peak_flow: f64,
    peak_power: f64,
    power: f64,
    records: u64,
    /// time from a saturated record to the next, summed [s]
    saturated_time: f64,
    /// the last record's time and whether it was saturated
    previous: Option<(f64, bool)>,
}

impl Accumulator {
    /// `transient`: start of the after-transient window [s].
    pub fn new(transient: f64) -> Self {
        Self {
            transient,
            position: Moments::EMPTY,
            orientation: Moments::EMPTY,
            position_after: Moments::EMPTY,
            orientation_after: Moments::EMPTY,
            estimated: [Moments::EMPTY; 4],
            after: false,
            position_settling: Settling::default(),
            orientation_settling: Settling::default(),
            peak_current: 0.0,
            peak_leg_force: 0.0,
            peak_flow: 0.0,
            peak_power: 0.0,
            power: -0.0,
            records: 0,
            saturated_time: 0.0,
            previous: None,
        }
    }

    /// Take the next record.
    pub fn push(&mut self, r: &Record) {
        let ep = r.position_error.norm();
        let eo = r.orientation_error.norm();
        self.position.push(ep);
        self.orientation.push(eo);
        // the window starts at the first sample at or after `transient`
        self.after |= r.time >= self.transient;
        let (ep_est, eo_est) = (r.estimated_position_error.norm(), r.estimated_orientation_error.norm());
        self.estimated[0].push(ep_est);
        self.estimated[1].push(eo_est);
        if self.after {
            self.position_after.push(ep);
            self.orientation_after.push(eo);
            self.estimated[2].push(ep_est);
            self.estimated[3].push(eo_est);
        }
        self.position_settling.push(r.time, ep);
        self.orientation_settling.push(r.time, eo);
        self.peak_current = r.currents.iter().fold(self.peak_current, |m, c| m.max(c.abs()));
        self.peak_leg_force = r.leg_forces.iter().fold(self.peak_leg_force, |m, f| m.max(f.abs()));
        self.peak_flow = self.peak_flow.max(r.supply_flow.abs());
        self.peak_power = self.peak_power.max(r.power.abs());
        self.power += r.power;
        self.records += 1;
        // a record's flag holds until the next record: the last one spans no time
        if let Some((t, true)) = self.previous {
            self.saturated_time += r.time - t;
        }
        self.previous = Some((r.time, r.saturated));
    }

    /// The largest number of settling-time candidates held at once, for
    /// the position and the orientation error.
    pub fn most_settling_candidates(&self) -> [usize; 2] {
        [self.position_settling.most_candidates(), self.orientation_settling.most_candidates()]
    }

    /// The metrics of `run`, whose records were pushed.
    pub fn finish(&self, run: &Run) -> Metrics {
        let settling = match (self.position_settling.time(), self.orientation_settling.time()) {
            (Some(a), Some(b)) => Some(a.max(b)),
            _ => None,
        };
        let mean_power = if self.records == 0 { 0.0 } else { self.power / self.records as f64 };
        let (rms_pa, max_pa) = self.position_after.window();
        let (rms_oa, max_oa) = self.orientation_after.window();
        let [est_p, est_o, est_pa, est_oa] = &self.estimated;
        let ((rms_est_pa, max_est_pa), (rms_est_oa, max_est_oa)) = (est_pa.window(), est_oa.window());
        Metrics {
            rms_position_error_m: self.position.rms(),
            max_position_error_m: self.position.peak,
            rms_orientation_error_rad: self.orientation.rms(),
            max_orientation_error_rad: self.orientation.peak,
            transient_s: self.transient,
            rms_position_error_after_transient_m: rms_pa,
            max_position_error_after_transient_m: max_pa,
            rms_orientation_error_after_transient_rad: rms_oa,
            max_orientation_error_after_transient_rad: max_oa,
            rms_estimated_position_error_m: est_p.rms(),
            max_estimated_position_error_m: est_p.peak,
            rms_estimated_orientation_error_rad: est_o.rms(),
            max_estimated_orientation_error_rad: est_o.peak,
            rms_estimated_position_error_after_transient_m: rms_est_pa,
            max_estimated_position_error_after_transient_m: max_est_pa,
            rms_estimated_orientation_error_after_transient_rad: rms_est_oa,
            max_estimated_orientation_error_after_transient_rad: max_est_oa,
            settling_time_s: settling,
            peak_current_a: self.peak_current,
            peak_leg_force_n: self.peak_leg_force,
            peak_supply_flow_m3s: self.peak_flow,
            peak_supply_flow_lpm: self.peak_flow * 60e3,
            peak_power_w: self.peak_power,
            mean_power_w: mean_power,
            energy_j: run.energy_in,
            saturated_time_s: self.saturated_time,
            wall_time_s: run.wall_time,
            real_time_factor: if run.wall_time > 0.0 { run.duration / run.wall_time } else { f64::INFINITY },
            plant_time_fraction: if run.wall_time > 0.0 { run.plant_time / run.wall_time } else { 0.0 },
            duration_s: run.duration,
            steps: run.steps,
            rejected_steps: run.rejected_steps,
            derivative_evaluations: run.evaluations,
            record_rate_hz: run.record_rate,
            control_rate_hz: run.control_rate,
        }
    }
}

/// The earliest sample time after which `e` stays within `fraction` of its peak.
pub fn settling_time(times: &[f64], e: &[f64], fraction: f64) -> Option<f64> {
    let peak = e.iter().copied().fold(0.0, f64::max);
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
    /// The metrics of a run that kept its records (an [`Accumulator`] fed
    /// with them).
    pub fn of(run: &Run, transient: f64) -> Self {
        let mut acc = Accumulator::new(transient);
        for r in &run.records {
            acc.push(r);
        }
        acc.finish(run)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn online(t: &[f64], e: &[f64]) -> Option<f64> {
        let mut s = Settling::default();
        for (&t, &e) in t.iter().zip(e) {
            s.push(t, e);
        }
        s.time()
    }

    #[test]
    fn settling_by_hand() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        for (e, want) in [
            ([1.0, 0.5, 0.04, 0.06, 0.01], Some(0.4)),
            ([1.0, 0.04, 0.03, 0.02, 0.01], Some(0.1)),
            ([0.0, 0.0, 0.0, 0.0, 1.0], None),
            ([0.0; 5], Some(0.0)),
            ([0.01, 0.2, 1.0, 0.03, 0.04], Some(0.3)),
            ([f64::NAN, 1.0, 0.5, f64::NAN, 0.01], Some(0.3)),
            ([1.0, f64::INFINITY, 0.5, 0.2, 0.01], Some(0.0)),
        ] {
            assert_eq!(settling_time(&t, &e, 0.05), want, "{e:?}");
            assert_eq!(online(&t, &e), want, "{e:?}");
        }
    }

    #[test]
    fn online_settling_matches_the_batch_rule_on_random_series() {
        let mut rng = stewart_core::control::SplitMix64(7);
        for case in 0..2000 {
            let n = 1 + case % 40;
            let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.5).collect();
            // values on a coarse grid so that ties and band edges occur
            let e: Vec<f64> = (0..n).map(|_| (rng.uniform() * 40.0).floor() / 2.0 * rng.uniform().round()).collect();
            assert_eq!(online(&t, &e), settling_time(&t, &e, SETTLING_BAND), "{e:?}");
        }
    }
}
