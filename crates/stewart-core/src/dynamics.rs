//! Rigid-body dynamics of the moving platform (docs/model.md §5), and the
//! paper's Euler-angle view of the same model ([D&P] Appendix A, misprints
//! corrected per docs/model.md §3).
//!
//! Newton–Euler about the centre of mass, in W:
//!
//! ```text
//! m v̇ = Σ F_i u_i − m g e_z
//! I_W ω̇ + ω × (I_W ω) = Σ (R b_i) × (F_i u_i),   I_W = R I_P Rᵀ
//! ```
//!
//! # Massive legs
//!
//! With [`LegInertia`] (docs/model.md §5, [Bose] eq. 11, 13) each leg is a
//! cylinder body pivoting about its base joint `B` (mass `m_c`, centre at
//! `r_c` from `B`) and a piston body sliding in it (`m_p`, centre at `d_p`
//! from the top joint `T`, i.e. at `r_p = l − d_p` from `B`), with transverse
//! inertia `I_c + I_p` about their centres. The joints pass forces only. The
//! forward dynamics ([`platform_acceleration_with_legs`]) is the exact
//! inverse of the inverse dynamics of [`crate::design`] (its module docs,
//! steps 1–3), rewritten in the platform accelerations `x = [a; α]`:
//!
//! - the top joint accelerates as `a_T = E x + c`, `E = [I, −[r]×]`,
//!   `c = ω × (ω × r)`, `r = R b_i`; with `l̇ = u·v_T`, `u̇ = (v_T − l̇ u)/l`;
//! - the moment balance about `B` and the piston body's axial balance give
//!   the full force of the leg on the platform, affine in `a_T`:
//!   `f = f0 − K a_T`, `K = m_p u uᵀ + (J_B/l²)(I − u uᵀ)` (the leg's
//!   effective mass at `T`: the piston axially, the leg's moment of inertia
//!   about `B`, `J_B = m_c r_c² + m_p r_p² + I_c + I_p`, over `l²`
//!   transversely), and
//!   `f0 = [S − m_p (d_p |u̇|² + g u_z)] u − (S_B/l) (g − (g·u) u) + (2 l̇/l)(J_B/l − m_p r_p) u̇`,
//!   `S_B = m_c r_c + m_p r_p`, `g = g e_z`, `S` the slide force (piston
//!   force plus end stop minus friction);
//! - Newton–Euler of the platform, `Σ Eᵀ f = M x + h` with
//!   `M = diag(m I, I_W)` and `h = [m g e_z; ω × I_W ω]`, becomes
//!   `(M + Σ Eᵀ K E) x = Σ Eᵀ (f0 − K c) − h`: symmetric positive definite
//!   (no Jacobian factorisation, well posed at singular poses too), with
//!   `Eᵀ K E = k_t Eᵀ E + (m_p − k_t) j jᵀ`, `k_t = J_B/l²`,
//!   `j = Eᵀ u = [u; r × u]` the leg's Jacobian row;
//! - the axial force of the leg on the platform is then
//!   `F = S − m_p (u·a_T + d_p |u̇|² + g u_z)`.
//!
//! In the form `F_p,req = A x + b` of the required piston forces, this is
//! `A = J⁻ᵀ (M + Σ Eᵀ K E)`, derived analytically rather than by columns of
//! unit accelerations. The legs' kinetic energy is
//! `½ m_c |r_c u̇|² + ½ m_p |l̇ u + r_p u̇|² + ½ (I_c + I_p) |u̇|²` and their
//! potential energy `m g z` of each body; both enter the mechanical energy
//! balance of a plant with massive legs.

use crate::error::{ParameterError, finite, non_negative, positive};
use crate::kinematics::Legs;
use crate::math::{Lu6, Mat3, Mat6, Quat, Vec3, Vec6, skew};
use crate::pose::{Pose, Twist};
use serde::Serialize;

/// Standard gravity [m/s²], along −z of W.
pub const GRAVITY: f64 = 9.81;

/// Mass and inertia of the moving body (platform plus payload).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    mass: f64,
    inertia_p: Mat3,
    inertia_p_inv: Mat3,
}

