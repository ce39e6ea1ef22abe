//! Keeping the arm off the blocks while it moves between poses. The arm is approximated by
//! points along its links (shoulder to elbow, elbow to wrist, wrist to fingertips, and a held
//! block under the tip); a joint-space move is safe when, at every sampled instant, every point
//! is either well beside every block seen or above its top. When the direct move is not safe,
//! it goes by a waypoint high above its destination, then straight down.

use super::motion::{Motion, joint_move};
use super::scene::{BLOCK_MM, Percept, SeenBlock};
use armlab_kinematics::{JointVector, Kinematics};
use nalgebra::Vector3;

/// Half a block's side, mm.
const BLOCK_HALF_MM: f64 = BLOCK_MM / 2.0;
/// The upper arm, the forearm and the hand as two lines each, this far either side of their
/// middle across their width, with this radius, mm: the simulator's boxes (`sim::body`) are
/// 30 x 40, 26 x 36 and 28 x 40 mm, the wider side along the joint axes (level, across the
/// arm's plane) for the links and along the closing direction for the hand.
const UPPER_ARM_LINES: (f64, f64) = (5.0, 15.0);
const FOREARM_LINES: (f64, f64) = (5.0, 13.0);
const HAND_LINES: (f64, f64) = (6.0, 14.0);
/// The palm the fingers slide on reaches this far either side of the tool axis along the
/// closing direction, mm (the widest opening's half gap plus a finger), and is 10 mm deep.
const PALM_HALF_SPAN_MM: f64 = 43.0;
const PALM_RADIUS_MM: f64 = 6.0;
/// Half the thickness of a finger, mm (its tip is the lowest point, so the margin is small).
const FINGER_RADIUS_MM: f64 = 3.0;
/// Where the lines standing for a finger lie across its width, mm from its middle (the
/// fingers are 22 mm wide plates).
const FINGER_WIDTH_LINES_MM: [f64; 3] = [-8.0, 0.0, 8.0];
/// Margin around the held block's surface points, mm.
const HELD_POINT_RADIUS_MM: f64 = 2.0;
/// Half the gap of the open fingers plus their thickness, mm (60 mm open, 8 mm thick).
const OPEN_FINGER_OFFSET_MM: f64 = 34.0;
/// How far the fingers reach back from the tip along the tool, mm.
const FINGER_BACK_MM: f64 = 35.0;
/// Height above the board the arm keeps, mm.
const BOARD_MARGIN_MM: f64 = 0.5;
/// Vertical margin kept above a block's top, mm.
const HAZARD_MARGIN_MM: f64 = 12.0;
/// The margin a motion keeps beside blocks under way, mm (see [`motion_is_clear`]).
const UNDER_WAY_MARGIN_MM: f64 = 4.0;
/// How near straight above or below either end of a motion the tip needs no margin, mm.
const END_COLUMN_MM: f64 = 6.0;

/// What the fingers hold, for the clearance tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Holding {
    /// Nothing: the fingers are open.
    Nothing,
    /// A block closed in the fingers, its centre this far from the tip in the tool's frame,
    /// mm: zero when it was taken at its centre, lower down the fingers when it was taken
    /// above it.
    Block(Vector3<f64>),
}

impl Holding {
    /// A block held at its centre.
    pub const AT_TIP: Holding = Holding::Block(Vector3::new(0.0, 0.0, 0.0));

    fn is_block(self) -> bool {
        matches!(self, Holding::Block(_))
    }
}

/// How far the fingertips can be from a joint's axis, mm (for spacing the samples of a
/// motion), and the largest step between two samples there, mm.
const REACH_LEVER_MM: f64 = 360.0;
const MAX_SAMPLE_STEP_MM: f64 = 8.0;

/// A point of the arm and how thick the arm is there, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPoint {
    /// Position, mm.
    pub at: Vector3<f64>,
    /// Radius of the arm around it, mm.
    pub radius_mm: f64,
}

