//! The arm's solid shape: boxes along the DH frames for the base column and the links, a
//! hand, a palm plate and two fingers whose gap follows the grip angle. The physics moves
//! kinematic bodies to these poses and the simulated camera draws them, so both see one arm.
//!
//! The gripper frame G is the DH tool frame turned by the roll angle about its x axis (the
//! tool's pointing direction). Its origin is the tool tip, the centre of the grasp; the
//! fingers close along G's z axis, which at roll 0 is the wrist's joint axis.

use super::config::GripperGeometry;
use armlab_kinematics::{DhChain, Joint, JointVector};
use nalgebra::{Isometry3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Which part of the arm a box is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PartKind {
    /// The column from the board to the shoulder (turns with the base).
    Base,
    /// Shoulder to elbow.
    UpperArm,
    /// Elbow to wrist.
    Forearm,
    /// Wrist to the palm: the wrist, roll and grip servos.
    Hand,
    /// The plate the fingers slide on.
    Palm,
    /// The finger on G's -z side.
    FingerA,
    /// The finger on G's +z side.
    FingerB,
}

impl PartKind {
    /// Every part, base first.
    pub const ALL: [PartKind; 7] = [
        PartKind::Base,
        PartKind::UpperArm,
        PartKind::Forearm,
        PartKind::Hand,
        PartKind::Palm,
        PartKind::FingerA,
        PartKind::FingerB,
    ];

    /// Whether it is part of the gripper (palm or fingers).
    pub fn is_gripper(self) -> bool {
        matches!(self, PartKind::Palm | PartKind::FingerA | PartKind::FingerB)
    }

    /// The pitch and base joints whose torque a force on this part loads: every joint
    /// between the base and the part.
    pub fn loaded_joints(self) -> &'static [Joint] {
        match self {
            PartKind::Base => &[Joint::Base],
            PartKind::UpperArm => &[Joint::Base, Joint::Shoulder],
            PartKind::Forearm => &[Joint::Base, Joint::Shoulder, Joint::Elbow],
            _ => &[Joint::Base, Joint::Shoulder, Joint::Elbow, Joint::Wrist],
        }
    }

    /// Name, for logs.
    pub fn name(self) -> &'static str {
        match self {
            PartKind::Base => "base column",
            PartKind::UpperArm => "upper arm",
            PartKind::Forearm => "forearm",
            PartKind::Hand => "hand",
            PartKind::Palm => "palm",
            PartKind::FingerA | PartKind::FingerB => "finger",
        }
    }
}

/// One box of the arm, world frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPart {
    /// Which part.
    pub kind: PartKind,
    /// Pose of the box centre.
    pub pose: Isometry3<f64>,
    /// Half extents along the box's own axes.
    pub half_mm: Vector3<f64>,
}

impl ArmPart {
    /// The 8 corners, world frame, mm.
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        let h = self.half_mm;
        std::array::from_fn(|i| {
            let s = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            self.pose * nalgebra::Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
        })
        .map(|p| p.coords)
    }
}

/// The joint axes the physics needs for loads: origin and unit axis of base, shoulder,
/// elbow and wrist, world frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAxes {
    /// (origin, axis) per joint in [`Joint::ARM`] order.
    pub axes: [(Vector3<f64>, Vector3<f64>); 4],
}

/// Side of the base column's square, mm (a turned block 75 mm out stays clear of it).
pub const BASE_SIDE_MM: f64 = 52.0;
/// Height of the base column, mm (the shoulder bracket above it belongs to the upper arm).
pub const BASE_HEIGHT_MM: f64 = 105.0;
/// How far a link box reaches past each joint, mm (the servo horns and brackets).
const LINK_OVERHANG_MM: f64 = 12.0;

fn iso_from(m: &Matrix4<f64>) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(m.fixed_view::<3, 3>(0, 0).into_owned());
    Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The gripper frame G (see the module docs) for joint angles `q`.
pub fn gripper_frame(chain: &DhChain, q: &JointVector) -> Isometry3<f64> {
    let tool = iso_from(&chain.tool_frame(q));
    tool * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), q[Joint::Roll.index()])
}

