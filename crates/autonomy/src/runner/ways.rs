//! Ways for the arm between two poses that keep it off the blocks seen: straight, or up
//! first, high above either end or by the look pose, and down last; and, when none is provably
//! clear, the safest way round (up within the arm's plane, the turn upright, down within the
//! destination's).

use crate::clearance::{Holding, safe_path};
use crate::motion::{Motion, joint_move};
use crate::scene::{Percept, SeenBlock};
use armlab_kinematics::{Elbow, Joint, JointVector, Target};

use super::arm_model::ArmModel;
use super::planning::PICK_PITCHES_DEG;

/// Lifts straight up from the start, mm, tried as the first waypoints of a way round blocks.
const LIFTS_BEFORE_TRANSIT_MM: [f64; 2] = [60.0, 120.0];

/// Pitch changes tried for those lifts, nearest first, degrees.
const LIFT_PITCH_CHANGES_DEG: [f64; 7] = [0.0, 10.0, -10.0, 20.0, -20.0, 30.0, -30.0];

impl ArmModel {
    /// The pose with the tip straight above where it is at `from`, at height `z_mm`: at the
    /// same pitch, or the nearest the arm reaches up there.
    pub(super) fn lifted(&self, from: &JointVector, z_mm: f64) -> Option<JointVector> {
        let kin = &self.planner.kin;
        let start = kin.forward(from);
        let t = Target {
            x_mm: start.x_mm,
            y_mm: start.y_mm,
            z_mm,
        };
        LIFT_PITCH_CHANGES_DEG.iter().find_map(|d| {
            let pitch = start.pitch_rad + d.to_radians();
            (0.0..=f64::from(*PICK_PITCHES_DEG.end()).to_radians())
                .contains(&pitch)
                .then(|| kin.inverse(t, pitch, Elbow::Up, from).ok())
                .flatten()
                .map(|s| s.with_rest(from))
        })
    }

    /// The poses straight above `q` by each of [`LIFTS_BEFORE_TRANSIT_MM`] that the arm
    /// reaches, lowest first.
    pub(super) fn straight_lifts(&self, q: &JointVector) -> Vec<JointVector> {
        let z_mm = self.planner.kin.forward(q).z_mm;
        LIFTS_BEFORE_TRANSIT_MM
            .iter()
            .filter_map(|mm| self.lifted(q, z_mm + mm))
            .collect()
    }

    /// A pose high above a point (as high as the arm reaches, up to 320 mm), tool pointing as
    /// steeply down as it can, for going around stacks.
    pub(super) fn high_above(
        &self,
        x_mm: f64,
        y_mm: f64,
        rest: &JointVector,
    ) -> Option<JointVector> {
        let kin = &self.planner.kin;
        let mut z = 320.0;
        while z >= 120.0 {
            let t = Target {
                x_mm,
                y_mm,
                z_mm: z,
            };
            if let Ok(s) = kin.inverse_any_pitch(t, Elbow::Up, rest) {
                return Some(s.with_rest(rest));
            }
            z -= 20.0;
        }
        None
    }

    /// A way from `from` to `to` that keeps the arm off the blocks `seen` (see
    /// [`Self::clear_path`]), or when none is provably clear, by the look pose.
    pub(super) fn path(
        &self,
        seen: Option<&Percept>,
        from: &JointVector,
        to: &JointVector,
        from_xy: (f64, f64),
        holding: Holding,
        ignore: &dyn Fn(&SeenBlock) -> bool,
    ) -> Vec<Motion> {
        let scale = self.speed.transit_scale;
        self.clear_path(seen, from, to, from_xy, holding, ignore)
            .unwrap_or_else(|| {
                // Nothing provably clear: up to the look pose within the arm's plane, the
                // turn there, and down within the destination's plane, is the safest way
                // round (a swing that turns the base while it rises and falls sweeps what
                // it holds across whatever stands between). From low down among blocks it
                // first goes straight up as far as it can (a joint move from there to the
                // look pose sweeps what it holds sideways).
                let (up_here, up_there) = self.upright_above(from, to);
                let stops: Vec<JointVector> = std::iter::once(*from)
                    .chain(self.straight_lifts(from).pop())
                    .chain([up_here, up_there, *to])
                    .collect();
                stops
                    .windows(2)
                    .map(|w| joint_move(&w[0], &w[1], &self.max_speed, scale))
                    .collect()
            })
    }