/// Half the gap of fingers closed on a block plus their thickness, mm.
const CLOSED_FINGER_OFFSET_MM: f64 = BLOCK_MM / 2.0 + 4.0;
/// Closed on a block, the fingers' lowest points must stay this far above the blocks around
/// it, mm.
const CLOSED_FINGER_MARGIN_MM: f64 = 1.0;

/// The gripper's directions for joint angles `q`.
struct Hand {
    /// Along the tool, towards the tip.
    x: Vector3<f64>,
    /// The direction the fingers close along.
    closing: Vector3<f64>,
    /// Across the fingers' width.
    across: Vector3<f64>,
    /// The palm's centre, where the fingers start, mm.
    palm: Vector3<f64>,
}

impl Hand {
    fn at(kin: &Kinematics, q: &JointVector) -> Hand {
        Hand::of_tool(&kin.chain.tool_frame(q), q)
    }

    /// From the tool frame already worked out for `q`.
    fn of_tool(tool: &nalgebra::Matrix4<f64>, q: &JointVector) -> Hand {
        let x = Vector3::new(tool[(0, 0)], tool[(1, 0)], tool[(2, 0)]);
        let y = Vector3::new(tool[(0, 1)], tool[(1, 1)], tool[(2, 1)]);
        let z = Vector3::new(tool[(0, 2)], tool[(1, 2)], tool[(2, 2)]);
        let tip = Vector3::new(tool[(0, 3)], tool[(1, 3)], tool[(2, 3)]);
        let r = q[armlab_kinematics::Joint::Roll.index()];
        let closing = z * r.cos() - y * r.sin();
        Hand {
            x,
            closing,
            across: x.cross(&closing),
            palm: tip - x * FINGER_BACK_MM,
        }
    }
}

/// Points every 12 mm or less from `a` to `b`.
fn push_line(pts: &mut Vec<ArmPoint>, a: Vector3<f64>, b: Vector3<f64>, radius_mm: f64) {
    let n = ((b - a).norm() / 12.0).ceil().max(1.0) as usize;
    for k in 0..=n {
        pts.push(ArmPoint {
            at: a + (b - a) * (k as f64 / n as f64),
            radius_mm,
        });
    }
}

/// The two fingers as plates, `offset_mm` either side of the tool axis.
fn finger_points(
    pts: &mut Vec<ArmPoint>,
    hand: &Hand,
    tip: Vector3<f64>,
    finger_past_tip_mm: f64,
    offset_mm: f64,
) {
    for side in [-1.0, 1.0] {
        for w in FINGER_WIDTH_LINES_MM {
            let o = hand.closing * (side * offset_mm) + hand.across * w;
            push_line(
                pts,
                hand.palm + o,
                tip + hand.x * finger_past_tip_mm + o,
                FINGER_RADIUS_MM,
            );
        }
    }
}

/// Whether the fingers, once closed on the block at a grasp pose `q`, stay off the blocks
/// around it (those `lifted` accepts, the block itself, only count below its bottom, where
/// the unseen block it stands on may be turned any way): open, they may pass beside a
/// neighbour's corner that they would close onto, pressing it down as the arm lifts.
pub fn closed_fingers_clear(
    kin: &Kinematics,
    q: &JointVector,
    percept: &Percept,
    finger_past_tip_mm: f64,
    lifted: &dyn Fn(&SeenBlock) -> bool,
) -> bool {
    let hand = Hand::at(kin, q);
    let tip = hand.palm + hand.x * FINGER_BACK_MM;
    let mut pts = Vec::new();
    finger_points(
        &mut pts,
        &hand,
        tip,
        finger_past_tip_mm,
        CLOSED_FINGER_OFFSET_MM,
    );
    percept.blocks.iter().all(|b| {
        let top = hazard_top_mm(b, lifted);
        let foot = Footprint::of(b);
        // Under a block picked off a stack stands one the camera cannot see, turned any way:
        // its corners reach anywhere within half its diagonal.
        let unseen_support = lifted(b) && top > 0.5;
        let reach_mm = BLOCK_HALF_MM * std::f64::consts::SQRT_2;
        top <= 0.5
            || pts.iter().all(|p| {
                let beside = if unseen_support {
                    let (dx, dy) = (p.at.x - b.x_mm, p.at.y - b.y_mm);
                    dx * dx + dy * dy > (reach_mm + p.radius_mm).powi(2)
                } else {
                    foot.clears(&p.at, p.radius_mm)
                };
                p.at.z - p.radius_mm > top + CLOSED_FINGER_MARGIN_MM || beside
            })
    })
}

