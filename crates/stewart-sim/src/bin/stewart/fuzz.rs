//! Fuzz target for the command line: argument vectors made of the real
//! subcommands and flags (read from the command definition) and hostile
//! values. Every vector is parsed; what parses is carried on as far as it can
//! be without a long computation (`ik`, `fk` and `modes` run, `simulate`
//! builds its setup, `design` and `identify` stop at their parsed options,
//! `export-fmu` reads its run options but writes nothing). The
//! invariant: a clap error, a `CliError` or a result — never a panic.
//!
//! Under `cargo test` bolero's random engine runs `iterations()` vectors
//! (10⁶ with `STEWART_SOAK=1`, see docs/reliability.md).

use crate::{Cli, Command, kinematics_cmd};
use bolero::{TypeGenerator, check};
use clap::{CommandFactory, Parser};

fn iterations(normal: usize) -> usize {
    if std::env::var("STEWART_SOAK").is_ok_and(|v| v == "1") { 1_000_000 } else { normal }
}

/// One argument: a flag of the chosen subcommand, a value a flag of this
/// CLI takes, a number of any size, or free text.
#[derive(Clone, Debug, TypeGenerator)]
enum Token {
    Flag(u16),
    Value(u16),
    /// `m · 10^(e mod 9 − 4)`
    Number(i16, u8),
    /// three or six numbers, comma-separated, as `--position` and `--lengths` take them
    List(Vec<i16>),
    Float(f64),
    Text(String),
}

/// A flag with a value of its own shape near a plausible one (about one
/// time in four anything else).
#[derive(Clone, Debug, TypeGenerator)]
struct Pair {
    flag: u16,
    near: [i16; 6],
    hostile: u8,
    other: Token,
}

#[derive(Clone, Debug, TypeGenerator)]
struct Args {
    subcommand: u8,
    /// required flags are given first, with plausible values, unless this is 1 mod 8
    skip_required: u8,
    required_near: [i16; 6],
    pairs: Vec<Pair>,
    /// appended (about one time in four)
    tokens: (u8, Vec<Token>),
}

/// A value of `arg`'s shape: as many comma-separated numbers as its value
/// name has fields, near its default (or near the neutral pose's numbers),
/// or one of its possible values.
fn plausible(arg: &clap::Arg, near: &[i16; 6]) -> String {
    let choices = arg.get_possible_values();
    if !choices.is_empty() {
        return choices[near[0].unsigned_abs() as usize % choices.len()].get_name().to_string();
    }
    let fields = arg.get_value_names().and_then(|n| n.first()).map_or(1, |n| n.split(',').count());
    let default: Option<f64> = arg.get_default_values().first().and_then(|v| v.to_str()).and_then(|v| v.parse().ok());
    let base = |k: usize| match (fields, default) {
        (1, Some(d)) => d,
        (1, None) => 0.1,
        (3, _) => [0.0, 0.0, 1.26][k],
        (4, _) => [1.0, 0.0, 0.0, 0.0][k],
        _ => 1.4387,
    };
    (0..fields.min(6))
        .map(|k| (base(k) * (1.0 + f64::from(near[k]) / 65536.0) + f64::from(near[k]) / 1e6).to_string())
        .collect::<Vec<_>>()
        .join(",")
}

const VALUES: &[&str] = &[
    "1.4387,1.4387,1.4387,1.4387,1.4387,1.4387",
    "0,0,1.26",
    "0,0,-1.3",
    "10,5,0",
    "1,0,0,0",
    "0.05",
    "-0.05",
    "-0",
    "1e308",
    "nan",
    "inf",
    "-inf",
    "0",
    "1e-300",
    "davliakos2008",
    "bose",
    "heave",
    "step",
    "sine",
    "paper",
    "continuous",
    "csv:/nonexistent.csv",
    "/nonexistent.toml",
    "/dev/null",
    "",
    "--",
    "-",
    "valve",
    "friction",
];

