//! Hydraulics of a leg: the single-rod cylinder (docs/model.md §6.1, [D&P] eq. 9), the
//! four-orifice bridge (§6.2, [D&P] eq. 10–12) driven by a servovalve
//! current or a proportional-valve voltage with dead band (§6.3, [Bose]
//! eq. 10, 17), the supply (§6.5) and the ideal actuator that the
//! controller models (§6.4, [D&P] eq. 13, 17–20), and the seal friction of
//! the leg (§7, [D&P] eq. 6–8).
//!
//! Pressures are absolute [Pa]. Flows are signed [m³/s].

pub mod cylinder;
pub mod friction;
pub mod ideal;
pub mod supply;
pub mod valve;

pub use cylinder::{ChamberRates, Cylinder, END_STOP_DAMPING, END_STOP_STIFFNESS, RK4_REAL_STABILITY, VAPOUR_PRESSURE};
pub use friction::{Friction, FrictionModel, FrictionSide};
pub use ideal::IdealActuator;
pub use supply::{Accumulator, Supply};
pub use valve::{
    BridgeFlows, LPM_PER_SQRT_BAR, ProportionalValve, ServoValve, SpoolDynamics, Valve, bridge_flows, max_stable_dt,
    orifice_flow, orifice_slope,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orifice_is_sqrt_above_transition_and_linear_below() {
        let k = 2e-7;
        assert!((orifice_flow(k, 4e5, 0.5e5) - k * 4e5f64.sqrt()).abs() < 1e-15);
        assert!((orifice_flow(k, -4e5, 0.5e5) + k * 4e5f64.sqrt()).abs() < 1e-15);
        assert!((orifice_flow(k, 1e4, 0.5e5) - k * 1e4 / 0.5e5f64.sqrt()).abs() < 1e-18);
        // continuous at the transition
        let p = 0.5e5;
        assert!((orifice_flow(k, p * (1.0 + 1e-12), p) - orifice_flow(k, p * (1.0 - 1e-12), p)).abs() < 1e-15);
    }

    #[test]
    fn chamber_slopes_match_central_differences_of_the_bridge_flows() {
        let s = Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None };
        for v in [Valve::Servo(ServoValve::davliakos2008()), Valve::Proportional(ProportionalValve::bose())] {
            let r = v.rated_command();
            // both sides of the laminar band, and chambers near supply and tank
            for (p1, p2) in [(30e5, 45e5), (69.8e5, 1.2e5), (1.3e5, 69.9e5), (35e5, 35e5)] {
                for c in [-r, -0.3 * r, 0.0, 0.01 * r, r] {
                    let g = v.chamber_slopes(c, p1, p2, &s, s.pressure);
                    let d = 10.0;
                    let f = |a: f64, b: f64| v.flows(c, a, b, &s, s.pressure);
                    let g1 = -(f(p1 + d, p2).cap_in - f(p1 - d, p2).cap_in) / (2.0 * d);
                    let g2 = (f(p1, p2 + d).rod_out - f(p1, p2 - d).rod_out) / (2.0 * d);
                    assert!(g[0] >= 0.0 && g[1] >= 0.0);
                    assert!((g[0] - g1).abs() <= 1e-6 * g1.abs(), "{c} {p1} {p2}: {} vs {g1}", g[0]);
                    assert!((g[1] - g2).abs() <= 1e-6 * g2.abs(), "{c} {p1} {p2}: {} vs {g2}", g[1]);
                    // Q1 does not depend on p2, nor Q2 on p1
                    assert_eq!(f(p1, p2 + d).cap_in, f(p1, p2).cap_in);
                    assert_eq!(f(p1 + d, p2).rod_out, f(p1, p2).rod_out);
                }
            }
        }
    }

    #[test]
    fn valve_mirror_symmetry() {
        let v = Valve::Servo(ServoValve::davliakos2008());
        let s = Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None };
        let (p1, p2) = (30e5, 45e5);
        for i in [0.005, 0.02, 0.04] {
            let a = v.flows(i, p1, p2, &s, s.pressure);
            // mirror: swap the chambers and the current sign
            let b = v.flows(-i, p2, p1, &s, s.pressure);
            assert!((a.cap_in + b.rod_out).abs() < 1e-15, "i={i}");
            assert!((a.rod_out + b.cap_in).abs() < 1e-15);
            assert!((a.supply - b.supply).abs() < 1e-15);
        }
    }

    #[test]
    fn blocked_ports_settle_at_bridge_null() {
        // with no flow to the chambers, Q_1 = Q_4 and Q_2 = Q_3 set the null pressures
        let v = Valve::Servo(ServoValve::davliakos2008());
        let s = Supply { pressure: 70e5, tank_pressure: 1e5, accumulator: None };
        let i = 0.002;
        let (k13, k24) = v.openings(i);
        // analytic: k13 √(ps − p1) = k24 √(p1 − pT) → p1 = (k13² ps + k24² pT)/(k13² + k24²)
        let p1 = (k13 * k13 * 70e5 + k24 * k24 * 1e5) / (k13 * k13 + k24 * k24);
        let p2 = (k24 * k24 * 70e5 + k13 * k13 * 1e5) / (k13 * k13 + k24 * k24);
        let f = v.flows(i, p1, p2, &s, s.pressure);
        assert!(f.cap_in.abs() < 1e-15 && f.rod_out.abs() < 1e-15);
        let f0 = v.flows(0.0, 35.5e5, 35.5e5, &s, s.pressure);
        assert!(f0.cap_in.abs() < 1e-18 && f0.rod_out.abs() < 1e-18);
    }

    #[test]
    fn ideal_inverse_recovers_current() {
        let c = Cylinder::davliakos2008();
        let a = IdealActuator::new(&c, 70e5, 1e5, 1.5e-5, 5.13e-9);
        for &(i, v) in &[(0.02, 0.3), (0.001, 0.05), (-0.015, -0.4), (0.03, 1.0), (-0.0001, -0.001)] {
            let f = a.force(i, v, f64::NAN);
            let back = a.current(f, v).unwrap();
            assert!((back - i).abs() < 1e-12, "i={i} v={v} back={back}");
        }
        assert!(a.current(a.stall_extend + 1.0, 0.1).is_none());
        assert!(a.current(a.stall_retract - 1.0, -0.1).is_none());
        // stall forces +5.6 kN / −3.8 kN with the davliakos2008 defaults (docs/model.md §6.4)
        assert!((a.stall_extend - 5.6e3).abs() < 0.1e3 && (a.stall_retract + 3.8e3).abs() < 0.1e3);
        // bounds: the force at i_max sits on the bound
        let (lo, hi) = a.force_bounds(0.3, 0.04);
        assert!(lo == f64::NEG_INFINITY && (hi - a.force(0.04, 0.3, 0.0)).abs() < 1e-9);
        let (lo, hi) = a.force_bounds(-0.3, 0.04);
        assert!(hi == f64::INFINITY && (lo - a.force(-0.04, -0.3, 0.0)).abs() < 1e-9);
        // 0/0 at rest with a closed valve returns the given force; never NaN elsewhere
        assert_eq!(a.force(-5.13e-9 / 1.5e-5, 0.0, 123.0), 123.0);
        assert_eq!(a.force(a.current(1000.0, 0.0).unwrap(), 0.0, 1000.0), 1000.0);
        assert!(a.force(-1.0, 0.5, 0.0).is_finite() && a.force(1.0, -0.5, 0.0).is_finite());
    }

    #[test]
    fn proportional_valve_dead_band_and_leakage() {
        let v = ProportionalValve::bose();
        // c_l from 20 %: leakage flow is 20 % of the rated (metered + leak) flow pair
        let cl = v.leakage_coefficient;
        let rated = v.flow_coefficient * 9.5 + cl;
        // [Bose] eq. 17 by hand: 0.2 · c_v · 9.5 V / (2 · 0.8)
        assert!((cl - 1.1875 * v.flow_coefficient).abs() < 1e-22);
        assert!(rated > cl);
        let pv = Valve::Proportional(v);
        assert_eq!(pv.openings(0.3), (cl, cl));
        assert_eq!(pv.openings(-0.49), (cl, cl));
        let (a, b) = pv.openings(2.5);
        assert!((a - (v.flow_coefficient * 2.0 + cl)).abs() < 1e-20 && b == cl);
        let (a, b) = pv.openings(-2.5);
        assert!((b - (v.flow_coefficient * 2.0 + cl)).abs() < 1e-20 && a == cl);
        // 0.27 L/min/V/√bar: at 4 V beyond the band and 9 bar, 0.27·4·3 = 3.24 L/min through the metered orifice
        let q = orifice_flow(v.flow_coefficient * 4.0, 9e5, 0.5e5) * 60e3;
        assert!((q - 3.24).abs() < 1e-9);
    }

    #[test]
    fn stability_bound_of_default_dead_volume() {
        // docs/model.md §6.2: about 2.2/dt at dt = 1e-4 with 1.5e-4 m³; not with 5e-5 m³
        let v = Valve::Servo(ServoValve::davliakos2008());
        assert!(max_stable_dt(&Cylinder::davliakos2008(), &v) > 1e-4);
        let small = Cylinder { dead_volume_cap: 5e-5, dead_volume_rod: 5e-5, ..Cylinder::davliakos2008() };
        assert!(max_stable_dt(&small, &v) < 1e-4);
    }

    #[test]
    fn pressure_rates_follow_eq_9_and_hold_at_the_vapour_floor() {
        let c = Cylinder::davliakos2008();
        let (s, s_dot, p1, p2) = (0.3, 0.1, 40e5, 20e5);
        let r = c.pressure_rates(p1, p2, s, s_dot, 2e-4, 1e-4);
        let (v1, v2) = c.volumes(s);
        let leak = c.internal_leakage * (p1 - p2);
        let want = [
            c.bulk_modulus / v1 * (2e-4 - c.cap_area * s_dot - leak),
            c.bulk_modulus / v2 * (-1e-4 + c.rod_area * s_dot + leak),
        ];
        for k in 0..2 {
            assert!((r.pressure_rates[k] - want[k]).abs() < 1e-12 * want[k].abs(), "{r:?} vs {want:?}");
        }
        assert_eq!(r.leakage, leak);
        // at the floor the draining cap chamber holds; the filling rod chamber rises
        let r = c.pressure_rates(VAPOUR_PRESSURE, VAPOUR_PRESSURE, s, s_dot, -1e-4, -1e-4);
        assert_eq!(r.pressure_rates[0], 0.0);
        assert!(r.pressure_rates[1] > 0.0, "{r:?}");
    }

    #[test]
    fn end_stops_push_back_only() {
        let c = Cylinder::davliakos2008();
        assert!(c.end_stop_force(-1e-3, 0.0) > 0.0);
        assert_eq!(c.end_stop_force(-1e-3, 10.0), 0.0);
        assert!(c.end_stop_force(c.stroke + 1e-3, 0.0) < 0.0);
        assert_eq!(c.end_stop_force(0.5, -3.0), 0.0);
    }

    #[test]
    fn rejects_bad_cylinder() {
        let c = Cylinder { rod_area: 1.0, ..Cylinder::davliakos2008() };
        assert_eq!(c.validate().unwrap_err().field, "rod_area");
        let c = Cylinder { bulk_modulus: 0.0, ..Cylinder::davliakos2008() };
        assert_eq!(c.validate().unwrap_err().field, "bulk_modulus");
        let s = Supply { pressure: 1e5, tank_pressure: 2e5, accumulator: None };
        assert_eq!(s.validate().unwrap_err().field, "supply_pressure");
    }
}