/// Points along the arm for joint angles `q`: the links' centre lines, the two fingers
/// (open, or closed on a block when `holding` one), and the held block.
pub fn arm_points(
    kin: &Kinematics,
    q: &JointVector,
    finger_past_tip_mm: f64,
    holding: Holding,
) -> Vec<ArmPoint> {
    let frames = kin.chain.frames(q);
    let origin = |i: usize| {
        frames.get(i).map_or(Vector3::zeros(), |f| {
            Vector3::new(f[(0, 3)], f[(1, 3)], f[(2, 3)])
        })
    };
    // Frames: 0 shoulder base, 1 shoulder axis, 2 elbow, 3 wrist, 4 tip.
    let (shoulder, elbow, wrist, tip) = (origin(1), origin(2), origin(3), origin(4));
    // The last frame is the tool's: no need to chain the links again.
    let hand = match frames.last() {
        Some(tool) => Hand::of_tool(tool, q),
        None => Hand::at(kin, q),
    };
    let (closing, across, palm) = (hand.closing, hand.across, hand.palm);
    let mut pts = Vec::new();
    let mut line =
        |a: Vector3<f64>, b: Vector3<f64>, radius_mm: f64| push_line(&mut pts, a, b, radius_mm);
    // Level and across the arm's plane: the direction of the shoulder, elbow and wrist axes.
    let base = q[armlab_kinematics::Joint::Base.index()];
    let axis = Vector3::new(-base.sin(), base.cos(), 0.0);
    for (a, b, side, (off, radius)) in [
        (shoulder, elbow, axis, UPPER_ARM_LINES),
        (elbow, wrist, axis, FOREARM_LINES),
        (wrist, palm, closing, HAND_LINES),
    ] {
        for k in [-1.0, 1.0] {
            line(a + side * (k * off), b + side * (k * off), radius);
        }
    }
    for w in FINGER_WIDTH_LINES_MM {
        let c = palm + across * w;
        line(
            c - closing * PALM_HALF_SPAN_MM,
            c + closing * PALM_HALF_SPAN_MM,
            PALM_RADIUS_MM,
        );
    }
    let offset = if holding.is_block() {
        CLOSED_FINGER_OFFSET_MM
    } else {
        OPEN_FINGER_OFFSET_MM
    };
    finger_points(&mut pts, &hand, tip, finger_past_tip_mm, offset);
    if let Holding::Block(in_tool) = holding {
        // Where its centre is: the tool's axes are the frame's first three columns.
        let centre = match frames.last() {
            Some(t) => tip + t.fixed_view::<3, 3>(0, 0) * in_tool,
            None => tip,
        };
        // The held block, centred there, upright (it was picked up upright and is put
        // down at the pitch it was picked at) with two faces on the fingers: the points of
        // its surface on a 3 x 3 x 3 lattice (a neighbour 4 mm away is then no collision, as
        // it would be with a ball around the block).
        let level = Vector3::new(closing.x, closing.y, 0.0);
        let closing = if level.norm() > 1e-6 {
            level.normalize()
        } else {
            closing
        };
        let up = Vector3::z();
        let across = up.cross(&closing);
        for i in [-1.0, 0.0, 1.0] {
            for j in [-1.0, 0.0, 1.0] {
                for k in [-1.0, 0.0, 1.0] {
                    if i == 0.0 && j == 0.0 && k == 0.0 {
                        continue;
                    }
                    let d = (closing * i + up * j + across * k)
                        * (BLOCK_HALF_MM - HELD_POINT_RADIUS_MM);
                    pts.push(ArmPoint {
                        at: centre + d,
                        radius_mm: HELD_POINT_RADIUS_MM,
                    });
                }
            }
        }
    }
    pts
}