impl Args {
    fn argv(&self) -> Vec<String> {
        let cli = Cli::command();
        let subs: Vec<&clap::Command> = cli.get_subcommands().collect();
        let sub = subs[self.subcommand as usize % subs.len()];
        let mut argv = vec!["stewart".to_string(), sub.get_name().to_string()];
        // identify's own subcommands: the first pair picks one
        let sub = match (sub.get_subcommands().collect::<Vec<_>>().as_slice(), self.pairs.first()) {
            ([], _) => sub,
            (subs, pick) => {
                let s = subs[pick.map_or(0, |p| p.flag as usize) % subs.len()];
                argv.push(s.get_name().to_string());
                s
            }
        };
        let args: Vec<&clap::Arg> = sub.get_arguments().filter(|a| a.get_long().is_some()).collect();
        let flag = |a: &clap::Arg| format!("--{}", a.get_long().unwrap_or_default());
        let mut used = Vec::new();
        if self.skip_required % 8 != 1 {
            for a in args.iter().filter(|a| a.is_required_set()) {
                used.push(a.get_id());
                argv.push(flag(a));
                argv.push(plausible(a, &self.required_near));
            }
        }
        for p in self.pairs.iter().take(self.pairs.len() % 6) {
            let a = args[p.flag as usize % args.len()];
            // a flag given twice is clap's error every time: once is enough
            if used.contains(&a.get_id()) {
                continue;
            }
            used.push(a.get_id());
            argv.push(flag(a));
            if a.get_action().takes_values() {
                argv.push(if p.hostile % 4 == 1 { p.other.text(&[]) } else { plausible(a, &p.near) });
            }
        }
        let mut flags: Vec<String> = args.iter().map(|a| flag(a)).collect();
        flags.push("--help".into());
        let (odds, tokens) = &self.tokens;
        if odds % 4 == 1 {
            argv.extend(tokens.iter().map(|t| t.text(&flags)));
        }
        argv
    }
}

impl Token {
    fn text(&self, flags: &[String]) -> String {
        match self {
            Token::Flag(k) if !flags.is_empty() => flags[*k as usize % flags.len()].clone(),
            Token::Flag(k) => VALUES[*k as usize % VALUES.len()].to_string(),
            Token::Value(k) => VALUES[*k as usize % VALUES.len()].to_string(),
            Token::Number(m, e) => (f64::from(*m) * 10f64.powi(i32::from(*e % 9) - 4)).to_string(),
            Token::List(v) => v.iter().map(|x| (f64::from(*x) / 1e4).to_string()).collect::<Vec<_>>().join(","),
            Token::Float(v) => v.to_string(),
            Token::Text(s) => s.clone(),
        }
    }
}

/// Parse `argv` and carry what parses as far as a quick call goes; true
/// when it parsed.
fn run(argv: &[String]) -> bool {
    let cli = match Cli::try_parse_from(argv) {
        Ok(cli) => cli,
        Err(e) => {
            // the message a user would see, rendered in full
            let _ = e.render().to_string();
            return false;
        }
    };
    let mut out = Vec::new();
    let result = match &cli.command {
        Command::Ik(args) => kinematics_cmd::ik(args, &mut out),
        Command::Fk(args) => kinematics_cmd::fk(args, &mut out),
        Command::Simulate(args) => match args.config() {
            Ok(config) => {
                let _ = config.build().map_err(|e| e.to_string());
                return true;
            }
            Err(e) => Err(e),
        },
        Command::Modes(args) => crate::modes_cmd::modes(args, &mut out),
        // a bode run is many simulations: parsing is what is fuzzed here
        Command::Design(_) | Command::Identify(_) | Command::Bode(_) => return true,
        // the options and the run options they name, without writing a file
        Command::ExportFmu(args) => {
            let mut config = stewart_sim::fmu::ExportConfig::default();
            if args.options.apply_to(&mut config).is_ok() {
                let _ = config.run_config().map_err(|e| e.to_string());
            }
            return true;
        }
    };
    if let Err(e) = result {
        let _ = e.to_string();
    }
    true
}

#[test]
fn command_lines_parse_or_fail_with_a_message() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let (seen, parsed) = (AtomicUsize::new(0), AtomicUsize::new(0));
    check!().with_type::<Args>().with_iterations(iterations(3000)).for_each(|a| {
        seen.fetch_add(1, Ordering::Relaxed);
        if run(&a.argv()) {
            parsed.fetch_add(1, Ordering::Relaxed);
        }
    });
    // the generator must keep reaching past the parser
    let (seen, parsed) = (seen.into_inner(), parsed.into_inner());
    assert!(parsed * 100 >= 5 * seen, "{parsed} of {seen} command lines parsed");
}
