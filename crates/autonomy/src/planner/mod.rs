//! Grasp and release planning: where the tool goes to pick a block up or put it down, at
//! which pitch (the pitch search of ARM.md, elbow up) and roll (the fingers across the
//! block's faces), with an approach point straight above so the last stretch is a vertical
//! line. Never a pose below the board: every tip target is checked.

mod access;

pub use access::AccessRequest;

use super::scene::BLOCK_MM;
use armlab_kinematics::ik::wrap_angle;
use armlab_kinematics::{Elbow, IkError, Joint, JointVector, Kinematics, Target};
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Where the tool tip is and how the tool is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolPose {
    /// Tip, mm.
    pub tip_mm: Vector3<f64>,
    /// Pitch below the horizontal, radians.
    pub pitch_rad: f64,
    /// Gripper roll, radians.
    pub roll_rad: f64,
}

/// A vertical access to a point: the pose above it and the pose at it (the same roll, and
/// the same pitch unless the tool turns towards level on the way up; see [`Planner::access`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Access {
    /// Where the descent starts.
    pub above: ToolPose,
    /// Where the tool grasps or releases.
    pub at: ToolPose,
    /// Joint angles at `above`.
    pub above_rad: JointVector,
    /// Joint angles at `at`.
    pub at_rad: JointVector,
}

/// Why no access exists.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// No pitch and approach height reach the point.
    #[error("cannot reach {what} at ({x_mm:.0}, {y_mm:.0}, {z_mm:.0}) mm: {reason}")]
    Unreachable {
        /// What was to be reached.
        what: String,
        /// Target x, mm.
        x_mm: f64,
        /// Target y, mm.
        y_mm: f64,
        /// Target z, mm.
        z_mm: f64,
        /// The closest miss of the IK.
        reason: IkError,
    },
    /// Every way down to the point would take the arm through other blocks.
    #[error("every way to {what} runs the arm into other blocks")]
    Blocked {
        /// What was to be reached.
        what: String,
    },
    /// The block would land turned away from the yaw its place needs (with the gripper tilted
    /// the fingers close level, so the yaw follows from where the block is put).
    #[error("{what} would land turned {off_deg:.0} deg from the yaw its place needs")]
    Misaligned {
        /// What was to be placed.
        what: String,
        /// How far off, degrees.
        off_deg: f64,
    },
    /// The target would put the gripper into the board.
    #[error("{what} at z {z_mm:.0} mm would put the fingers into the board")]
    BelowBoard {
        /// What.
        what: String,
        /// Target height, mm.
        z_mm: f64,
    },
}

/// Wraps an angle into (-pi/4, pi/4] (a cube repeats every quarter turn).
pub fn wrap_quarter(a: f64) -> f64 {
    let w = (a + FRAC_PI_4).rem_euclid(FRAC_PI_2) - FRAC_PI_4;
    if w <= -FRAC_PI_4 { w + FRAC_PI_2 } else { w }
}

/// The yaw of the direction the fingers close along, for joint angles `q` (only meaningful
/// when that direction is horizontal, as it is pointing down or at roll 0).
pub fn closing_yaw(kin: &Kinematics, q: &JointVector) -> f64 {
    let t = kin.chain.tool_frame(q);
    let r = q[Joint::Roll.index()];
    // The gripper frame is the tool frame turned by the roll about its x axis; the fingers
    // close along its z axis.
    let y = Vector3::new(t[(0, 1)], t[(1, 1)], t[(2, 1)]);
    let z = Vector3::new(t[(0, 2)], t[(1, 2)], t[(2, 2)]);
    let c = z * r.cos() - y * r.sin();
    c.y.atan2(c.x)
}

/// Lowest tip height the gripper may be sent to at a pitch: the fingers reach
/// `finger_past_tip_mm` beyond the tip along the tool axis.
pub fn min_tip_z_mm(pitch_rad: f64, finger_past_tip_mm: f64) -> f64 {
    finger_past_tip_mm * pitch_rad.sin().max(0.0) + 2.0
}

/// How far inside its limits each arm joint stays along a straight descent or lift, rad.
pub const LINE_LIMIT_MARGIN_RAD: f64 = 0.25 * std::f64::consts::PI / 180.0;

