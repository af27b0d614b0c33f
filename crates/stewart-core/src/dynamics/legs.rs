//! Massive legs (docs/model.md §5, [Bose] eq. 11, 13): the forward dynamics of
//! the platform on them and its inverse.
//!
//! # Forward dynamics
//!
//! With [`LegInertia`] (docs/model.md §5, [Bose] eq. 11, 13) each leg is a
//! cylinder body pivoting about its base joint `B` (mass `m_c`, centre at
//! `r_c` from `B`) and a piston body sliding in it (`m_p`, centre at `d_p`
//! from the top joint `T`, i.e. at `r_p = l − d_p` from `B`), with transverse
//! inertia `I_c + I_p` about their centres. The joints pass forces only. The
//! forward dynamics ([`platform_acceleration_with_legs`]) is the exact
//! inverse of the inverse dynamics ([`inverse_dynamics`], "Inverse dynamics"
//! below), rewritten in the platform accelerations `x = [a; α]`:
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
//!
//! # Inverse dynamics
//!
//! At one sample of a desired motion (pose, twist `[v; ω]`, accelerations
//! `(a, α)`, all in W):
//!
//! 1. **Kinematics** ([Bose] eq. 3–9, docs/model.md §4). Leg `i` runs from the
//!    base joint centre `B_i` to the platform joint centre `T_i = p + R b_i`;
//!    `l_i = |T_i − B_i|`, `u_i` the unit leg axis; joint angles at both
//!    ends against the neutral leg axis ([Bose] eq. 6d–6e). The platform
//!    joint moves with `v_T = v + ω × r`, `a_T = a + α × r + ω × (ω × r)`
//!    (`r = R b_i`, [Bose] eq. 9a, 13d); then
//!    `l̇ = u·v_T`, `u̇ = (v_T − l̇ u)/l`, `l̈ = u·a_T + l |u̇|²`,
//!    `ü = (a_T − l̈ u − 2 l̇ u̇)/l`.
//! 2. **Leg inertia** ([Bose] eq. 11, 13; docs/model.md §5). Each leg is a
//!    cylinder body pivoting about `B` (mass `m_c`, centre at `r_c` from `B`,
//!    transverse inertia `I_c` about its centre) and a piston body sliding in
//!    it (`m_p`, centre at `d_p` from `T`, i.e. at `r_p = l − d_p` from `B`,
//!    `I_p`). Body accelerations: `a_c = r_c ü`,
//!    `a_p = l̈ u + 2 l̇ u̇ + r_p ü`. The joints pass forces only (a
//!    spherical joint at `T`, a universal joint at `B` whose only torque is
//!    about the leg axis, where the bodies have no inertia). The moment of the
//!    whole leg about the fixed point `B`,
//!    `M_B = u × [m_c r_c (a_c + g e_z) + m_p r_p (a_p + g e_z)] + (I_c + I_p) u × ü`,
//!    must come from the platform's force at `T`: its transverse part is
//!    `R_⊥ = (M_B × u)/l`. The axial balance of the piston body gives the
//!    axial force of the leg on the platform
//!    `F_i = F_p,i − F_fr(l̇_i) − m_p (a_p·u + g u_z)` ([Bose] eq. 11 with the
//!    piston's weight added), `F_p = A1 p1 − A2 p2` the piston force.
//!    The full force of leg `i` on the platform is `F_i u_i − R_⊥,i`.
//!    [Bose] eq. 13a instead sums the lumped bodies' transverse inertia
//!    forces; that is the force balance of the leg with no share carried by
//!    the base joint, which the moment balance about `B` corrects.
//! 3. **Platform inverse dynamics** ([Bose] eq. 16, docs/model.md §5). With the
//!    required wrench `W = [m (a + g e_z); I_W α + ω × I_W ω]`
//!    ([`required_wrench`]) and the legs' transverse forces
//!    `W_⊥ = Σ [−R_⊥,i; r_i × (−R_⊥,i)]`, the axial forces are
//!    `F = J⁻ᵀ (W − W_⊥)`; the piston forces follow from step 2, the base
//!    joint reactions from the leg's force balance
//!    `R_B = Σ m (a + g e_z) + (force of the leg on the platform)`.

