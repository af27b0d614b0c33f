//! Classical fixed-step fourth-order Runge–Kutta, and the plant's step.

use stewart_core::hydraulics::VAPOUR_PRESSURE;
use stewart_core::plant::{Input, Plant, StageRate, State, StateRate, stage_rate};

/// One classical RK4 step of `ẋ = f(x)` on a fixed-size array.
#[inline]
pub fn rk4<const N: usize>(x: &[f64; N], dt: f64, mut f: impl FnMut(&[f64; N]) -> [f64; N]) -> [f64; N] {
    let axpy = |a: &[f64; N], h: f64, k: &[f64; N]| -> [f64; N] { std::array::from_fn(|i| a[i] + h * k[i]) };
    let k1 = f(x);
    let k2 = f(&axpy(x, 0.5 * dt, &k1));
    let k3 = f(&axpy(x, 0.5 * dt, &k2));
    let k4 = f(&axpy(x, dt, &k3));
    std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// One classical RK4 step of the plant's state under `rate(τ, stage)`, `τ`
/// the stage's time offset (0, h/2, h/2, h). Stages renormalise the
/// quaternion; after the step, chamber pressures are kept at or above the
/// vapour floor.
#[inline]
pub fn rk4_state(state: &State, dt: f64, mut rate: impl FnMut(f64, &State) -> StateRate) -> State {
    let k1 = rate(0.0, state);
    let k2 = rate(0.5 * dt, &state.advanced(&k1, 0.5 * dt));
    let k3 = rate(0.5 * dt, &state.advanced(&k2, 0.5 * dt));
    let k4 = rate(dt, &state.advanced(&k3, dt));
    let mut s = state.advanced(&StateRate::rk4_mean(&k1, &k2, &k3, &k4), dt);
    for p in s.pressures.iter_mut().flatten() {
        *p = p.max(VAPOUR_PRESSURE);
    }
    s
}

/// One RK4 step of the plant under a held input: [`rk4_state`] on the
/// integrated rates alone ([`stage_rate`]), advancing only the quantities
/// this plant integrates. The same arithmetic as `rk4_state` with
/// [`derivative`](stewart_core::plant::derivative()), so the same state to
/// the bit.
#[inline]
pub fn step(plant: &Plant, state: &State, input: &Input, dt: f64) -> State {
    let used = plant.optional_states();
    let rate = |s: &State| stage_rate(plant, s, input);
    // one state for the three stages and the result: each sets only the integrated fields
    let mut s = *state;
    let k1 = rate(state);
    s.set_advanced_stage(state, &k1, 0.5 * dt, used);
    let k2 = rate(&s);
    s.set_advanced_stage(state, &k2, 0.5 * dt, used);
    let k3 = rate(&s);
    s.set_advanced_stage(state, &k3, dt, used);
    let k4 = rate(&s);
    s.set_advanced_stage(state, &StageRate::rk4_mean(&k1, &k2, &k3, &k4, used), dt, used);
    for p in s.pressures.iter_mut().flatten() {
        *p = p.max(VAPOUR_PRESSURE);
    }
    s
}

/// One recorded sample of an open-loop run.
#[derive(Clone, Copy, Debug)]
pub struct OpenLoopSample {
    /// time [s]
    pub time: f64,
    pub state: State,
    /// the valve commands applied over the step that starts here
    pub input: Input,
}

/// Integrate the plant from `initial` for `duration` [s] at step `dt` [s]
/// under `commands(t)` (held over each step), recording every
/// `record_every` steps (and the final state).
pub fn run_open_loop(
    plant: &Plant,
    initial: State,
    mut commands: impl FnMut(f64) -> Input,
    dt: f64,
    duration: f64,
    record_every: usize,
) -> Vec<OpenLoopSample> {
    let steps = (duration / dt).round() as usize;
    let record_every = record_every.max(1);
    // reserve a bounded number: a long run grows the vector as it goes
    let mut out = Vec::with_capacity((steps / record_every + 2).min(4096));
    let mut state = initial;
    for k in 0..steps {
        let t = k as f64 * dt;
        let input = commands(t);
        if k % record_every == 0 {
            out.push(OpenLoopSample { time: t, state, input });
        }
        state = step(plant, &state, &input, dt);
    }
    let t = steps as f64 * dt;
    out.push(OpenLoopSample { time: t, state, input: commands(t) });
    out
}