/// A vertical access steeper than this (leaning back past vertical, which only picks near
/// the base do) may turn the tool towards level on the way up, by one of
/// [`TURNS_ON_THE_WAY_UP_DEG`], when it cannot keep its pitch, degrees.
pub(crate) const TURNING_PAST_PITCH_DEG: i32 = 90;
/// How far such an access turns between the block and the top of its line, degrees.
pub(crate) const TURNS_ON_THE_WAY_UP_DEG: [f64; 2] = [25.0, 45.0];

/// What the planner needs to know.
#[derive(Debug, Clone)]
pub struct Planner {
    /// Kinematics with the limits.
    pub kin: Kinematics,
    /// How far the fingers reach past the tip, mm (for the board check).
    pub finger_past_tip_mm: f64,
}

impl Planner {
    /// Solves the tool at `tip` with `pitch`, roll chosen by `roll_of` (given the joints at
    /// roll 0), elbow up.
    pub(crate) fn solve_at(
        &self,
        tip: Vector3<f64>,
        pitch_rad: f64,
        roll_of: &dyn Fn(&JointVector) -> f64,
        hint: &JointVector,
    ) -> Result<(JointVector, f64), IkError> {
        let t = Target {
            x_mm: tip.x,
            y_mm: tip.y,
            z_mm: tip.z,
        };
        let mut rest = *hint;
        rest[Joint::Roll.index()] = 0.0;
        let s = self.kin.inverse(t, pitch_rad, Elbow::Up, &rest)?;
        let mut q = s.with_rest(&rest);
        let roll = roll_of(&q);
        q[Joint::Roll.index()] = roll;
        self.kin
            .limits
            .check_joint(Joint::Roll, roll)
            .map_err(|limit| IkError::OutOfLimit {
                limit,
                elbow: Elbow::Up,
                pitch_deg: pitch_rad.to_degrees(),
            })?;
        Ok((q, roll))
    }

