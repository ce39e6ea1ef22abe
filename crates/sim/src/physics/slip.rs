//! Slipping in the jaws. The arm is position-controlled and the held block is tied to its
//! palm, so without this the arm could drive a held block into the board or into a block
//! that cannot give way as deep as it liked: rapier would squeeze the overlap into the
//! bodies and, the moment the fingers let go, throw them apart (a block pressed 4 mm into the
//! one below left it at over 1 m/s and landed on the board). A real gripper cannot push harder than its fingers' friction:
//! past that the block slides in the jaws. So before each step, a held block pressed into
//! something deeper than that friction allows slides in the fingers, along their faces, by
//! the excess.
//!
//! How deep is that: the XL-320's stall torque (0.39 N m) at the steady grip load of a grasp
//! (about 70 %) through the rack's pinion (14.3 mm: 0.25 mm of finger travel per degree)
//! squeezes each finger with about 10 N, and wood on the fingers (friction about 0.55 on each
//! of two faces) then holds about 11 N along them. rapier's contacts (240 Hz on a 36 g block,
//! about 80 N/mm) carry that at about 0.13 mm of overlap, which is where the block gives.

use super::Physics;
use super::convert::{pose_from_rapier, pose_to_rapier, vec_from_rapier};
use nalgebra::{Translation3, Vector3};
use rapier3d::parry::query;

/// Overlap between the held block and what it is pressed into at which the grip's friction
/// gives, mm (see the module docs).
pub(super) const SLIP_OVERLAP_MM: f64 = 0.13;

impl Physics {
    /// Slides the held block in the fingers, along their faces, out of any overlap with the
    /// board or other blocks deeper than [`SLIP_OVERLAP_MM`].
    pub(super) fn slip_held(&mut self) {
        let Some((block, joint)) = self.grasp.held_joint() else {
            return;
        };
        let Some(b) = self.blocks.get(block) else {
            return;
        };
        let Some(palm) = self.palm() else {
            return;
        };
        let (Some(held), Some(palm_rb)) = (
            self.world.colliders.get(b.collider),
            self.world.bodies.get(palm),
        ) else {
            return;
        };
        let palm_pose = pose_from_rapier(palm_rb.position());
        let closing = palm_pose.rotation * Vector3::z();
        // The smallest move (mm, world frame) out of every overlap: each contact asks for its
        // depth beyond the allowance along its normal, less what earlier ones already gave.
        let mut out = Vector3::zeros();
        for pair in self.world.narrow_phase.contact_pairs_with(b.collider) {
            let other = if pair.collider1 == b.collider {
                pair.collider2
            } else {
                pair.collider1
            };
            let Some(o) = self.world.colliders.get(other) else {
                continue;
            };
            let Ok(Some(c)) =
                query::contact(held.position(), held.shape(), o.position(), o.shape(), 0.0)
            else {
                continue;
            };
            let depth_mm = -f64::from(c.dist) * 1000.0;
            // normal1 points out of the held block, towards what it presses into.
            let away = -vec_from_rapier(c.normal1) / 1000.0;
            let need = depth_mm - SLIP_OVERLAP_MM - out.dot(&away);
            if need > 0.0 {
                out += away * need;
            }
        }
        // Along the finger faces only: the geared fingers do not let it through either one.
        let along = out - closing * out.dot(&closing);
        if along.norm() < 1e-6 {
            return;
        }
        let Some(rb) = self.world.bodies.get_mut(b.body) else {
            return;
        };
        let slid = Translation3::from(along) * pose_from_rapier(rb.position());
        rb.set_position(pose_to_rapier(&slid), true);
        // The grip point moves by the slide and nothing else: taking the block's pose of the
        // moment would also keep whatever the contact had just turned it by, a turn more at
        // every step it is pressed.
        if let Some(j) = self.world.impulse_joints.get_mut(joint, true) {
            let mut anchor = pose_from_rapier(&j.data.local_frame1);
            anchor.translation.vector += palm_pose.rotation.inverse() * along;
            j.data.set_local_frame1(pose_to_rapier(&anchor));
        }
    }
}