impl MassProperties {
    /// `mass` [kg]; `inertia_p` [kg m²] about the centre of mass in P:
    /// symmetric, positive definite and obeying the triangle inequality of
    /// its principal moments.
    pub fn new(mass: f64, inertia_p: Mat3) -> Result<Self, ParameterError> {
        positive("mass", mass)?;
        for r in 0..3 {
            for c in 0..3 {
                finite(&format!("inertia[{r}][{c}]"), inertia_p[(r, c)])?;
            }
        }
        if (inertia_p - inertia_p.transpose()).norm() > 1e-9 * inertia_p.norm() {
            return Err(ParameterError::new("inertia", format!("{inertia_p:?}"), "must be symmetric"));
        }
        let eig = inertia_p.symmetric_eigen().eigenvalues;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if !(a > 0.0 && b > 0.0 && c > 0.0) {
            return Err(ParameterError::new("inertia", format!("principal moments {a}, {b}, {c}"), "must be > 0"));
        }
        let tol = 1e-9 * (a + b + c);
        if a + b < c - tol || b + c < a - tol || a + c < b - tol {
            return Err(ParameterError::new(
                "inertia",
                format!("principal moments {a}, {b}, {c}"),
                "break the triangle inequality; no rigid body has them",
            ));
        }
        let inertia_p_inv = inertia_p.try_inverse().expect("positive definite");
        Ok(Self { mass, inertia_p, inertia_p_inv })
    }

    /// Diagonal inertia `[Ixx, Iyy, Izz]` in P.
    pub fn diagonal(mass: f64, inertia: [f64; 3]) -> Result<Self, ParameterError> {
        Self::new(mass, Mat3::from_diagonal(&Vec3::from(inertia)))
    }

    /// [D&P] §5: 300 kg, diag(25, 25, 50) kg m².
    pub fn davliakos2008() -> Self {
        Self::diagonal(300.0, [25.0, 25.0, 50.0]).expect("valid")
    }

    /// [Bose] §VI (docs/model.md §2.2): a steel payload cylinder (250 kg,
    /// r = 0.15 m, 7900 kg/m³) standing on a 60 kg steel plate (r = 0.35 m,
    /// 20 mm thick) whose underside is the joint plane, plus the 30 kg joint
    /// ring (r = 0.3 m, thin) in that plane: 340 kg, inertia about the joint
    /// centre of mass from the three shapes (parallel-axis theorem).
    pub fn bose() -> Self {
        let h = 250.0 / (7900.0 * std::f64::consts::PI * 0.15 * 0.15);
        // (mass, centre height above the joint plane, Ixx about own centre, Izz about own centre)
        let parts = [
            (250.0, 0.02 + 0.5 * h, 250.0 * (3.0 * 0.15 * 0.15 + h * h) / 12.0, 0.5 * 250.0 * 0.15 * 0.15),
            (60.0, 0.01, 60.0 * (3.0 * 0.35 * 0.35 + 0.02 * 0.02) / 12.0, 0.5 * 60.0 * 0.35 * 0.35),
            (30.0, 0.0, 0.5 * 30.0 * 0.3 * 0.3, 30.0 * 0.3 * 0.3),
        ];
        let m: f64 = parts.iter().map(|p| p.0).sum();
        let zc = parts.iter().map(|p| p.0 * p.1).sum::<f64>() / m;
        let ixx: f64 = parts.iter().map(|p| p.2 + p.0 * (p.1 - zc).powi(2)).sum();
        let izz: f64 = parts.iter().map(|p| p.3).sum();
        Self::diagonal(m, [ixx, ixx, izz]).expect("valid")
    }

    /// moving mass [kg]
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// inertia about the centre of mass in P [kg m²]
    pub fn inertia_p(&self) -> &Mat3 {
        &self.inertia_p
    }

    /// The same body with mass and inertia × `factor` (model mismatch).
    pub fn scaled(&self, factor: f64) -> Result<Self, ParameterError> {
        positive("mass scale factor", factor)?;
        Self::new(self.mass * factor, self.inertia_p * factor)
    }

    /// Inertia in W, `R I_P Rᵀ`.
    #[inline]
    pub fn inertia_w(&self, orientation: &Quat) -> Mat3 {
        let r = orientation.to_rotation_matrix().into_inner();
        r * self.inertia_p * r.transpose()
    }

