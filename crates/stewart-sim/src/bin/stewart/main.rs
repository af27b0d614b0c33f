//! The `stewart` command line.
//!
//! One module per subcommand (`kinematics_cmd` holds `ik` and `fk`); shared
//! flags and output helpers live in `common`. A subcommand returns a
//! [`Status`] or a [`CliError`]; `main` turns that into the exit status and
//! returns it (never `std::process::exit`, so writers held by a subcommand are
//! finished by their destructors).

mod bode_cmd;
mod common;
mod design_cmd;
mod export_fmu_cmd;
mod kinematics_cmd;
mod modes_cmd;
mod simulate_cmd;

#[cfg(test)]
mod fuzz;

use clap::{CommandFactory, Parser, Subcommand};
use common::{CliError, Status};
use std::io::Write;
use std::process::ExitCode;
use stewart_core::error::shorten;

/// Simulator and controller toolkit for electrohydraulic Stewart–Gough platforms.
#[derive(Parser, Debug)]
#[command(name = "stewart", version, propagate_version = true, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

const EXAMPLES: &str = "Examples:
  stewart ik --position 0,0,1.3 --euler-zyz 10,5,0 --deg
  stewart ik --preset bose --theta-s-deg 10 --position 0,0,1.0 --rpy 0,5,0 --deg --json
  stewart fk --lengths 1.4387,1.4387,1.4387,1.4387,1.4387,1.4387
  stewart fk --lengths 1.49,1.44,1.42,1.45,1.50,1.37 --guess -0.1,0,1.26 --json
  stewart modes --preset bose --json";

#[derive(Subcommand, Debug)]
enum Command {
    /// Leg lengths of a pose (inverse kinematics)
    Ik(kinematics_cmd::IkArgs),
    /// The pose that realises six leg lengths (forward kinematics)
    Fk(kinematics_cmd::FkArgs),
    /// Run the closed loop and write an MCAP file (no arguments: the paper's reference run)
    Simulate(Box<simulate_cmd::SimulateArgs>),
    /// Sizing report after Bose et al.: strokes, joint angles, forces, pressures, valve commands, pump flow
    Design(design_cmd::DesignArgs),
    /// Identify valve or friction parameters from a CSV file (constrained least squares)
    Identify(design_cmd::IdentifyArgs),
    /// Write an FMI 2.0 co-simulation FMU of the plant or of the closed loop (needs the stewart-ffi library)
    ExportFmu(export_fmu_cmd::ExportFmuArgs),
    /// Hydraulic natural frequencies and mode shapes at a pose (undamped oil springs against the moving mass)
    Modes(modes_cmd::ModesArgs),
    /// Frequency response of one axis by sine tests: gain and phase per frequency
    Bode(Box<bode_cmd::BodeArgs>),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print to stdout and succeed; usage errors exit 2
            print_clap(&e);
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = match &cli.command {
        Command::Ik(args) => kinematics_cmd::ik(args, &mut out),
        Command::Fk(args) => kinematics_cmd::fk(args, &mut out),
        Command::Simulate(args) => simulate_cmd::simulate(args, &mut out),
        Command::Design(args) => design_cmd::design(args, &mut out),
        Command::Identify(args) => design_cmd::identify(args, &mut out),
        Command::ExportFmu(args) => export_fmu_cmd::export_fmu(args, &mut out),
        Command::Modes(args) => modes_cmd::modes(args, &mut out),
        Command::Bode(args) => bode_cmd::bode(args, &mut out),
    };
    let flushed = out.flush();
    drop(out);
    match (result, flushed) {
        (Ok(Status::Ok), Ok(())) => ExitCode::SUCCESS,
        (Ok(Status::OutOfLimits(reason)), Ok(())) => {
            eprintln!("warning: {}", shorten(&reason));
            ExitCode::from(1)
        }
        // a closed pipe (`stewart fk ... | head -1`) is not an error of ours
        (Err(CliError::Io(e)), _) | (Ok(_), Err(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        (Err(CliError::Usage(kind, msg)), _) => {
            let sub = match &cli.command {
                Command::Ik(_) => "ik",
                Command::Fk(_) => "fk",
                Command::Simulate(_) => "simulate",
                Command::Design(_) => "design",
                Command::Identify(_) => "identify",
                Command::ExportFmu(_) => "export-fmu",
                Command::Modes(_) => "modes",
                Command::Bode(_) => "bode",
            };
            let mut cmd = Cli::command();
            // building sets the subcommands' display names ("stewart ik") used in the usage line
            cmd.build();
            let err = match cmd.find_subcommand_mut(sub) {
                Some(sc) => sc.error(kind, msg),
                None => cmd.error(kind, msg),
            };
            print_clap(&err);
            ExitCode::from(2)
        }
        (Err(CliError::Refused(msg)), _) => {
            eprintln!("error: {}", shorten(&msg));
            ExitCode::from(2)
        }
        (Err(e), _) => {
            eprintln!("error: {}", shorten(&e.to_string()));
            ExitCode::from(1)
        }
        (Ok(_), Err(e)) => {
            eprintln!("error: {}", CliError::Io(e));
            ExitCode::from(1)
        }
    }
}

/// Print a clap error or help text; an error has its long values cut
/// (clap quotes a bad value whole).
fn print_clap(e: &clap::Error) {
    if e.use_stderr() {
        eprint!("{}", shorten(&e.render().to_string()));
    } else {
        let _ = e.print();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn fk_defaults_are_the_solver_defaults() {
        let cli = Cli::try_parse_from(["stewart", "fk", "--lengths", "1,1,1,1,1,1"]).unwrap();
        let Command::Fk(args) = cli.command else { panic!("parsed as {cli:?}") };
        let d = stewart_core::FkOptions::default();
        assert_eq!(args.tolerance, d.tolerance);
        assert_eq!(args.max_iterations, d.max_iterations);
    }
}
