//! Plant options integrated over time against closed-form behaviour: spool
//! lag, accumulator supply, LuGre friction, the proportional valve.

use stewart_core::hydraulics::{Accumulator, SpoolDynamics, Valve};
use stewart_core::hydraulics::{Friction, FrictionModel};
use stewart_core::math::Vec6;
use stewart_core::plant::{Input, Plant, derivative};
use stewart_sim::step;

fn with(plant: &Plant, f: impl FnOnce(&mut stewart_core::plant::PlantParameters)) -> Plant {
    let mut p = plant.params().clone();
    f(&mut p);
    Plant::new(p).unwrap()
}

#[test]
fn first_order_spool_follows_its_exponential() {
    let tau = 5e-3;
    let plant = with(&Plant::davliakos2008(), |p| {
        if let Valve::Servo(v) = &mut p.valve {
            v.spool = SpoolDynamics::FirstOrder { time_constant: tau };
        }
    });
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let target = hold + Vec6::repeat(0.002);
    let mut s = s0;
    let dt = 1e-4;
    for _ in 0..((tau / dt).round() as usize) {
        s = step(&plant, &s, &Input::new(target), dt);
    }
    // x(τ) = x0 + (x_cmd − x0)(1 − e^−1)
    for i in 0..6 {
        let want = hold[i] + (target[i] - hold[i]) * (1.0 - (-1.0f64).exp());
        assert!((s.spool[i] - want).abs() < 1e-9 * target[i].abs().max(1e-3), "leg {i}: {} vs {want}", s.spool[i]);
    }
    let r = derivative(&plant, &s, &Input::new(target));
    assert_eq!(r.applied_commands, s.spool);
}

#[test]
fn second_order_spool_settles_to_the_command() {
    let plant = with(&Plant::davliakos2008(), |p| {
        if let Valve::Servo(v) = &mut p.valve {
            v.spool = SpoolDynamics::SecondOrder { natural_frequency: 600.0, damping: 0.7 };
        }
    });
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let mut s = s0;
    let target = hold + Vec6::repeat(0.001);
    for _ in 0..500 {
        s = step(&plant, &s, &Input::new(target), 1e-4);
    }
    assert!((s.spool - target).amax() < 1e-8 && s.spool_rate.amax() < 1e-4);
}

#[test]
fn accumulator_pressure_follows_pump_and_load() {
    let c = 5e-10; // m³/Pa: 5 L of capacity per 100 bar
    let q_max = 50.0 / 60e3; // 50 L/min
    let plant = with(&Plant::davliakos2008(), |p| {
        p.supply.accumulator = Some(Accumulator { capacitance: c, pump_max_flow: q_max, regulation_band: 2e5 });
    });
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    // the rate obeys ṗs = (Q_pump − Q_s)/C at every state
    let input = Input::new(Vec6::repeat(0.03));
    let r = derivative(&plant, &s0, &input);
    let q_pump = plant.supply().pump_flow(s0.supply_pressure);
    assert!((r.supply_pressure_rate - (q_pump - r.supply_flow) / c).abs() < 1e-6 * r.supply_pressure_rate.abs());
    // a demand above the pump's flow draws the accumulator down
    let mut s = s0;
    for _ in 0..1000 {
        s = step(&plant, &s, &input, 1e-4);
    }
    assert!(s.supply_pressure < 70e5 - 1e5, "{}", s.supply_pressure);
    // holding still, the pump recharges it to the regulation band
    let mut s = s0;
    s.supply_pressure = 60e5;
    // 50 L/min into 5e-10 m³/Pa recharges 10 bar in about 0.6 s
    for _ in 0..12000 {
        s = step(&plant, &s, &Input::new(hold), 1e-4);
    }
    assert!(s.supply_pressure > 70e5 && s.supply_pressure < 72e5, "{}", s.supply_pressure);
}

#[test]
fn lugre_plant_holds_still_and_its_bristles_carry_no_load_at_rest() {
    let plant = with(&Plant::davliakos2008(), |p| {
        p.friction = Friction { model: FrictionModel::LuGre { stiffness: 1e6, damping: 2e3 }, ..Friction::default() };
    });
    assert!(plant.max_stable_dt() >= 1e-4);
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let mut s = s0;
    for _ in 0..5000 {
        s = step(&plant, &s, &Input::new(hold), 1e-4);
    }
    assert!((s.pose.position - s0.pose.position).norm() < 1e-5);
    // sliding at constant speed, the bristles settle at g(v)/σ0 (the Stribeck level)
    let f = plant.friction();
    let v = 0.05;
    let mut z = 0.0;
    for _ in 0..20000 {
        z += 1e-5 * f.lugre(v, z).1;
    }
    assert!((z * 1e6 - f.stribeck_level(v)).abs() < 1e-6 * f.stribeck_level(v));
}

#[test]
fn proportional_valve_plant_rises_beyond_its_dead_band() {
    let plant = Plant::bose(5f64.to_radians()).unwrap();
    let (s0, hold) = plant.equilibrium(plant.geometry().neutral()).unwrap();
    let z0 = s0.pose.position.z;
    let mut up = s0;
    let mut down = s0;
    for _ in 0..2000 {
        up = step(&plant, &up, &Input::new(Vec6::repeat(3.0)), 1e-4);
        down = step(&plant, &down, &Input::new(Vec6::repeat(-3.0)), 1e-4);
    }
    assert!(up.pose.position.z > z0 + 0.01 && down.pose.position.z < z0 - 0.01);
    // the holding command sits at the dead band's edge or inside it
    assert!(hold.iter().all(|e| e.abs() < 1.0), "{hold}");
}