    /// Kinetic energy `½ m |v|² + ½ ωᵀ I_W ω` [J].
    pub fn kinetic_energy(&self, pose: &Pose, twist: &Twist) -> f64 {
        0.5 * self.mass * twist.linear.norm_squared()
            + 0.5 * twist.angular.dot(&(self.inertia_w(&pose.orientation) * twist.angular))
    }

    /// Gravitational potential energy `m g z` [J].
    pub fn potential_energy(&self, pose: &Pose) -> f64 {
        self.mass * GRAVITY * pose.position.z
    }

    /// Angular momentum about the centre of mass in W [kg m²/s].
    pub fn angular_momentum(&self, pose: &Pose, twist: &Twist) -> Vec3 {
        self.inertia_w(&pose.orientation) * twist.angular
    }
}

/// Mass properties of one leg ([Bose] eq. 13; the same for all six): a
/// cylinder body pivoting about the base joint and a piston body sliding in
/// it, each a body on the leg axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LegInertia {
    /// cylinder-side body: barrel, heads and the base joint's moving yoke [kg]
    pub cylinder_mass: f64,
    /// its centre of mass, distance from the base joint centre along the leg [m]
    pub cylinder_centre: f64,
    /// its moment of inertia about its centre, transverse to the leg [kg m²]
    /// (0 for a lumped mass)
    pub cylinder_inertia: f64,
    /// piston-side body: piston, rod, rod eye and the platform joint's moving part [kg]
    pub piston_mass: f64,
    /// its centre of mass, distance from the platform joint centre along the leg [m]
    pub piston_centre: f64,
    /// its moment of inertia about its centre, transverse to the leg [kg m²]
    pub piston_inertia: f64,
}

impl LegInertia {
    /// Massless legs (the [D&P] model).
    pub fn massless() -> Self {
        Self {
            cylinder_mass: 0.0,
            cylinder_centre: 0.0,
            cylinder_inertia: 0.0,
            piston_mass: 0.0,
            piston_centre: 0.0,
            piston_inertia: 0.0,
        }
    }

    /// The project's estimate for the [Bose] legs (the paper gives no masses):
    /// a 25/12 mm cylinder with 0.4 m stroke. Barrel (steel tube 35/25 mm,
    /// 0.48 m: 1.8 kg), heads, ports and clevis (1.0 kg) and the universal
    /// joint's moving yoke (0.2 kg): 3.0 kg lumped at 0.25 m from the base
    /// joint. Rod (12 mm, 0.5 m: 0.44 kg), piston (0.1 kg), rod eye and
    /// the spherical joint's moving part (0.26 kg): 0.8 kg lumped at 0.25 m
    /// from the platform joint. Lumped masses at mid-length, as [Bose] §IV
    /// and docs/model.md §5 have them (no inertia about their own centres).
    pub fn bose() -> Self {
        Self {
            cylinder_mass: 3.0,
            cylinder_centre: 0.25,
            cylinder_inertia: 0.0,
            piston_mass: 0.8,
            piston_centre: 0.25,
            piston_inertia: 0.0,
        }
    }

    /// The four bodies of [Bose] eq. 13a, each `(mass [kg], length [m])` and
    /// lumped at its mid-length: the universal joint's moving arm (from the
    /// base joint centre), the cylinder (after that arm), the piston (below
    /// the spherical joint's arm) and the spherical joint's arm (from the
    /// platform joint centre). Each side becomes one body with the same mass,
    /// first and second moment about the joint, so nothing is lost.
    pub fn from_bose_parts(
        universal: (f64, f64),
        cylinder: (f64, f64),
        piston: (f64, f64),
        spherical: (f64, f64),
    ) -> Self {
        let side = |near: (f64, f64), far: (f64, f64)| {
            let (m1, r1) = (near.0, 0.5 * near.1);
            let (m2, r2) = (far.0, near.1 + 0.5 * far.1);
            let m = m1 + m2;
            if m <= 0.0 {
                return (0.0, 0.0, 0.0);
            }
            let c = (m1 * r1 + m2 * r2) / m;
            (m, c, m1 * (r1 - c).powi(2) + m2 * (r2 - c).powi(2))
        };
        let (cylinder_mass, cylinder_centre, cylinder_inertia) = side(universal, cylinder);
        let (piston_mass, piston_centre, piston_inertia) = side(spherical, piston);
        Self { cylinder_mass, cylinder_centre, cylinder_inertia, piston_mass, piston_centre, piston_inertia }
    }

