//! The hydraulic natural frequencies (docs/analysis.md §2): the oil
//! columns as springs against the moving mass, undamped.
//!
//! In the coordinates `δx = [δp; δθ]` (position and rotation vector, in W,
//! the first six of the linear model's state, [`super::linear`]):
//!
//! - stiffness `K = Jᵀ diag(k_i) J`, `k_i = β (A1²/V1 + A2²/V2)` with the
//!   chamber volumes at the pose's piston positions, dead volumes (ports and
//!   hoses) included ([`Cylinder::hydraulic_stiffness`]). The valve's
//!   flow–pressure coefficient and the internal leakage are not included:
//!   they bleed the oil springs (damping, and a slow drift of the pressures),
//!   and give no stiffness. Nor is the geometric stiffness of the static leg
//!   forces (`∂Jᵀ/∂x` times forces of the order of the weight), which the
//!   linear model holds: the two differ by less than 0.3 % in frequency on
//!   both presets, at neutral and off it (`tests/linear.rs`);
//! - mass `M = diag(m I, I_W)` on massless legs; on massive legs
//!   `M + Σ Eᵀ K_leg E` ([`mass_matrix`]);
//! - the generalised eigenproblem `K φ = ω² M φ` gives six frequencies
//!   `ω/2π` [Hz] and mode shapes `φ`, each named by the degree of freedom
//!   that holds most of its kinetic energy, `φ_k² M_kk`.
//!
//! [`Cylinder::hydraulic_stiffness`]: crate::hydraulics::Cylinder::hydraulic_stiffness

use super::parameters::{Actuation, Plant};
use crate::dynamics::mass_matrix;
use crate::error::ParameterError;
use crate::kinematics::{Pose, Twist, inverse_kinematics, physical_assembly};
use crate::math::{Mat6, Vec6};
use nalgebra::SymmetricEigen;

/// The degrees of freedom of `δx` in order: translations along and rotations
/// about x, y, z of W.
pub const DOF_NAMES: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// The undamped hydraulic modes at one pose (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Modes {
    /// natural frequencies [Hz], ascending
    pub frequencies: [f64; 6],
    /// the mode shapes `[δp (m); δθ (rad)]` in W, unit norm, the dominant
    /// entry positive
    pub shapes: [Vec6; 6],
    /// the dominant degree of freedom of each mode ([`DOF_NAMES`])
    pub dominant: [&'static str; 6],
    /// share of the mode's kinetic energy in its dominant degree of freedom
    pub dominant_share: [f64; 6],
    /// each leg's stiffness `k_i` [N/m]
    pub leg_stiffness: Vec6,
    /// `K = Jᵀ diag(k_i) J` [N/m, N/rad, N m/rad]
    pub stiffness: Mat6,
    /// the mass matrix `M` [kg, kg m, kg m²]
    pub mass: Mat6,
}

impl Plant {
    /// The undamped hydraulic modes at `pose` (module docs). Errors name the
    /// pose when no leg reaches it (or it is not finite), and the actuation
    /// when it is the incompressible ideal actuator, which has no oil spring.
    pub fn natural_frequencies(&self, pose: &Pose) -> Result<Modes, ParameterError> {
        if self.params.actuation == Actuation::Ideal {
            return Err(ParameterError::new(
                "actuation",
                "ideal",
                "the ideal actuator is incompressible: it has no hydraulic natural frequencies",
            ));
        }
        self.check_state(&self.state(*pose, Twist::zero(), [[0.0; 2]; 6]))?;
        let p = &self.params;
        if let Err(height) = physical_assembly(&p.geometry, pose) {
            return Err(ParameterError::new(
                "pose",
                format!("{:?}", pose.position.as_slice()),
                format!(
                    "is not a pose the platform can take (beyond the base joints' plane, at {height:.4} m, or \
                     tilted 90° or more from neutral)"
                ),
            ));
        }
        let legs = inverse_kinematics(&p.geometry, pose);
        let j = legs.jacobian();
        let leg_stiffness = legs.lengths.map(|l| p.cylinder.hydraulic_stiffness(l - p.geometry.min_length()));
        let stiffness = j.transpose() * Mat6::from_diagonal(&leg_stiffness) * j;
        let mass = mass_matrix(&p.body, &p.legs, &legs, pose);
        let chol = mass.cholesky().ok_or_else(|| {
            ParameterError::new("mass", format!("{mass:?}"), "the mass matrix is not positive definite")
        })?;
        let l = chol.l();
        // L⁻¹ K L⁻ᵀ: symmetric, with the eigenvalues ω² of K φ = ω² M φ
        let left = l.solve_lower_triangular(&stiffness).expect("a Cholesky factor is invertible");
        let reduced = l.solve_lower_triangular(&left.transpose()).expect("a Cholesky factor is invertible");
        let eigen = SymmetricEigen::new(0.5 * (reduced + reduced.transpose()));
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
        let mut modes = Modes {
            frequencies: [0.0; 6],
            shapes: [Vec6::zeros(); 6],
            dominant: [""; 6],
            dominant_share: [0.0; 6],
            leg_stiffness,
            stiffness,
            mass,
        };
        for (k, &e) in order.iter().enumerate() {
            // a singular pose's K has zero eigenvalues, which rounding may leave slightly negative
            modes.frequencies[k] = eigen.eigenvalues[e].max(0.0).sqrt() / (2.0 * std::f64::consts::PI);
            let psi: Vec6 = eigen.eigenvectors.column(e).into();
            let mut phi = l.transpose().solve_upper_triangular(&psi).expect("a Cholesky factor is invertible");
            let energy = Vec6::from_fn(|i, _| phi[i] * phi[i] * mass[(i, i)]);
            let dominant = energy.imax();
            if phi[dominant] < 0.0 {
                phi = -phi;
            }
            modes.shapes[k] = phi.normalize();
            modes.dominant[k] = DOF_NAMES[dominant];
            modes.dominant_share[k] = energy[dominant] / energy.sum();
        }
        Ok(modes)
    }
}