    /// Whether the arm joints at `q` stay [`LINE_LIMIT_MARGIN_RAD`] inside their limits: a
    /// straight line is checked every few millimetres, and between two checks a joint
    /// turning back near its limit could pass it.
    pub(crate) fn keeps_off_limits(&self, q: &JointVector, pitch_rad: f64) -> Result<(), IkError> {
        let l = &self.kin.limits;
        for j in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
            let (i, a) = (j.index(), q[j.index()]);
            let (lo, hi) = (
                l.min_rad[i] + LINE_LIMIT_MARGIN_RAD,
                l.max_rad[i] - LINE_LIMIT_MARGIN_RAD,
            );
            if a < lo || a > hi {
                return Err(IkError::OutOfLimit {
                    limit: armlab_kinematics::limits::OutOfLimit {
                        joint: j,
                        requested_deg: a.to_degrees(),
                        limit_deg: if a < lo { lo } else { hi }.to_degrees(),
                    },
                    elbow: Elbow::Up,
                    pitch_deg: pitch_rad.to_degrees(),
                });
            }
        }
        Ok(())
    }

    /// The roll that turns the fingers across faces of yaw `face_yaw_rad` (mod 90 deg) when
    /// pointing down; 0 at other pitches (the fingers then close horizontally only at roll 0).
    pub fn roll_for_yaw(&self, q_at_roll0: &JointVector, face_yaw_rad: f64) -> f64 {
        self.roll_for_yaw_across(q_at_roll0, face_yaw_rad, false)
    }

    /// [`Self::roll_for_yaw`], or with `other_faces` a quarter turn from it: pointing down,
    /// the fingers then close across the cube's other two faces (tilted, the roll stays 0).
    pub fn roll_for_yaw_across(
        &self,
        q_at_roll0: &JointVector,
        face_yaw_rad: f64,
        other_faces: bool,
    ) -> f64 {
        let pointing_down = (self.kin.forward(q_at_roll0).pitch_rad - FRAC_PI_2).abs() < 1e-6;
        if !pointing_down {
            return 0.0;
        }
        let c0 = closing_yaw(&self.kin, q_at_roll0);
        let mut q1 = *q_at_roll0;
        q1[Joint::Roll.index()] = 0.1;
        let sign = wrap_angle(closing_yaw(&self.kin, &q1) - c0).signum();
        let roll = sign * wrap_quarter(face_yaw_rad - c0);
        if !other_faces {
            roll
        } else if roll > 0.0 {
            roll - FRAC_PI_2
        } else {
            roll + FRAC_PI_2
        }
    }

    /// The shortest approach above a block to be picked up at `pitch_rad`: the open fingers'
    /// lowest points (15 mm past the tip along the tool, 11 mm across it) must pass 8 mm above
    /// the block's top on the way in.
    pub fn pick_approach_min_mm(&self, pitch_rad: f64) -> f64 {
        BLOCK_MM / 2.0
            + 8.0
            + self.finger_past_tip_mm * pitch_rad.sin()
            + 11.0 * pitch_rad.cos().abs()
    }

    /// The centre of a block standing on a support whose top is at `support_z_mm`.
    pub fn centre_on(support_z_mm: f64, gap_mm: f64) -> f64 {
        support_z_mm + BLOCK_MM / 2.0 + gap_mm
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_core::config::ArmConfig;

    fn planner() -> Planner {
        Planner {
            kin: ArmConfig::builtin().kinematics(),
            finger_past_tip_mm: 15.0,
        }
    }

    #[test]
    fn near_blocks_are_taken_from_above_with_the_fingers_across_their_faces() {
        let p = planner();
        let tip = Vector3::new(120.0, 80.0, 19.0);
        let yaw = 20f64.to_radians();
        let a = p
            .access(&AccessRequest {
                what: "block",
                tip,
                pitches_deg: &[90, 0],
                search: true,
                heights_mm: &[110.0, 60.0, 40.0],
                min_height: &|_| 0.0,
                roll_of: &|q| p.roll_for_yaw(q, yaw),
                clear: &|_| true,
                hint: &[0.0; 6],
            })
            .unwrap();
        assert!((a.at.pitch_rad - FRAC_PI_2).abs() < 1e-9);
        assert!(a.above.tip_mm.z > 50.0, "{}", a.above.tip_mm.z);
        // The fingers close along a face normal: yaw or yaw + 90 deg.
        let c = closing_yaw(&p.kin, &a.at_rad);
        assert!(
            wrap_quarter(c - yaw).abs() < 1e-6,
            "closing {} vs yaw {}",
            c.to_degrees(),
            yaw.to_degrees()
        );
        let pose = p.kin.forward(&a.at_rad);
        assert!((pose.x_mm - 120.0).abs() < 1e-6 && (pose.z_mm - 19.0).abs() < 1e-6);
    }

    #[test]
    fn far_blocks_fall_back_to_a_lower_pitch_and_the_board_is_never_entered() {
        let p = planner();
        let a = p
            .access(&AccessRequest {
                what: "block",
                tip: Vector3::new(280.0, 0.0, 19.0),
                pitches_deg: &[90, 0],
                search: true,
                heights_mm: &[110.0, 60.0, 30.0],
                min_height: &|_| 0.0,
                roll_of: &|_| 0.0,
                clear: &|_| true,
                hint: &[0.0; 6],
            })
            .unwrap();
        assert!(a.at.pitch_rad < 80f64.to_radians());
        let e = p.access(&AccessRequest {
            what: "block",
            tip: Vector3::new(100.0, 0.0, 5.0),
            pitches_deg: &[90],
            search: true,
            heights_mm: &[50.0],
            min_height: &|_| 0.0,
            roll_of: &|_| 0.0,
            clear: &|_| true,
            hint: &[0.0; 6],
        });
        // Pointing down the fingertips would be 10 mm under the board; lower pitches may still
        // reach it, but never with the fingers below z = 0.
        if let Ok(a) = e {
            assert!(a.at.tip_mm.z >= min_tip_z_mm(a.at.pitch_rad, 15.0));
        }
        let e = p.access(&AccessRequest {
            what: "block",
            tip: Vector3::new(500.0, 0.0, 19.0),
            pitches_deg: &[90],
            search: true,
            heights_mm: &[50.0],
            min_height: &|_| 0.0,
            roll_of: &|_| 0.0,
            clear: &|_| true,
            hint: &[0.0; 6],
        });
        assert!(matches!(e, Err(PlanError::Unreachable { .. })));
    }
}