    pub fn validate(&self) -> Result<(), ParameterError> {
        non_negative("legs.cylinder_mass", self.cylinder_mass)?;
        non_negative("legs.cylinder_centre", self.cylinder_centre)?;
        non_negative("legs.cylinder_inertia", self.cylinder_inertia)?;
        non_negative("legs.piston_mass", self.piston_mass)?;
        non_negative("legs.piston_centre", self.piston_centre)?;
        non_negative("legs.piston_inertia", self.piston_inertia)?;
        Ok(())
    }

    /// total mass of one leg [kg]
    pub fn mass(&self) -> f64 {
        self.cylinder_mass + self.piston_mass
    }

    /// No mass and no inertia on either body: the plant then takes the
    /// massless path of [`platform_acceleration`] unchanged.
    #[inline]
    pub fn is_massless(&self) -> bool {
        self.cylinder_mass == 0.0
            && self.piston_mass == 0.0
            && self.cylinder_inertia == 0.0
            && self.piston_inertia == 0.0
    }
}

/// Forward dynamics: `(v̇, ω̇)` [m/s², rad/s²] of the platform under the leg
/// wrench `[f; n]` (about the centre of mass, in W) and gravity.
#[inline]
pub fn platform_acceleration(body: &MassProperties, pose: &Pose, twist: &Twist, wrench: &Vec6) -> (Vec3, Vec3) {
    let f = Vec3::new(wrench[0], wrench[1], wrench[2]);
    let n = Vec3::new(wrench[3], wrench[4], wrench[5]);
    let v_dot = f / body.mass - Vec3::new(0.0, 0.0, GRAVITY);
    // work in P so that only the constant inverse inertia is needed
    let q = pose.orientation;
    let w_p = q.inverse_transform_vector(&twist.angular);
    let n_p = q.inverse_transform_vector(&n);
    let w_dot_p = body.inertia_p_inv * (n_p - w_p.cross(&(body.inertia_p * w_p)));
    (v_dot, q.transform_vector(&w_dot_p))
}

/// Inverse dynamics: the leg wrench `[f; n]` (about the centre of mass, in
/// W) that produces accelerations `(v̇, ω̇)` at a pose and twist:
/// `f = m (v̇ + g e_z)`, `n = I_W ω̇ + ω × I_W ω`.
#[inline]
pub fn required_wrench(body: &MassProperties, pose: &Pose, twist: &Twist, v_dot: &Vec3, w_dot: &Vec3) -> Vec6 {
    let f = body.mass * (v_dot + Vec3::new(0.0, 0.0, GRAVITY));
    let q = pose.orientation;
    let w_p = q.inverse_transform_vector(&twist.angular);
    let a_p = q.inverse_transform_vector(w_dot);
    let n_p = body.inertia_p * a_p + w_p.cross(&(body.inertia_p * w_p));
    let n = q.transform_vector(&n_p);
    Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

/// Accelerations of the platform on massive legs, with the legs' axial
/// forces on it ([`platform_acceleration_with_legs`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegInertiaAcceleration {
    /// `v̇` [m/s²], in W
    pub linear: Vec3,
    /// `ω̇` [rad/s²], in W
    pub angular: Vec3,
    /// axial force of each leg on the platform `F_i` [N] (positive pushes):
    /// the slide force less the piston body's inertia and weight along the leg
    pub axial_forces: Vec6,
}

