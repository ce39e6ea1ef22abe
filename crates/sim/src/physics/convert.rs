//! Conversions at the edge between the domain (nalgebra, f64, millimetres) and rapier3d
//! (glam, f32, metres).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};

/// Millimetres to rapier's metres.
pub fn mm_to_m(v: f64) -> f32 {
    (v / 1000.0) as f32
}

/// A position in mm to a rapier vector in metres.
pub fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(mm_to_m(v.x), mm_to_m(v.y), mm_to_m(v.z))
}

/// A rapier vector in metres to mm.
pub fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(
        f64::from(v.x) * 1000.0,
        f64::from(v.y) * 1000.0,
        f64::from(v.z) * 1000.0,
    )
}

/// A pose in mm to a rapier pose in metres.
pub fn pose_to_rapier(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.quaternion();
    Pose::from_parts(
        vec_to_rapier(&p.translation.vector),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// A rapier pose in metres to mm.
pub fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::from(vec_from_rapier(p.translation)),
        UnitQuaternion::from_quaternion(Quaternion::new(
            f64::from(r.w),
            f64::from(r.x),
            f64::from(r.y),
            f64::from(r.z),
        )),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_survive_the_round_trip() {
        let p = Isometry3::from_parts(
            Translation3::new(120.0, -45.5, 19.0),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 1.3),
        );
        let back = pose_from_rapier(&pose_to_rapier(&p));
        assert!((back.translation.vector - p.translation.vector).norm() < 1e-3);
        assert!(back.rotation.angle_to(&p.rotation) < 1e-6);
    }
}