/// A block's square footprint, with its turn worked out once for the many points tested
/// against it.
struct Footprint {
    x_mm: f64,
    y_mm: f64,
    sin: f64,
    cos: f64,
}

impl Footprint {
    fn of(b: &SeenBlock) -> Footprint {
        let (sin, cos) = b.yaw_rad.sin_cos();
        Footprint {
            x_mm: b.x_mm,
            y_mm: b.y_mm,
            sin,
            cos,
        }
    }

    /// Whether a point is more than `radius_mm` away from the footprint horizontally
    /// (squared distances: this is the planner's innermost test).
    fn clears(&self, at: &Vector3<f64>, radius_mm: f64) -> bool {
        let (dx, dy) = (at.x - self.x_mm, at.y - self.y_mm);
        let u = (self.cos * dx + self.sin * dy).abs() - BLOCK_HALF_MM;
        let v = (-self.sin * dx + self.cos * dy).abs() - BLOCK_HALF_MM;
        let (u, v) = (u.max(0.0), v.max(0.0));
        u * u + v * v > radius_mm * radius_mm
    }
}

/// How high block `b` stands in the arm's way, mm: its top, or for the block being picked
/// up (`lifted` accepts it) only the column under it, up to its bottom.
fn hazard_top_mm(b: &SeenBlock, lifted: &dyn Fn(&SeenBlock) -> bool) -> f64 {
    if lifted(b) {
        b.top_z_mm - BLOCK_MM
    } else {
        b.top_z_mm
    }
}

/// Whether a point is clear of a block whose top is (taken to be) at `top_z_mm`: above it
/// (tested first, being the cheaper and the usual case) or beside it.
fn clear_of(p: &ArmPoint, foot: &Footprint, top_z_mm: f64, side_margin_mm: f64) -> bool {
    p.at.z - p.radius_mm > top_z_mm + HAZARD_MARGIN_MM
        || foot.clears(&p.at, p.radius_mm + side_margin_mm)
}

/// Whether the arm at `q` is clear of every block seen. A block `lifted` accepts (the one
/// being picked up) only counts as what stands under it: its column up to its bottom.
pub fn pose_is_clear(
    kin: &Kinematics,
    q: &JointVector,
    percept: &Percept,
    finger_past_tip_mm: f64,
    holding: Holding,
    lifted: &dyn Fn(&SeenBlock) -> bool,
) -> bool {
    pose_is_clear_by(kin, q, percept, finger_past_tip_mm, holding, lifted, 0.0)
}

/// [`pose_is_clear`], beside every block by at least `side_margin_mm` more.
fn pose_is_clear_by(
    kin: &Kinematics,
    q: &JointVector,
    percept: &Percept,
    finger_past_tip_mm: f64,
    holding: Holding,
    lifted: &dyn Fn(&SeenBlock) -> bool,
    side_margin_mm: f64,
) -> bool {
    let pts = arm_points(kin, q, finger_past_tip_mm, holding);
    // Nothing of the arm out on the board may dip into it (the base column stands on it).
    let above_board = pts
        .iter()
        .all(|p| p.at.z - p.radius_mm > BOARD_MARGIN_MM || p.at.xy().norm_squared() < 45.0 * 45.0);
    if !above_board {
        return false;
    }
    let reach = Reach::of(&pts);
    percept.blocks.iter().all(|b| {
        let top = hazard_top_mm(b, lifted);
        top <= 0.5 || reach.passes_over_or_wide_of(b, top, side_margin_mm) || {
            let foot = Footprint::of(b);
            pts.iter().all(|p| clear_of(p, &foot, top, side_margin_mm))
        }
    })
}