/// Forward dynamics of the platform on massive legs (module docs, "Massive
/// legs"): `(v̇, ω̇)` under the slide forces `S_i` [N] (per leg, the axial
/// force of the cylinder body on the piston body: piston force plus end stop
/// minus friction), gravity, and the legs' inertia and weight through the
/// full platform joint reactions. `kinematics` is [`inverse_kinematics`] at
/// `pose`. The forward counterpart of [`crate::design::inverse_dynamics`]:
/// that returns piston forces `S_i + F_fr,i` at the accelerations found here.
/// NaN accelerations if the system cannot be factored (non-finite input).
///
/// [`inverse_kinematics`]: crate::kinematics::inverse_kinematics
#[inline]
pub fn platform_acceleration_with_legs(
    body: &MassProperties,
    legs: &LegInertia,
    kinematics: &Legs,
    pose: &Pose,
    twist: &Twist,
    slide_forces: &Vec6,
) -> LegInertiaAcceleration {
    let (v, w) = (twist.linear, twist.angular);
    let g = Vec3::new(0.0, 0.0, GRAVITY);
    let (mc, mp, rc, dp) = (legs.cylinder_mass, legs.piston_mass, legs.cylinder_centre, legs.piston_centre);
    let inertia_legs = legs.cylinder_inertia + legs.piston_inertia;
    // each leg: f_i = f0_i − K_i a_T,i at its top joint, a_T,i = E_i x + c_i,
    // K = k_t I + (m_p − k_t) u uᵀ, so Eᵀ K E = k_t Eᵀ E + (m_p − k_t) j jᵀ
    // with j = Eᵀ u = [u; r × u] the leg's Jacobian row
    let mut mass = [[0.0; 6]; 6];
    let mut k_sum = 0.0;
    let mut kr_sum = Vec3::zeros();
    let mut krr_sum = Mat3::zeros();
    let (mut force, mut moment) = (Vec3::zeros(), Vec3::zeros());
    let mut axial0 = [0.0; 6];
    let mut bias_top = [Vec3::zeros(); 6];
    for i in 0..6 {
        let (r, u, l) = (kinematics.arms_w[i], kinematics.directions[i], kinematics.lengths[i]);
        let v_top = v + w.cross(&r);
        let ld = u.dot(&v_top);
        let ud = (v_top - ld * u) / l;
        let c = w.cross(&w.cross(&r));
        let rp = l - dp;
        // second and first moments of the leg about its base joint
        let j_b = mc * rc * rc + mp * rp * rp + inertia_legs;
        let s_b = mc * rc + mp * rp;
        let kt = j_b / (l * l);
        let coef = mp - kt;
        let ug = u.z * GRAVITY;
        axial0[i] = slide_forces[i] - mp * (dp * ud.norm_squared() + ug);
        let g_perp = g - ug * u;
        let k_c = kt * c + (coef * u.dot(&c)) * u;
        let f = axial0[i] * u - (s_b / l) * g_perp + (2.0 * ld / l) * (j_b / l - mp * rp) * ud - k_c;
        force += f;
        moment += r.cross(&f);
        let n = r.cross(&u);
        let j = [u.x, u.y, u.z, n.x, n.y, n.z];
        for (row, ja) in mass.iter_mut().zip(j) {
            let cj = coef * ja;
            for (m, jb) in row.iter_mut().zip(j) {
                *m += cj * jb;
            }
        }
        k_sum += kt;
        kr_sum += kt * r;
        krr_sum += kt * (Mat3::from_diagonal_element(r.norm_squared()) - r * r.transpose());
        bias_top[i] = c;
    }
    // Σ k_t Eᵀ E = [Σk_t I, −[Σk_t r]×; [Σk_t r]×, Σ k_t (|r|² I − r rᵀ)], plus the platform's M
    let i_w = body.inertia_w(&pose.orientation);
    let kr = skew(&kr_sum);
    for a in 0..3 {
        mass[a][a] += body.mass + k_sum;
        for b in 0..3 {
            mass[a][b + 3] -= kr[(a, b)];
            mass[a + 3][b] += kr[(a, b)];
            mass[a + 3][b + 3] += krr_sum[(a, b)] + i_w[(a, b)];
        }
    }
    // and its bias h = [m g e_z; ω × I_W ω]
    force.z -= body.mass * GRAVITY;
    moment -= w.cross(&(i_w * w));
    let mut lu = Lu6::identity();
    let x = if lu.refactor(&mass, 1.0) {
        lu.solve_array(&[force.x, force.y, force.z, moment.x, moment.y, moment.z])
    } else {
        [f64::NAN; 6]
    };
    let linear = Vec3::new(x[0], x[1], x[2]);
    let angular = Vec3::new(x[3], x[4], x[5]);
    // the piston body's axial balance at the solved accelerations
    let axial_forces = Vec6::from_fn(|i, _| {
        let r = kinematics.arms_w[i];
        let a_top = linear + angular.cross(&r) + bias_top[i];
        axial0[i] - mp * kinematics.directions[i].dot(&a_top)
    });
    LegInertiaAcceleration { linear, angular, axial_forces }
}

