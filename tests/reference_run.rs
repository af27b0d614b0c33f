//! The paper's reference run (the defaults of `stewart simulate`) is pinned
//! bit for bit: a refactoring that changes any recorded number by one ulp
//! fails here. A deliberate change of behaviour updates `RECORDS_CHECKSUM`
//! and says so in its commit.

use stewart::sim::Record;
use stewart::sim::config::{LawName, RunConfig};
use stewart::sim::run::run_config;

/// FNV-1a over the bit patterns of every recorded number, in record order.
fn checksum(records: &[Record]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for r in records {
        eat(r.time);
        for pose in [&r.pose, &r.desired] {
            pose.position.iter().for_each(|&v| eat(v));
            pose.quaternion_wxyz().into_iter().for_each(&mut eat);
        }
        for v in [&r.position_error, &r.orientation_error] {
            v.iter().for_each(|&x| eat(x));
        }
        for v in [&r.leg_lengths, &r.leg_speeds, &r.currents, &r.leg_forces] {
            v.iter().for_each(|&x| eat(x));
        }
        r.pressures.iter().chain(&r.valve_flows).flatten().for_each(|&x| eat(x));
        eat(r.supply_flow);
        eat(r.power);
        eat(f64::from(u8::from(r.saturated)));
    }
    h
}

/// The checksum of the 10 s reference run's records (the default law,
/// observer-force-loop).
const RECORDS_CHECKSUM: u64 = 0xce08_3505_0a25_a5b4;
/// The same run with the compressible law (the default before the
/// observer-force-loop law).
const COMPRESSIBLE_RECORDS_CHECKSUM: u64 = 0xde4e_c7bc_61f0_924b;

fn check(config: &RunConfig, want: u64) {
    let outcome = run_config(config, None, None, &mut |_| {}).expect("the reference run completes");
    let records = &outcome.run.records;
    assert_eq!(records.len(), 5001, "10 s at 500 Hz, both ends included");
    assert_eq!(checksum(records), want, "records of the {} run changed: {:#018x}", config.law, checksum(records));
}

#[test]
fn reference_run_records_are_unchanged() {
    check(&RunConfig::default(), RECORDS_CHECKSUM);
}

#[test]
fn compressible_reference_run_records_are_unchanged() {
    check(&RunConfig { law: LawName::Compressible, ..RunConfig::default() }, COMPRESSIBLE_RECORDS_CHECKSUM);
}