/// Where the arm's points are, as a box (their lowest underside, and the square around
/// their xy expanded by their largest radius): a block below the lowest underside, or wide
/// of the square by more than its half diagonal, is clear of every point, and the test of
/// each point against it can be skipped (this is the planner's innermost loop, and most
/// blocks on a crowded board are far from the arm).
struct Reach {
    lowest_underside_mm: f64,
    min_xy: (f64, f64),
    max_xy: (f64, f64),
}

/// Kept off the exact bounds so that a shortcut's answer is always the points' own.
const REACH_SLACK_MM: f64 = 1e-6;

impl Reach {
    fn of(pts: &[ArmPoint]) -> Reach {
        let mut r = Reach {
            lowest_underside_mm: f64::INFINITY,
            min_xy: (f64::INFINITY, f64::INFINITY),
            max_xy: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        };
        for p in pts {
            r.lowest_underside_mm = r.lowest_underside_mm.min(p.at.z - p.radius_mm);
            r.min_xy = (
                r.min_xy.0.min(p.at.x - p.radius_mm),
                r.min_xy.1.min(p.at.y - p.radius_mm),
            );
            r.max_xy = (
                r.max_xy.0.max(p.at.x + p.radius_mm),
                r.max_xy.1.max(p.at.y + p.radius_mm),
            );
        }
        r
    }

    /// Whether every point is clear of block `b` standing up to `top_z_mm` by these bounds
    /// alone (false: test the points).
    fn passes_over_or_wide_of(&self, b: &SeenBlock, top_z_mm: f64, side_margin_mm: f64) -> bool {
        if self.lowest_underside_mm > top_z_mm + HAZARD_MARGIN_MM + REACH_SLACK_MM {
            return true;
        }
        let half_diagonal =
            BLOCK_HALF_MM * std::f64::consts::SQRT_2 + side_margin_mm + REACH_SLACK_MM;
        b.x_mm + half_diagonal < self.min_xy.0
            || b.x_mm - half_diagonal > self.max_xy.0
            || b.y_mm + half_diagonal < self.min_xy.1
            || b.y_mm - half_diagonal > self.max_xy.1
    }
}

/// Whether a motion keeps the arm clear (sampled every 2 % of its duration).
pub fn motion_is_clear(
    kin: &Kinematics,
    m: &Motion,
    percept: &Percept,
    finger_past_tip_mm: f64,
    holding: Holding,
    ignore: &dyn Fn(&SeenBlock) -> bool,
) -> bool {
    // Samples no farther apart than a few millimetres at the fingers: a fast swing covers
    // a block's width between two samples 2 % apart.
    let travel_rad = match (m.sample(kin, 0.0), m.sample(kin, m.duration_s())) {
        (Ok(a), Ok(b)) => (0..armlab_kinematics::Joint::Roll.index())
            .map(|i| (b.position_rad[i] - a.position_rad[i]).abs())
            .fold(0.0, f64::max),
        _ => 0.0,
    };
    let n = ((travel_rad * REACH_LEVER_MM / MAX_SAMPLE_STEP_MM).ceil() as usize).max(50);
    // Under way, the arm keeps a margin beside the blocks for what the looks put a few
    // millimetres off (and a held block turned a little in the fingers); straight above or
    // below either end it needs none (the ends themselves were planned beside blocks).
    let tip_xy = |q: &JointVector| {
        let f = kin.forward(q);
        (f.x_mm, f.y_mm)
    };
    let ends = match (m.sample(kin, 0.0), m.sample(kin, m.duration_s())) {
        (Ok(a), Ok(b)) => Some((tip_xy(&a.position_rad), tip_xy(&b.position_rad))),
        _ => None,
    };
    (0..=n).all(|k| {
        m.sample(kin, m.duration_s() * k as f64 / n as f64)
            .is_ok_and(|s| {
                let at = tip_xy(&s.position_rad);
                let over_an_end = ends.is_none_or(|(a, b)| {
                    let near = |e: (f64, f64)| (at.0 - e.0).hypot(at.1 - e.1) < END_COLUMN_MM;
                    near(a) || near(b)
                });
                let margin = if over_an_end {
                    0.0
                } else {
                    UNDER_WAY_MARGIN_MM
                };
                pose_is_clear_by(
                    kin,
                    &s.position_rad,
                    percept,
                    finger_past_tip_mm,
                    holding,
                    ignore,
                    margin,
                )
            })
    })
}