/// The Euler-angle (Z-Y-Z) view of the dynamics in generalised coordinates
/// `x = (x, y, z, p, q, r)`: `M(x) ẍ + V(x, ẋ) + G(x) = Γᵀ [f; n]`, where
/// `Γ = diag(I₃, T)` maps `ẋ` to the twist (`ω = T(p, q) [ṗ, q̇, ṙ]`).
///
/// Derived from the Newton–Euler model, not transcribed from [D&P] A.1–A.3
/// (whose misprints docs/model.md §3 lists). Singular at `q = 0`, where T loses rank.
#[derive(Clone, Copy, Debug)]
pub struct EulerView {
    /// `M(x)` ([D&P] A.1a, A.2)
    pub mass_matrix: Mat6,
    /// `V(x, ẋ)` ([D&P] A.1b, A.3)
    pub velocity_terms: Vec6,
    /// `G(x) = (0, 0, m g, 0, 0, 0)` ([D&P] A.1c corrected)
    pub gravity: Vec6,
    /// `Γ`: generalised velocities to the twist `[v; ω]`
    pub twist_map: Mat6,
}

/// `T(p, q)`: Z-Y-Z angle rates to the angular velocity in W:
/// `ω = ṗ e_z + q̇ Rz(p) e_y + ṙ Rz(p) Ry(q) e_z`.
pub fn euler_zyz_rate_matrix(p: f64, q: f64) -> Mat3 {
    let (sp, cp) = p.sin_cos();
    let (sq, cq) = q.sin_cos();
    Mat3::new(0.0, -sp, cp * sq, 0.0, cp, sp * sq, 1.0, 0.0, cq)
}

/// `Ṫ(p, q)` for angle rates `(ṗ, q̇)`.
pub fn euler_zyz_rate_matrix_dot(p: f64, q: f64, pd: f64, qd: f64) -> Mat3 {
    let (sp, cp) = p.sin_cos();
    let (sq, cq) = q.sin_cos();
    Mat3::new(
        0.0,
        -cp * pd,
        -sp * pd * sq + cp * cq * qd,
        0.0,
        -sp * pd,
        cp * pd * sq + sp * cq * qd,
        0.0,
        0.0,
        -sq * qd,
    )
}