/// The arm's boxes for joint angles `q` (radians), the fingers `gap_mm` apart.
pub fn arm_parts(
    chain: &DhChain,
    q: &JointVector,
    gripper: &GripperGeometry,
    gap_mm: f64,
) -> Vec<ArmPart> {
    let frames = chain.frames(q);
    let mut parts = Vec::with_capacity(PartKind::ALL.len());
    let base_yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[Joint::Base.index()]);
    parts.push(ArmPart {
        kind: PartKind::Base,
        pose: Isometry3::from_parts(Translation3::new(0.0, 0.0, BASE_HEIGHT_MM / 2.0), base_yaw),
        half_mm: Vector3::new(BASE_SIDE_MM / 2.0, BASE_SIDE_MM / 2.0, BASE_HEIGHT_MM / 2.0),
    });
    // Links with a length: each runs back from its frame's origin along its own x axis.
    let link = |i: usize, kind: PartKind, thick: f64, wide: f64| -> Option<ArmPart> {
        let f = frames.get(i)?;
        let len = chain.links.get(i)?.a_mm;
        let pose = iso_from(f) * Translation3::new(-len / 2.0, 0.0, 0.0);
        Some(ArmPart {
            kind,
            pose,
            half_mm: Vector3::new(len / 2.0 + LINK_OVERHANG_MM, thick / 2.0, wide / 2.0),
        })
    };
    // The DH table of ARM.md: links 3 and 4 (indices 2 and 3) are the upper arm and forearm.
    parts.extend(link(2, PartKind::UpperArm, 30.0, 40.0));
    parts.extend(link(3, PartKind::Forearm, 26.0, 36.0));
    let g = gripper_frame(chain, q);
    let l4 = chain.links.last().map_or(155.0, |l| l.a_mm);
    let finger_root = gripper.finger_past_tip_mm - gripper.finger_length_mm;
    let palm_mm = 10.0;
    let hand_len = l4 + finger_root - palm_mm;
    let boxed = |kind, centre: Vector3<f64>, half: Vector3<f64>| ArmPart {
        kind,
        pose: g * Translation3::from(centre),
        half_mm: half,
    };
    parts.push(boxed(
        PartKind::Hand,
        Vector3::new(-l4 + hand_len / 2.0, 0.0, 0.0),
        Vector3::new(hand_len / 2.0, 14.0, 20.0),
    ));
    let max_gap = gripper.gap_at_zero_mm + gripper.gap_mm_per_deg * 60.0;
    parts.push(boxed(
        PartKind::Palm,
        Vector3::new(finger_root - palm_mm / 2.0, 0.0, 0.0),
        Vector3::new(
            palm_mm / 2.0,
            gripper.finger_width_mm / 2.0 + 3.0,
            max_gap / 2.0 + gripper.finger_thickness_mm,
        ),
    ));
    let finger_half = Vector3::new(
        gripper.finger_length_mm / 2.0,
        gripper.finger_width_mm / 2.0,
        gripper.finger_thickness_mm / 2.0,
    );
    let fx = finger_root + gripper.finger_length_mm / 2.0;
    let fz = gap_mm / 2.0 + gripper.finger_thickness_mm / 2.0;
    parts.push(boxed(
        PartKind::FingerA,
        Vector3::new(fx, 0.0, -fz),
        finger_half,
    ));
    parts.push(boxed(
        PartKind::FingerB,
        Vector3::new(fx, 0.0, fz),
        finger_half,
    ));
    parts
}

/// Origins and axes of the base, shoulder, elbow and wrist joints for `q`.
pub fn joint_axes(chain: &DhChain, q: &JointVector) -> JointAxes {
    let frames = chain.frames(q);
    let axis_of = |i: usize| -> (Vector3<f64>, Vector3<f64>) {
        match frames.get(i) {
            Some(f) => (
                Vector3::new(f[(0, 3)], f[(1, 3)], f[(2, 3)]),
                Vector3::new(f[(0, 2)], f[(1, 2)], f[(2, 2)]),
            ),
            None => (Vector3::zeros(), Vector3::z()),
        }
    };
    // Joint i's axis is the z axis of the frame before the link it drives: the base turns
    // about frame 0's z (vertical), the shoulder about frame 1's, and so on.
    JointAxes {
        axes: [axis_of(0), axis_of(1), axis_of(2), axis_of(3)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SimConfig;
    use armlab_core::config::ArmConfig;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn fingers_straddle_the_tip_pointing_down() {
        let arm = ArmConfig::builtin();
        let g = SimConfig::builtin().gripper;
        // Tool straight down at x = 200, z = -35 (see the DH tests).
        let q = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0];
        let parts = arm_parts(&arm.chain(), &q, &g, 50.0);
        let tip = arm.chain().forward(&q);
        let fa = parts.iter().find(|p| p.kind == PartKind::FingerA).unwrap();
        let fb = parts.iter().find(|p| p.kind == PartKind::FingerB).unwrap();
        let mid = (fa.pose.translation.vector + fb.pose.translation.vector) / 2.0;
        // Finger centres lie 10 mm above the tip (they reach 15 mm past it, 50 mm long).
        assert!((mid.x - tip.x_mm).abs() < 1e-9 && (mid.y - tip.y_mm).abs() < 1e-9);
        assert!((mid.z - (tip.z_mm + 10.0)).abs() < 1e-9, "{mid:?}");
        let sep = (fa.pose.translation.vector - fb.pose.translation.vector).norm();
        assert!((sep - (50.0 + g.finger_thickness_mm)).abs() < 1e-9);
        let lowest = fa
            .corners()
            .iter()
            .map(|c| c.z)
            .fold(f64::INFINITY, f64::min);
        assert!((lowest - (tip.z_mm - 15.0)).abs() < 1e-9);
    }

    #[test]
    fn joint_axes_follow_the_dh_frames() {
        let arm = ArmConfig::builtin();
        let q = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
        let ax = joint_axes(&arm.chain(), &q);
        assert!(
            (ax.axes[0].1 - Vector3::z()).norm() < 1e-9,
            "base turns about z"
        );
        let (o, a) = ax.axes[1];
        assert!(
            (o.z - 120.0).abs() < 1e-9 && a.z.abs() < 1e-9,
            "shoulder axis horizontal"
        );
        // Perpendicular to the arm plane, which the base turned by 0.3 rad.
        assert!((a.x * 0.3f64.cos() + a.y * 0.3f64.sin()).abs() < 1e-9);
    }
}
