//! `stewart modes`: the undamped hydraulic natural frequencies of a preset
//! at a pose (`stewart_core::plant::modes`): the oil columns as springs,
//! `K = Jᵀ diag(β (A1²/V1 + A2²/V2)) J`, against the platform's mass matrix
//! (and the legs' when they have mass).
//!
//! Exit status: 0 with the frequencies printed; 1 when the pose cannot be
//! reached (no output on stdout); 2 for bad flags or values.

use crate::common::{CliError, Status};
use clap::Args;
use serde_json::json;
use std::io::Write;
use stewart_sim::design_options::ModesConfig;
use stewart_sim::options::{Flags, Options};

/// The hydraulic natural frequencies of a platform at a pose.
#[derive(Args, Clone, Debug)]
#[command(after_help = "Undamped: the valve's flow-pressure coefficient and the leakage are left out (they \
damp, they add no stiffness). Mode shapes are [x, y, z (m), theta_x, theta_y, theta_z (rad)] in the world \
frame, named by the degree of freedom that holds most of the mode's kinetic energy.\n\nExample: stewart modes \
--preset bose --pose 0,0,0.95,0,5,0 --json\n\nExit status: 0 on success; 1 when no leg reaches the pose; 2 for \
bad flags.")]
pub struct ModesArgs {
    /// The options of the analysis
    #[command(flatten)]
    pub options: Flags<ModesConfig>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

fn table_options<T: Options>(flags: &Flags<T>) -> Result<T, CliError> {
    let mut c = T::default();
    flags.apply_to(&mut c).map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    Ok(c)
}

/// `stewart modes`.
pub fn modes(args: &ModesArgs, out: &mut impl Write) -> Result<Status, CliError> {
    let config: ModesConfig = table_options(&args.options)?;
    let (plant, pose) =
        config.build().map_err(|e| CliError::Usage(clap::error::ErrorKind::ValueValidation, e.to_string()))?;
    let modes = plant.natural_frequencies(&pose).map_err(|e| CliError::Failed(e.to_string()))?;
    let q = pose.orientation.quaternion();
    if args.json {
        let value = json!({
            "preset": config.preset.name(),
            "position_m": [pose.position.x, pose.position.y, pose.position.z],
            "quaternion_wxyz": [q.w, q.i, q.j, q.k],
            "massive_legs": !plant.legs().is_massless(),
            "frequencies_hz": modes.frequencies,
            "dominant": modes.dominant,
            "dominant_share": modes.dominant_share,
            "shapes": modes.shapes.iter().map(|s| s.as_slice().to_vec()).collect::<Vec<_>>(),
            "leg_stiffness_n_per_m": modes.leg_stiffness.as_slice(),
        });
        writeln!(out, "{value}")?;
        return Ok(Status::Ok);
    }
    let p = pose.position;
    let [r, pi, y] = pose.to_rpy();
    writeln!(
        out,
        "stewart modes: preset {}, pose [{:.4}, {:.4}, {:.4}] m, rpy [{:.2}, {:.2}, {:.2}] deg, {} legs",
        config.preset.name(),
        p.x,
        p.y,
        p.z,
        r.to_degrees(),
        pi.to_degrees(),
        y.to_degrees(),
        if plant.legs().is_massless() { "massless" } else { "massive" }
    )?;
    writeln!(
        out,
        "  leg stiffness beta (A1^2/V1 + A2^2/V2): {:.4e} .. {:.4e} N/m",
        modes.leg_stiffness.min(),
        modes.leg_stiffness.max()
    )?;
    writeln!(
        out,
        "  {:<5} {:>9} {:<6} {:>6}   shape [x y z (mm), theta_x theta_y theta_z (mrad)], unit norm",
        "mode", "f [Hz]", "dof", "share"
    )?;
    for k in 0..6 {
        let s = modes.shapes[k] * 1e3;
        writeln!(
            out,
            "  {:<5} {:>9.3} {:<6} {:>5.1}%   [{:+7.1} {:+7.1} {:+7.1}, {:+7.1} {:+7.1} {:+7.1}]",
            k + 1,
            modes.frequencies[k],
            modes.dominant[k],
            100.0 * modes.dominant_share[k],
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            s[5]
        )?;
    }
    Ok(Status::Ok)
}