use super::rigid_body::{GRAVITY, MassProperties, required_wrench};
use crate::error::{ParameterError, non_negative};
use crate::kinematics::{Geometry, Legs, Pose, Twist, inverse_kinematics};
use crate::math::{Lu6, Mat3, Mat6, Vec3, Vec6, skew};
use crate::trajectory::DesiredMotion;
use serde::Serialize;

/// Mass properties of one leg ([Bose] eq. 13; the same for all six): a
/// cylinder body pivoting about the base joint and a piston body sliding in
/// it, each a body on the leg axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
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
    /// massless path of [`platform_acceleration`](super::platform_acceleration) unchanged.
    #[inline]
    pub fn is_massless(&self) -> bool {
        self.cylinder_mass == 0.0
            && self.piston_mass == 0.0
            && self.cylinder_inertia == 0.0
            && self.piston_inertia == 0.0
    }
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
/// `pose`. The forward counterpart of [`inverse_dynamics`]:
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

/// The mass matrix of the platform with its legs in the platform's
/// accelerations `x = [a; α]` (W): `M + Σ Eᵀ K E` of the module docs, with
/// `M = diag(m I, I_W)`, `E = [I, −[r]×]` and the leg's effective mass at its
/// top joint `K = m_p u uᵀ + (J_B/l²)(I − u uᵀ)`; `diag(m I, I_W)` alone on
/// massless legs. The slide forces `S` then drive `x` as `Jᵀ S` does (the
/// platform's equation in the module docs); for analysis, not a hot path:
/// each leg's `Eᵀ K E` is formed in full.
pub fn mass_matrix(body: &MassProperties, legs: &LegInertia, kinematics: &Legs, pose: &Pose) -> Mat6 {
    let mut m = Mat6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::from_diagonal_element(body.mass()));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&body.inertia_w(&pose.orientation));
    if legs.is_massless() {
        return m;
    }
    for i in 0..6 {
        let (r, u, l) = (kinematics.arms_w[i], kinematics.directions[i], kinematics.lengths[i]);
        let rp = l - legs.piston_centre;
        let j_b = legs.cylinder_mass * legs.cylinder_centre.powi(2)
            + legs.piston_mass * rp * rp
            + legs.cylinder_inertia
            + legs.piston_inertia;
        let axial = u * u.transpose();
        let k = legs.piston_mass * axial + (j_b / (l * l)) * (Mat3::identity() - axial);
        let mut e = nalgebra::Matrix3x6::<f64>::zeros();
        e.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
        e.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&r)));
        m += e.transpose() * k * e;
    }
    m
}

/// Loads of the six legs at one sample of a motion (step 1–3 of the module
/// docs). Forces in W [N]; "on the platform" means exerted by the leg on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegDynamics {
    /// leg lengths `l` [m]
    pub lengths: Vec6,
    /// leg speeds `l̇` [m/s]
    pub speeds: Vec6,
    /// leg accelerations `l̈` [m/s²]
    pub accelerations: Vec6,
    /// unit leg axes `u`, base → platform, in W
    pub directions: [Vec3; 6],
    /// axial force of each leg on the platform `F_i` [N] (positive pushes)
    pub axial_forces: Vec6,
    /// friction force, signed like the leg speed [N]
    pub friction_forces: Vec6,
    /// piston force the oil must deliver, `F_i + F_fr + m_p (a_p·u + g u_z)` [N]
    pub piston_forces: Vec6,
    /// transverse force of each leg on the platform (perpendicular to `u`) [N], in W
    pub transverse_forces_w: [Vec3; 6],
    /// full force of each leg on the platform, through the platform joint [N], in W
    pub platform_joint_forces_w: [Vec3; 6],
    /// force of the base on each leg, through the base joint [N], in W
    pub base_joint_forces_w: [Vec3; 6],
}