    /// The look pose (the arm straight up) turned to `from`'s base angle and to `to`'s: the
    /// arm rises to the first within its own plane and comes down from the second within
    /// the destination's, and turning between them sweeps nothing.
    pub(super) fn upright_above(
        &self,
        from: &JointVector,
        to: &JointVector,
    ) -> (JointVector, JointVector) {
        let mut up_here = self.look_rad;
        up_here[Joint::Grip.index()] = from[Joint::Grip.index()];
        up_here[Joint::Roll.index()] = to[Joint::Roll.index()];
        let mut up_there = up_here;
        up_here[Joint::Base.index()] = from[Joint::Base.index()];
        up_there[Joint::Base.index()] = to[Joint::Base.index()];
        (up_here, up_there)
    }

    /// A way from `from` to `to` that keeps the arm off the blocks `seen` (anywhere, when
    /// nothing was seen): direct, or up from the start, high above either end or by the look
    /// pose, and down onto the destination.
    pub(super) fn clear_path(
        &self,
        seen: Option<&Percept>,
        from: &JointVector,
        to: &JointVector,
        from_xy: (f64, f64),
        holding: Holding,
        ignore: &dyn Fn(&SeenBlock) -> bool,
    ) -> Option<Vec<Motion>> {
        let scale = self.speed.transit_scale;
        let Some(percept) = seen else {
            return Some(vec![joint_move(from, to, &self.max_speed, scale)]);
        };
        let kin = &self.planner.kin;
        let dest = kin.forward(to);
        // From low down among blocks, straight up first (a swing from there sweeps the
        // fingers sideways along the board), and down among them, straight down last.
        let lifts = self.straight_lifts(from);
        let drops = self.straight_lifts(to);
        let high_to = self.high_above(dest.x_mm, dest.y_mm, to);
        let high_from = self.high_above(from_xy.0, from_xy.1, from);
        // The look pose as it is, and turned to either end.
        let (up_here, up_there) = self.upright_above(from, to);
        let mut look = up_here;
        look[Joint::Base.index()] = self.look_rad[Joint::Base.index()];
        let mut routes: Vec<Vec<JointVector>> = Vec::new();
        routes.extend(lifts.iter().map(|l| vec![*l]));
        routes.extend(high_to.iter().map(|h| vec![*h]));
        routes.extend(high_from.iter().map(|h| vec![*h]));
        routes.push(vec![look]);
        // Up within the arm's plane, the turn upright, and down within the destination's.
        routes.push(vec![up_here, up_there]);
        routes.extend(drops.iter().map(|d| vec![*d]));
        for (l, d) in lifts.iter().zip(&drops) {
            routes.push(vec![*l, *d]);
        }
        for d in &drops {
            routes.push(vec![look, *d]);
            routes.push(vec![up_here, up_there, *d]);
            routes.extend(high_from.iter().map(|h| vec![*h, *d]));
        }
        if let (Some(a), Some(b)) = (high_from, high_to) {
            routes.push(vec![a, b]);
        }
        // Straight up first, then over the top by either way above, and straight down last.
        for l in &lifts {
            if let (Some(a), Some(b)) = (high_from, high_to) {
                routes.push(vec![*l, a, b]);
                routes.extend(drops.iter().map(|d| vec![*l, a, b, *d]));
            }
            routes.push(vec![*l, up_here, up_there]);
            routes.extend(drops.iter().map(|d| vec![*l, up_here, up_there, *d]));
        }

        let finger = self.planner.finger_past_tip_mm;
        safe_path(
            kin,
            from,
            to,
            &routes,
            &self.max_speed,
            scale,
            percept,
            finger,
            holding,
            ignore,
        )
    }
}