/// A safe way from `from` to `to` in joint space: directly if that is clear, else by each of
/// the `routes` in turn (waypoints to pass on the way; the first whose every leg is clear),
/// else `None`.
#[allow(clippy::too_many_arguments)]
pub fn safe_path(
    kin: &Kinematics,
    from: &JointVector,
    to: &JointVector,
    routes: &[Vec<JointVector>],
    max_speed: &JointVector,
    scale: f64,
    percept: &Percept,
    finger_past_tip_mm: f64,
    holding: Holding,
    ignore: &dyn Fn(&SeenBlock) -> bool,
) -> Option<Vec<Motion>> {
    let clear = |m: &Motion| motion_is_clear(kin, m, percept, finger_past_tip_mm, holding, ignore);
    let direct = joint_move(from, to, max_speed, scale);
    if clear(&direct) {
        return Some(vec![direct]);
    }
    routes.iter().find_map(|route| {
        let stops: Vec<&JointVector> = std::iter::once(from)
            .chain(route.iter())
            .chain(std::iter::once(to))
            .collect();
        let legs: Vec<Motion> = stops
            .windows(2)
            .map(|w| joint_move(w[0], w[1], max_speed, scale))
            .collect();
        legs.iter().all(clear).then_some(legs)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_core::config::ArmConfig;
    use armlab_kinematics::{Elbow, Joint, Target};
    use armlab_vision::BlockColour;

    fn block(color: BlockColour, x: f64, y: f64, level: u8, yaw_deg: f64) -> SeenBlock {
        SeenBlock::exact(color, x, y, level, yaw_deg.to_radians())
    }

    #[test]
    fn the_reach_shortcut_never_passes_a_block_a_point_touches() {
        // Over a sweep of arm poses and a grid of blocks at three levels and two yaws: where
        // the bounds alone say clear, every point is clear by its own test; and the
        // shortcut does skip most blocks away from the arm.
        let kin = ArmConfig::builtin().kinematics();
        let (mut skipped, mut tested) = (0, 0);
        for shoulder in [-0.8, -0.3, 0.2] {
            for elbow in [-1.2, -0.6, 0.0] {
                for base in [-1.0, 0.0, 1.3] {
                    let q = [base, shoulder, elbow, -0.9, 0.3, 0.0];
                    let pts = arm_points(&kin, &q, 15.0, Holding::Nothing);
                    let reach = Reach::of(&pts);
                    for ix in -6..=6 {
                        for iy in -6..=6 {
                            for level in 1..=3 {
                                for (yaw, m) in
                                    [(0.0, 0.0), (30.0, 0.0), (30.0, UNDER_WAY_MARGIN_MM)]
                                {
                                    let (x, y) = (f64::from(ix) * 45.0, f64::from(iy) * 45.0);
                                    let b = block(BlockColour::Red, x, y, level, yaw);
                                    let top = b.top_z_mm;
                                    if reach.passes_over_or_wide_of(&b, top, m) {
                                        skipped += 1;
                                        let foot = Footprint::of(&b);
                                        assert!(
                                            pts.iter().all(|p| clear_of(p, &foot, top, m)),
                                            "{q:?} {b:?} margin {m}"
                                        );
                                    } else {
                                        tested += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(
            skipped > tested && tested > 0,
            "{skipped} skipped, {tested} tested"
        );
    }

    /// Pointing down at (150, 0), the tip `z_mm` high, the fingers closing along the world
    /// y axis (roll chosen so).
    fn grasp_pose(kin: &Kinematics, z_mm: f64) -> JointVector {
        let t = Target {
            x_mm: 150.0,
            y_mm: 0.0,
            z_mm,
        };
        let s = kin
            .inverse(t, std::f64::consts::FRAC_PI_2, Elbow::Up, &[0.0; 6])
            .unwrap();
        let mut q = s.with_rest(&[0.0; 6]);
        for roll in [0.0, std::f64::consts::FRAC_PI_2] {
            q[Joint::Roll.index()] = roll;
            if Hand::at(kin, &q).closing.y.abs() > 0.99 {
                return q;
            }
        }
        panic!("no roll closes along y");
    }

    #[test]
    fn closed_fingers_must_clear_the_corners_of_a_turned_block_below() {
        let kin = ArmConfig::builtin().kinematics();
        let lifted = |b: &SeenBlock| b.color == BlockColour::Red;
        // A red block on a stack of two: the one under it is hidden, turned who knows how.
        let top = block(BlockColour::Red, 150.0, 0.0, 2, 0.0);
        let p = Percept {
            time_s: 0.0,
            blocks: vec![top],
        };
        let centre = BLOCK_MM * 1.5;
        let at_centre = grasp_pose(&kin, centre);
        assert!(
            !closed_fingers_clear(&kin, &at_centre, &p, 15.0, &lifted),
            "the fingertips 4 mm over the hidden block could close on its corners"
        );
        assert!(closed_fingers_clear(
            &kin,
            &grasp_pose(&kin, centre + 8.0),
            &p,
            15.0,
            &lifted
        ));
        // Open, the fingers pass beside its corners.
        assert!(pose_is_clear(
            &kin,
            &at_centre,
            &p,
            15.0,
            Holding::Nothing,
            &lifted
        ));
        // A turned neighbour beside the block on the board: its corner reaches under the
        // closed fingers; square to them, it does not.
        let on_board = grasp_pose(&kin, BLOCK_MM / 2.0);
        let red = block(BlockColour::Red, 150.0, 0.0, 1, 0.0);
        for (yaw_deg, clear) in [(0.0, true), (45.0, false)] {
            let p = Percept {
                time_s: 0.0,
                blocks: vec![red, block(BlockColour::Blue, 150.0, 48.0, 2, yaw_deg)],
            };
            assert_eq!(
                closed_fingers_clear(&kin, &on_board, &p, 15.0, &lifted),
                clear,
                "neighbour turned {yaw_deg} deg"
            );
        }
    }

    #[test]
    fn a_block_held_above_its_centre_hangs_lower_down_the_fingers() {
        let kin = ArmConfig::builtin().kinematics();
        // Pointing down over a block on the board, the tip 35 mm above its top.
        let below = block(BlockColour::Blue, 150.0, 0.0, 1, 0.0);
        let p = Percept {
            time_s: 0.0,
            blocks: vec![below],
        };
        let q = grasp_pose(&kin, BLOCK_MM + 35.0);
        let nobody = |_: &SeenBlock| false;
        // Held at its centre the block's bottom is 19 mm under the tip: clear, with the
        // margin kept above a top.
        assert!(pose_is_clear(&kin, &q, &p, 15.0, Holding::AT_TIP, &nobody));
        // Taken 12 mm above its centre, it hangs 12 mm lower (down the tool's axis, which
        // points down): then it is not.
        let lower = Holding::Block(Vector3::new(12.0, 0.0, 0.0));
        assert!(!pose_is_clear(&kin, &q, &p, 15.0, lower, &nobody));
    }

    /// The tip at (150, `y_mm`), `z_mm` high, as steeply down as the arm reaches there.
    fn down_at(kin: &Kinematics, y_mm: f64, z_mm: f64) -> JointVector {
        let t = Target {
            x_mm: 150.0,
            y_mm,
            z_mm,
        };
        kin.inverse_any_pitch(t, Elbow::Up, &[0.0; 6])
            .unwrap()
            .with_rest(&[0.0; 6])
    }

    #[test]
    fn under_way_a_held_block_keeps_a_margin_beside_blocks_but_not_straight_over_an_end() {
        let kin = ArmConfig::builtin().kinematics();
        let nobody = |_: &SeenBlock| false;
        let speed = [3.0; 6];
        // A block beside the line the held block moves along, its side `gap_mm` from the
        // held block's.
        let beside = |gap_mm: f64| Percept {
            time_s: 0.0,
            blocks: vec![block(
                BlockColour::Green,
                150.0 + BLOCK_MM + gap_mm,
                0.0,
                1,
                0.0,
            )],
        };
        let direct = |from: &JointVector, to: &JointVector, p: &Percept| {
            safe_path(
                &kin,
                from,
                to,
                &[],
                &speed,
                1.0,
                p,
                15.0,
                Holding::AT_TIP,
                &nobody,
            )
        };
        // The base turning alone: the tip runs round the base, and its nearest to the block
        // beside is half way.
        let middle = down_at(&kin, 0.0, 30.0);
        let turned = |rad: f64| {
            let mut q = middle;
            q[armlab_kinematics::Joint::Base.index()] += rad;
            q
        };
        let (a, b) = (turned(-0.35), turned(0.35));
        for gap in [2.0, 6.0] {
            assert!(
                pose_is_clear(&kin, &middle, &beside(gap), 15.0, Holding::AT_TIP, &nobody),
                "at rest {gap} mm beside it is clear"
            );
        }
        assert!(
            direct(&a, &b, &beside(2.0)).is_none(),
            "sliding past 2 mm beside it is not"
        );
        assert!(direct(&a, &b, &beside(6.0)).is_some(), "6 mm beside it is");
        // Straight down onto a spot 2 mm beside it (a wall's next block) needs no margin
        // (from higher up, a joint move bows out 4 mm towards it on the way: into it).
        let above = down_at(&kin, 0.0, 45.0);
        assert!(direct(&above, &middle, &beside(2.0)).is_some());
    }

    #[test]
    fn a_safe_path_takes_the_first_route_whose_every_leg_is_clear() {
        let kin = ArmConfig::builtin().kinematics();
        // A block between a low start and a low destination 110 mm apart.
        let stack = block(BlockColour::Green, 150.0, 0.0, 1, 0.0);
        let p = Percept {
            time_s: 0.0,
            blocks: vec![stack],
        };
        let nobody = |_: &SeenBlock| false;
        let (from, to) = (down_at(&kin, -55.0, 30.0), down_at(&kin, 55.0, 30.0));
        let (up, over) = (down_at(&kin, -55.0, 80.0), down_at(&kin, 55.0, 80.0));
        let speed = [3.0; 6];
        let path = |routes: &[Vec<JointVector>]| {
            safe_path(
                &kin,
                &from,
                &to,
                routes,
                &speed,
                1.0,
                &p,
                15.0,
                Holding::AT_TIP,
                &nobody,
            )
        };
        assert!(
            path(&[]).is_none(),
            "straight across, the held block hits the block"
        );
        // Up, then across and down onto the destination in one leg: that leg comes down
        // over the block; the route that goes above the destination first is clear.
        assert!(path(&[vec![up]]).is_none());
        let legs = path(&[vec![up], vec![up, over]]).expect("up, over, down");
        assert_eq!(legs.len(), 3);
    }
}
