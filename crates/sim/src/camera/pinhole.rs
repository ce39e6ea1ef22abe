//! The pinhole model of the simulated Kinect's two cameras: pose in the world and
//! intrinsics. Camera frame as in OpenCV: x right in the image, y down, z along the view.

use crate::config::SimConfig;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Image width of both cameras, pixels.
pub const WIDTH: u32 = 640;
/// Image height of both cameras, pixels.
pub const HEIGHT: u32 = 480;

/// One pinhole camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pinhole {
    /// Camera-to-world pose, mm.
    pub pose: Isometry3<f64>,
    /// World-to-camera, mm (the inverse of `pose`, kept for speed).
    pub view: Isometry3<f64>,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

/// A camera's pose and intrinsics as written to `scene.toml`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraRecord {
    /// Optical centre in the world, mm.
    pub position_mm: [f64; 3],
    /// Camera-to-world rotation, row-major (columns: the camera's x, y, z in the world).
    pub rotation: [[f64; 3]; 3],
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Pinhole {
    /// A camera at `pose` with the given intrinsics.
    pub fn new(pose: Isometry3<f64>, fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        Pinhole {
            pose,
            view: pose.inverse(),
            fx,
            fy,
            cx,
            cy,
        }
    }

    /// The RGB camera of `sim.toml`: looking straight down, image x along world x turned by
    /// the yaw, image y towards the operator (world -y).
    pub fn rgb(cfg: &SimConfig) -> Self {
        let c = &cfg.camera;
        let (s, k) = c.yaw_deg.to_radians().sin_cos();
        let x = Vector3::new(k, s, 0.0);
        let y = Vector3::new(s, -k, 0.0);
        let z = Vector3::new(0.0, 0.0, -1.0);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        let pose = Isometry3::from_parts(
            Translation3::new(c.x_mm, c.y_mm, c.height_mm),
            UnitQuaternion::from_rotation_matrix(&r),
        );
        Pinhole::new(pose, c.fx, c.fy, c.cx, c.cy)
    }

    /// The depth camera: the RGB camera's orientation, offset in its image plane.
    pub fn depth(cfg: &SimConfig) -> Self {
        let rgb = Self::rgb(cfg);
        let d = &cfg.depth_camera;
        let pose = rgb.pose * Translation3::new(d.offset_x_mm, d.offset_y_mm, 0.0);
        Pinhole::new(pose, d.fx, d.fy, d.cx, d.cy)
    }

    /// A world point in the camera frame, mm.
    pub fn to_camera(&self, p: &Vector3<f64>) -> Vector3<f64> {
        (self.view * Point3::from(*p)).coords
    }

    /// Pixel coordinates (u, v) and depth z (mm) of a world point.
    pub fn project(&self, p: &Vector3<f64>) -> (f64, f64, f64) {
        let c = self.to_camera(p);
        (
            self.fx * c.x / c.z + self.cx,
            self.fy * c.y / c.z + self.cy,
            c.z,
        )
    }

    /// The world point seen at pixel (u, v) at depth z (mm).
    pub fn unproject(&self, u: f64, v: f64, z_mm: f64) -> Vector3<f64> {
        self.unproject_ray(self.ray_x(u), self.ray_y(v), z_mm)
    }

    /// Image column u as x/z of the rays through it (the first step of [`Self::unproject`],
    /// for tabulating per column: same value, bit for bit).
    pub fn ray_x(&self, u: f64) -> f64 {
        (u - self.cx) / self.fx
    }

    /// Image row v as y/z of the rays through it (see [`Self::ray_x`]).
    pub fn ray_y(&self, v: f64) -> f64 {
        (v - self.cy) / self.fy
    }

    /// The world point at depth z (mm) on the ray with x/z `ray_x` and y/z `ray_y`.
    pub fn unproject_ray(&self, ray_x: f64, ray_y: f64, z_mm: f64) -> Vector3<f64> {
        let c = Vector3::new(ray_x * z_mm, ray_y * z_mm, z_mm);
        (self.pose * Point3::from(c)).coords
    }

    /// For `scene.toml`.
    pub fn record(&self) -> CameraRecord {
        let r = self.pose.rotation.to_rotation_matrix();
        let round = |v: f64| (v * 1e6).round() / 1e6;
        CameraRecord {
            position_mm: [
                round(self.pose.translation.x),
                round(self.pose.translation.y),
                round(self.pose.translation.z),
            ],
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| round(r[(i, j)]))),
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
            width: WIDTH,
            height: HEIGHT,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn board_centre_projects_near_the_principal_point_and_back() {
        let cfg = SimConfig::builtin();
        let cam = Pinhole::rgb(&cfg);
        let (u, v, z) = cam.project(&Vector3::new(0.0, 0.0, 0.0));
        assert!((z - 950.0).abs() < 1e-9);
        // The camera sits 32 mm towards +y: the base appears below the principal point.
        assert!(
            v > cfg.camera.cy + 10.0 && (u - cfg.camera.cx).abs() < 10.0,
            "{u} {v}"
        );
        let p = cam.unproject(u, v, z);
        assert!(p.norm() < 1e-9);
        // World +x is image right, world +y is image up.
        let (u2, v2, _) = cam.project(&Vector3::new(100.0, 0.0, 0.0));
        let (u3, v3, _) = cam.project(&Vector3::new(0.0, 100.0, 0.0));
        assert!(u2 > u + 50.0 && (v2 - v).abs() < 2.0);
        assert!(v3 < v - 50.0 && (u3 - u).abs() < 2.0);
    }

    #[test]
    fn depth_to_rgb_mapping_is_about_the_real_affine() {
        // ARM.md: depth-to-RGB affine about [[0.926, -0.0016, -3.20], [-0.0098, 0.933, 41.6]]
        // for points on the board.
        let cfg = SimConfig::builtin();
        let (rgb, depth) = (Pinhole::rgb(&cfg), Pinhole::depth(&cfg));
        let map = |x: f64, y: f64| {
            let p = Vector3::new(x, y, 0.0);
            (depth.project(&p), rgb.project(&p))
        };
        for (x, y) in [(-200.0, -150.0), (0.0, 0.0), (250.0, 120.0)] {
            let ((ud, vd, _), (ur, vr, _)) = map(x, y);
            let u_aff = 0.926 * ud - 0.0016 * vd - 3.20;
            let v_aff = -0.0098 * ud + 0.933 * vd + 41.6;
            assert!(
                (u_aff - ur).abs() < 6.0 && (v_aff - vr).abs() < 6.0,
                "{x},{y}"
            );
        }
    }
}
