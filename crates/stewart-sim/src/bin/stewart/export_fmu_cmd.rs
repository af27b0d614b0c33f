//! `stewart export-fmu`: an FMI 2.0 co-simulation FMU of the plant or, with
//! `--closed-loop`, of the closed loop (see `stewart_sim::fmu`). The FMU's
//! binary is the `stewart-ffi` shared library, found beside this executable
//! unless `--library` names it. An existing `--out` is replaced only with
//! `--overwrite`; the file is written whole or not at all (a partial file
//! and a rename); a signal (Ctrl-C, SIGTERM, SIGHUP) waits for it, and then
//! ends the command with status 1. Exit status: 0 written, 1 a file could
//! not be read or written, or a signal came, 2 bad flags, a bad option value (on the command line or in the
//! `--run-config` file) or a refused output path.

use crate::common::{CliError, Status};
use clap::Args;
use clap::error::ErrorKind;
use std::io::Write;
use stewart_sim::fmu::{ExportConfig, ExportError, counts};
use stewart_sim::options::Flags;

#[derive(Args, Debug, Clone)]
pub struct ExportFmuArgs {
    /// The options of the export
    #[command(flatten)]
    pub options: Flags<ExportConfig>,
}

/// Run `stewart export-fmu`.
pub fn export_fmu(args: &ExportFmuArgs, out: &mut dyn Write) -> Result<Status, CliError> {
    let mut config = ExportConfig::default();
    args.options.apply_to(&mut config).map_err(|e| CliError::Usage(ErrorKind::ValueValidation, e.to_string()))?;
    let exe = std::env::current_exe().ok();
    // Ctrl-C, SIGTERM and SIGHUP wait for the file: killed while writing,
    // the export would leave a truncated partial file behind
    let stop = crate::common::stop_flag();
    match config.export(exe.as_deref()) {
        Ok(path) if stop.load(std::sync::atomic::Ordering::Relaxed) => {
            Err(CliError::Failed(format!("interrupted; the FMU was finished before it stopped: {}", path.display())))
        }
        Ok(path) => {
            let kind = config.kind();
            let (inputs, parameters, outputs) = counts(kind);
            writeln!(
                out,
                "wrote {} ({}: {inputs} inputs, {parameters} parameters, {outputs} outputs)",
                path.display(),
                kind.model_identifier()
            )?;
            Ok(Status::Ok)
        }
        Err(ExportError::Refused(message)) => Err(CliError::Usage(ErrorKind::ValueValidation, message)),
        Err(ExportError::Failed(message)) => Err(CliError::Failed(message)),
    }
}