/// The Euler-angle view at position `x`, Z-Y-Z angles `angles`, and rates
/// `x_dot` (linear velocity, then the three angle rates).
pub fn euler_view(body: &MassProperties, position: &Vec3, angles: [f64; 3], x_dot: &Vec6) -> EulerView {
    let pose = Pose::from_euler_zyz(*position, angles);
    let i_w = body.inertia_w(&pose.orientation);
    let t = euler_zyz_rate_matrix(angles[0], angles[1]);
    let rates = Vec3::new(x_dot[3], x_dot[4], x_dot[5]);
    let t_dot = euler_zyz_rate_matrix_dot(angles[0], angles[1], rates[0], rates[1]);
    let omega = t * rates;
    let mut mass_matrix = Mat6::zeros();
    mass_matrix.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * body.mass));
    mass_matrix.fixed_view_mut::<3, 3>(3, 3).copy_from(&(t.transpose() * i_w * t));
    // Tᵀ (I_W Ṫ θ̇ + ω × I_W ω): Newton–Euler projected on the angle rates
    let v_rot = t.transpose() * (i_w * (t_dot * rates) + omega.cross(&(i_w * omega)));
    let velocity_terms = Vec6::new(0.0, 0.0, 0.0, v_rot.x, v_rot.y, v_rot.z);
    let gravity = Vec6::new(0.0, 0.0, body.mass * GRAVITY, 0.0, 0.0, 0.0);
    let mut twist_map = Mat6::identity();
    twist_map.fixed_view_mut::<3, 3>(3, 3).copy_from(&t);
    EulerView { mass_matrix, velocity_terms, gravity, twist_map }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::so3_exp;

    fn body() -> MassProperties {
        MassProperties::new(300.0, Mat3::new(25.0, 1.0, -0.5, 1.0, 30.0, 0.3, -0.5, 0.3, 50.0)).unwrap()
    }

    #[test]
    fn inverse_dynamics_inverts_forward() {
        let b = body();
        let pose = Pose::new(Vec3::new(0.1, 0.0, 1.2), so3_exp(&Vec3::new(0.2, -0.3, 0.4)));
        let tw = Twist::new(Vec3::new(0.3, -0.1, 0.2), Vec3::new(1.0, -2.0, 0.5));
        let w = Vec6::new(10.0, -20.0, 3000.0, 5.0, -7.0, 11.0);
        let (vd, wd) = platform_acceleration(&b, &pose, &tw, &w);
        assert!((required_wrench(&b, &pose, &tw, &vd, &wd) - w).norm() < 1e-9);
    }

    #[test]
    fn mass_matrix_entry_by_hand() {
        // docs/model.md §3: M(5,5) = Ixx sin² r + Iyy cos² r (A.2c printed with sin 2r)
        let b = MassProperties::diagonal(300.0, [20.0, 30.0, 50.0]).unwrap();
        let r = 0.7;
        let ev = euler_view(&b, &Vec3::zeros(), [0.3, 0.5, r], &Vec6::zeros());
        let want = 20.0 * r.sin().powi(2) + 30.0 * r.cos().powi(2);
        assert!((ev.mass_matrix[(4, 4)] - want).abs() < 1e-12);
        // M(6,6) = Izz, and gravity on z (A.1c corrected)
        assert!((ev.mass_matrix[(5, 5)] - 50.0).abs() < 1e-12);
        assert_eq!(ev.gravity[2], 300.0 * GRAVITY);
    }

    /// V from the Christoffel symbols of M(x) by central differences: an
    /// independent derivation from the kinetic energy alone.
    #[test]
    fn velocity_terms_match_christoffel_symbols() {
        let b = body();
        let x = [0.1, -0.2, 1.3, 0.4, 0.6, -0.3];
        let xd = Vec6::new(0.2, 0.1, -0.3, 0.7, -0.5, 0.9);
        let m_at =
            |x: &[f64; 6]| euler_view(&b, &Vec3::new(x[0], x[1], x[2]), [x[3], x[4], x[5]], &Vec6::zeros()).mass_matrix;
        let h = 1e-6;
        let mut dm = [Mat6::zeros(); 6];
        for k in 0..6 {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            dm[k] = (m_at(&xp) - m_at(&xm)) / (2.0 * h);
        }
        let mut v = Vec6::zeros();
        for k in 0..6 {
            for i in 0..6 {
                for j in 0..6 {
                    v[k] += (dm[i][(k, j)] - 0.5 * dm[k][(i, j)]) * xd[i] * xd[j];
                }
            }
        }
        let ev = euler_view(&b, &Vec3::new(x[0], x[1], x[2]), [x[3], x[4], x[5]], &xd);
        assert!((ev.velocity_terms - v).norm() < 1e-6, "{} vs {}", ev.velocity_terms, v);
    }

    #[test]
    fn rejects_bad_bodies() {
        assert_eq!(MassProperties::diagonal(0.0, [1.0, 1.0, 1.0]).unwrap_err().field, "mass");
        assert_eq!(MassProperties::diagonal(1.0, [1.0, 1.0, 3.0]).unwrap_err().field, "inertia");
        assert_eq!(MassProperties::diagonal(1.0, [1.0, -1.0, 1.0]).unwrap_err().field, "inertia");
        assert_eq!(MassProperties::diagonal(1.0, [f64::NAN, 1.0, 1.0]).unwrap_err().field, "inertia[0][0]");
        let mut m = Mat3::identity();
        m[(0, 1)] = 0.5;
        assert_eq!(MassProperties::new(1.0, m).unwrap_err().field, "inertia");
    }
}
