//! Forward kinematics from a standard Denavit-Hartenberg table.
//!
//! Each link's transform is `Rz(theta) Tz(d) Tx(a) Rx(alpha)` with `theta = offset + q` for a
//! joint link (q the joint angle) or `theta = offset` for a fixed link. The tip is the origin
//! of the last frame, its x axis the tool's pointing direction.
//!
//! Pitch convention (used by FK and IK alike): the tool's angle *below the horizontal* in
//! the arm's vertical plane. 0 = tool horizontal pointing away from the base axis, +90 deg =
//! tool pointing straight down, -90 deg = straight up (all joints zero). Roll is the gripper
//! roll joint's angle about the tool axis.

use super::joint::{Joint, JointVector};
use nalgebra::{Matrix4, Vector3};
use serde::Serialize;

/// One row of the DH table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLink {
    /// Twist about the new x axis, radians.
    pub alpha_rad: f64,
    /// Length along the new x axis, mm.
    pub a_mm: f64,
    /// Offset along the old z axis, mm.
    pub d_mm: f64,
    /// Constant added to the joint angle, radians.
    pub theta_offset_rad: f64,
    /// The joint whose angle this link's theta follows; `None` for a fixed link.
    pub joint: Option<Joint>,
}

impl DhLink {
    /// The homogeneous transform of this link for the given joint angles.
    pub fn transform(&self, q: &JointVector) -> Matrix4<f64> {
        let theta = self.theta_offset_rad + self.joint.map_or(0.0, |j| q[j.index()]);
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = self.alpha_rad.sin_cos();
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            self.a_mm * ct,
            st,
            ct * ca,
            -ct * sa,
            self.a_mm * st,
            0.0,
            sa,
            ca,
            self.d_mm,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

/// The tool's pose in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    /// Tip x, mm.
    pub x_mm: f64,
    /// Tip y, mm.
    pub y_mm: f64,
    /// Tip z, mm (board surface is 0).
    pub z_mm: f64,
    /// Tool angle below the horizontal in the arm plane, radians (see module docs).
    pub pitch_rad: f64,
    /// Gripper roll about the tool axis, radians.
    pub roll_rad: f64,
}

impl Pose {
    /// Tip position as a vector, mm.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x_mm, self.y_mm, self.z_mm)
    }
}

/// A serial chain of DH links.
#[derive(Debug, Clone, PartialEq)]
pub struct DhChain {
    /// Links from the base to the tool.
    pub links: Vec<DhLink>,
}

impl DhChain {
    /// The transform of every frame, base to tool (one per link).
    pub fn frames(&self, q: &JointVector) -> Vec<Matrix4<f64>> {
        let mut t = Matrix4::identity();
        self.links
            .iter()
            .map(|l| {
                t *= l.transform(q);
                t
            })
            .collect()
    }

    /// The tool frame's transform.
    pub fn tool_frame(&self, q: &JointVector) -> Matrix4<f64> {
        self.links
            .iter()
            .fold(Matrix4::identity(), |t, l| t * l.transform(q))
    }

    /// Forward kinematics: the tool pose for joint angles `q` (radians).
    pub fn forward(&self, q: &JointVector) -> Pose {
        let t = self.tool_frame(q);
        let tool_dir = Vector3::new(t[(0, 0)], t[(1, 0)], t[(2, 0)]);
        // The arm plane's outward horizontal direction is the base angle's direction.
        let base = q[Joint::Base.index()];
        let outward = tool_dir.x * base.cos() + tool_dir.y * base.sin();
        Pose {
            x_mm: t[(0, 3)],
            y_mm: t[(1, 3)],
            z_mm: t[(2, 3)],
            pitch_rad: (-tool_dir.z).atan2(outward),
            roll_rad: q[Joint::Roll.index()],
        }
    }
}