/// Inverse dynamics of the platform on massive legs (module docs, "Inverse dynamics",
/// steps 1–3). `friction` is the friction force of a leg at a leg speed [N], signed
/// like the speed (e.g. `|v| friction.force(v)`). `None` at a singular pose
/// (the Jacobian cannot be factored).
pub fn inverse_dynamics(
    geometry: &Geometry,
    body: &MassProperties,
    friction: impl Fn(f64) -> f64,
    legs: &LegInertia,
    motion: &DesiredMotion,
) -> Option<LegDynamics> {
    let kin = inverse_kinematics(geometry, &motion.pose);
    let v = motion.twist.linear;
    let w = motion.twist.angular;
    let a = motion.linear_acceleration;
    let alpha = motion.angular_acceleration;
    let g = Vec3::new(0.0, 0.0, GRAVITY);
    let mut out = LegDynamics {
        lengths: Vec6::zeros(),
        speeds: Vec6::zeros(),
        accelerations: Vec6::zeros(),
        directions: kin.directions,
        axial_forces: Vec6::zeros(),
        friction_forces: Vec6::zeros(),
        piston_forces: Vec6::zeros(),
        transverse_forces_w: [Vec3::zeros(); 6],
        platform_joint_forces_w: [Vec3::zeros(); 6],
        base_joint_forces_w: [Vec3::zeros(); 6],
    };
    let mut piston_axial = Vec6::zeros();
    let mut momentum_rate = [Vec3::zeros(); 6];
    let mut wrench_transverse = Vec6::zeros();
    for i in 0..6 {
        // kinematics of the leg from the motion of its platform joint
        let r = kin.arms_w[i];
        let top = motion.pose.position + r;
        let v_top = v + w.cross(&r);
        let a_top = a + alpha.cross(&r) + w.cross(&w.cross(&r));
        let d = top - geometry.base_joints()[i];
        let l = d.norm();
        let u = d / l;
        let ld = u.dot(&v_top);
        let ud = (v_top - ld * u) / l;
        let ldd = u.dot(&a_top) + l * ud.norm_squared();
        let udd = (a_top - ldd * u - 2.0 * ld * ud) / l;
        out.lengths[i] = l;
        out.speeds[i] = ld;
        out.accelerations[i] = ldd;
        // the two bodies: moment about the base joint, then the transverse reaction at the top
        let rc = legs.cylinder_centre;
        let rp = l - legs.piston_centre;
        let a_c = rc * udd;
        let a_p = ldd * u + 2.0 * ld * ud + rp * udd;
        let (mc, mp) = (legs.cylinder_mass, legs.piston_mass);
        let moment_b = u.cross(&(mc * rc * (a_c + g) + mp * rp * (a_p + g)))
            + (legs.cylinder_inertia + legs.piston_inertia) * u.cross(&udd);
        // the platform's force on the leg at T, perpendicular part; the leg pushes back with its negative
        let transverse = -moment_b.cross(&u) / l;
        out.transverse_forces_w[i] = transverse;
        piston_axial[i] = mp * (a_p + g).dot(&u);
        momentum_rate[i] = mc * (a_c + g) + mp * (a_p + g);
        let n = r.cross(&transverse);
        wrench_transverse += Vec6::new(transverse.x, transverse.y, transverse.z, n.x, n.y, n.z);
    }
    // platform: Jᵀ F = W − W_⊥
    let wrench = required_wrench(body, &motion.pose, &motion.twist, &a, &alpha);
    let lu = Lu6::new(&kin.jacobian())?;
    let axial = lu.solve_transpose(&(wrench - wrench_transverse));
    if !axial.iter().all(|f| f.is_finite()) {
        return None;
    }
    for i in 0..6 {
        let u = kin.directions[i];
        out.axial_forces[i] = axial[i];
        out.friction_forces[i] = friction(out.speeds[i]);
        out.piston_forces[i] = axial[i] + out.friction_forces[i] + piston_axial[i];
        let on_platform = axial[i] * u + out.transverse_forces_w[i];
        out.platform_joint_forces_w[i] = on_platform;
        out.base_joint_forces_w[i] = momentum_rate[i] + on_platform;
    }
    Some(out)
}
