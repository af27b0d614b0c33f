//! Joint angles ([Bose] eq. 6d–6e) and the stroke and joint-angle limits of
//! a pose (docs/model.md §4).

use super::geometry::Geometry;
use super::ik::{inverse_kinematics, leg_lengths};
use super::pose::Pose;
use crate::math::{Vec3, Vec6};
use thiserror::Error;

/// Angles at both ends of each leg [rad] ([Bose] eq. 6d–6e, docs/model.md §4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointAngles {
    /// angle between the leg axis and the base joint's arm (the neutral leg axis, fixed in W)
    pub base: [f64; 6],
    /// angle between the leg axis and the platform joint's arm (the neutral leg axis, moving with R)
    pub platform: [f64; 6],
}

/// Angle between two unit vectors, accurate near 0 (atan2 of |cross|, dot).
#[inline]
fn angle_between(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Joint angles at `pose`; zero at the neutral pose.
pub fn joint_angles(geometry: &Geometry, pose: &Pose) -> JointAngles {
    let legs = inverse_kinematics(geometry, pose);
    // the platform arm is fixed in P, along the neutral axis expressed there
    let r_rel = pose.orientation * geometry.neutral().orientation.inverse();
    let mut out = JointAngles { base: [0.0; 6], platform: [0.0; 6] };
    for i in 0..6 {
        let u0 = geometry.neutral_directions()[i];
        out.base[i] = angle_between(&legs.directions[i], &u0);
        out.platform[i] = angle_between(&legs.directions[i], &(r_rel * u0));
    }
    out
}

/// Which end of a leg a joint angle belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointEnd {
    Base,
    Platform,
}

impl std::fmt::Display for JointEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            JointEnd::Base => "base",
            JointEnd::Platform => "platform",
        })
    }
}

/// A pose breaks a mechanical limit. `leg` is the index 0..5; messages name
/// the leg L1..L6.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum LimitError {
    #[error("L{} length {length:.6} m is outside the stroke [{min:.6}, {max:.6}] m", leg + 1)]
    Stroke { leg: usize, length: f64, min: f64, max: f64 },
    #[error("L{} {end} joint angle {angle:.6} rad exceeds its limit {limit:.6} rad", leg + 1)]
    Joint { leg: usize, end: JointEnd, angle: f64, limit: f64 },
}

/// Check leg lengths against the stroke `[l_min, l_min + stroke]`.
pub fn check_stroke(geometry: &Geometry, lengths: &Vec6) -> Result<(), LimitError> {
    let (min, max) = (geometry.min_length(), geometry.max_length());
    for leg in 0..6 {
        let length = lengths[leg];
        if !(length >= min && length <= max) {
            return Err(LimitError::Stroke { leg, length, min, max });
        }
    }
    Ok(())
}

/// Check stroke and (when the geometry has them) joint-angle limits at a pose.
pub fn check_limits(geometry: &Geometry, pose: &Pose) -> Result<(), LimitError> {
    check_stroke(geometry, &leg_lengths(geometry, pose))?;
    if let Some(lim) = geometry.joint_limits() {
        let ja = joint_angles(geometry, pose);
        for leg in 0..6 {
            if ja.base[leg] > lim.base {
                return Err(LimitError::Joint { leg, end: JointEnd::Base, angle: ja.base[leg], limit: lim.base });
            }
            if ja.platform[leg] > lim.platform {
                return Err(LimitError::Joint {
                    leg,
                    end: JointEnd::Platform,
                    angle: ja.platform[leg],
                    limit: lim.platform,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;

    #[test]
    fn joint_angles_zero_at_neutral_and_by_hand() {
        let g = Geometry::bose(0.2).unwrap();
        let ja = joint_angles(&g, g.neutral());
        assert!(ja.base.iter().chain(ja.platform.iter()).all(|a| a.abs() < 1e-7));
        // a pure heave by h: the leg u0 l0 + h e_z, so angle = atan2(|u0 × e_z| h, l0 + h u0·e_z)
        let h = 0.05;
        let pose = Pose::from_position(g.neutral().position + Vec3::new(0.0, 0.0, h));
        let ja = joint_angles(&g, &pose);
        let l0 = leg_lengths(&g, g.neutral())[0];
        let u0 = g.neutral_directions()[0];
        let want = (u0.cross(&Vec3::z()).norm() * h).atan2(l0 + h * u0.z);
        assert!((ja.base[0] - want).abs() < 1e-12);
        // pure translation: the platform arm stays parallel to the base arm
        assert!((ja.platform[0] - want).abs() < 1e-12);
    }

    #[test]
    fn limit_checks() {
        let g = Geometry::bose(0.2).unwrap();
        assert!(check_limits(&g, g.neutral()).is_ok());
        let up = Pose::from_position(g.neutral().position + Vec3::new(0.0, 0.0, 0.3));
        assert!(matches!(check_limits(&g, &up), Err(LimitError::Stroke { .. })));
        let tilted = Pose::new(g.neutral().position, Quat::from_axis_angle(&Vec3::x_axis(), 0.9));
        assert!(check_limits(&g, &tilted).is_err());
        let mut l = leg_lengths(&g, g.neutral());
        l[4] = g.max_length() + 1e-3;
        assert!(matches!(check_stroke(&g, &l), Err(LimitError::Stroke { leg: 4, .. })));
    }
}
