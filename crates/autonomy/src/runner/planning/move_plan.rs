//! One move's plan: for each place pitch (the place's preferred ones first, then the pitch
//! search) and each height above the block's centre it may be taken at, a pick at a matching
//! pitch, the place at that pitch as the block then hangs in the fingers, and a way between
//! them clear of the blocks seen.

use crate::clearance::{Holding, closed_fingers_clear, pose_is_clear};
use crate::looks::is_same_block;
use crate::planner::{Access, AccessRequest, PlanError, Planner, closing_yaw, wrap_quarter};
use crate::scene::{BLOCK_MM, Percept, SeenBlock};
use crate::tasks::Move;
use armlab_kinematics::{Elbow, JointVector, Target};
use nalgebra::Vector3;

use super::super::geometry::{block_name, grip_offset_rad, place_name, tool_rotation};
use super::super::run::Plan;
use super::{
    MAX_LANDING_YAW_ERR_RAD, MovePlanner, PICK_PITCHES_DEG, PlanBudget, SUPPORT_TOP_SLACK_MM,
    grasp_heights_mm, place_pitch_order,
};

impl MovePlanner<'_> {
    /// Grasp and release accesses for a move, and whether transit must go high.
    pub(in crate::runner) fn plan_move(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
    ) -> Result<Plan, PlanError> {
        self.plan_move_seeing(budget, mv, self.percept)
    }

    /// [`Self::plan_move`] with the board as `seen` (a relay plans its second move on the
    /// board as the first will leave it).
    pub(in crate::runner) fn plan_move_seeing(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
        seen: Option<&Percept>,
    ) -> Result<Plan, PlanError> {
        self.plan_move_telling(budget, mv, seen).map_err(|(e, _)| e)
    }

    /// [`Self::plan_move_seeing`], telling with a failure whether the block could be picked up
    /// at some pitch (then only its place failed; otherwise no other place will do).
    pub(in crate::runner) fn plan_move_telling(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
        seen: Option<&Percept>,
    ) -> Result<Plan, (PlanError, bool)> {
        // A crowded board can make every way fail; each failed plan costs a full search.
        if !budget.spend() {
            return Err((
                PlanError::Blocked {
                    what: block_name(&mv.pick),
                },
                true,
            ));
        }
        let search = Search::new(self, mv, seen);
        let mut found = Found::default();
        // A cube held at one pitch lands upright only at that pitch or a quarter turn from it:
        // for each place pitch (preferred first, then the pitch search), a pick at a matching
        // pitch. Near the base the arm cannot bring the tip down to a block's centre: it takes
        // the block a little above its centre instead (the fingers still reach well down its
        // sides), and the block then hangs that much below the tip.
        let order = place_pitch_order(&mv.place.pitches_deg);
        for grasp_above_mm in grasp_heights_mm(self.pushed_on_block) {
            for &place_pitch in &order {
                let Some(pick) = search.pick(grasp_above_mm, place_pitch, &mut found) else {
                    continue;
                };
                if let Some(plan) = search.with_place(pick, grasp_above_mm, place_pitch, &mut found)
                {
                    return Ok(plan);
                }
            }
        }
        if let Some(plan) = found.unclear_way {
            return Ok(plan);
        }
        Err((
            found.closest.unwrap_or(PlanError::BelowBoard {
                what: search.place_name,
                z_mm: search.place_tip.z,
            }),
            found.picked,
        ))
    }

    /// Whether the arm at `q` stays off the blocks `seen` (those `lowered` accepts count
    /// only below their bottom: the block being picked, the stack being built on).
    pub(in crate::runner) fn clear_in(
        planner: &Planner,
        seen: Option<&Percept>,
        q: &JointVector,
        holding: Holding,
        lowered: &dyn Fn(&SeenBlock) -> bool,
    ) -> bool {
        seen.is_none_or(|p| {
            pose_is_clear(
                &planner.kin,
                q,
                p,
                planner.finger_past_tip_mm,
                holding,
                lowered,
            )
        })
    }

    /// Like [`Self::clear_in`] while holding `held` (its centre `held_in_tool_mm` from the
    /// tip in the tool's frame): the block in the hand is no longer where it was seen.
    pub(in crate::runner) fn clear_holding_in(
        planner: &Planner,
        seen: Option<&Percept>,
        q: &JointVector,
        held: &SeenBlock,
        held_in_tool_mm: Vector3<f64>,
        lowered: &dyn Fn(&SeenBlock) -> bool,
    ) -> bool {
        seen.is_none_or(|p| {
            let rest = Percept {
                time_s: p.time_s,
                blocks: p
                    .blocks
                    .iter()
                    .filter(|s| !is_same_block(s, held))
                    .copied()
                    .collect(),
            };
            pose_is_clear(
                &planner.kin,
                q,
                &rest,
                planner.finger_past_tip_mm,
                Holding::Block(held_in_tool_mm),
                lowered,
            )
        })
    }
}

/// What the search of one move's plan found so far.
#[derive(Default)]
struct Found {
    /// The block could be picked up at some pitch.
    picked: bool,
    /// The failure that says the most about why (see [`Search::pick`] and
    /// [`Search::with_place`]).
    closest: Option<PlanError>,
    /// The first plan found whose way is not provably clear (carried round by the look
    /// pose), kept in case no pitch gives a clear one.
    unclear_way: Option<Plan>,
}

/// What stays the same while one move's plan is searched for.
struct Search<'a> {
    planner: &'a MovePlanner<'a>,
    mv: &'a Move,
    seen: Option<&'a Percept>,
    /// Approach heights from the preferred one down, 10 mm at a time; each side cuts them at
    /// its own minimum.
    heights: Vec<f64>,
    pick_tip: Vector3<f64>,
    place_tip: Vector3<f64>,
    block_name: String,
    place_name: String,
    /// A grasp that failed is tried next across the block's other two faces first (when
    /// pointing down): the fingers may have come down on a block beside it that the looks
    /// did not place right, and the same grasp would fail the same way.
    other_faces: bool,
}

impl<'a> Search<'a> {
    fn new(planner: &'a MovePlanner<'a>, mv: &'a Move, seen: Option<&'a Percept>) -> Self {
        let ap = &planner.cfg.approach;
        let mut heights = Vec::new();
        let mut x = ap.pre_grasp_mm;
        while x > 0.0 {
            heights.push(x);
            x -= 10.0;
        }
        let b = mv.pick;
        let p = &mv.place;
        Search {
            planner,
            mv,
            seen,
            heights,
            pick_tip: Vector3::new(b.x_mm, b.y_mm, b.centre_z_mm()),
            place_tip: Vector3::new(
                p.x_mm,
                p.y_mm,
                Planner::centre_on(p.support_z_mm, ap.release_gap_mm),
            ),
            block_name: block_name(&b),
            place_name: place_name(&b),
            other_faces: planner.attempts_on_block % 2 == 1,
        }
    }

    /// The grasp taken `grasp_above_mm` above the block's centre at a pitch that matches
    /// `place_pitch` (the same, or a quarter turn from it), clear of the blocks seen.
    fn pick(&self, grasp_above_mm: f64, place_pitch: i32, found: &mut Found) -> Option<Access> {
        let planner = &self.planner.arm.planner;
        let b = self.mv.pick;
        let seen = self.seen;
        let pick_tip = self.pick_tip;
        let pick_pitches: Vec<i32> = [place_pitch, place_pitch - 90, place_pitch + 90]
            .into_iter()
            .filter(|q| PICK_PITCHES_DEG.contains(q))
            .collect();
        let face_yaw = b.yaw_rad;
        let other_faces = self.other_faces;
        let access = planner.access(&AccessRequest {
            what: &self.block_name,
            tip: pick_tip + Vector3::new(0.0, 0.0, grasp_above_mm),
            pitches_deg: &pick_pitches,
            search: false,
            heights_mm: &self.heights,
            min_height: &|pitch| planner.pick_approach_min_mm(pitch),
            roll_of: &|q| planner.roll_for_yaw_across(q, face_yaw, other_faces),
            clear: &|q| {
                let lifted = |s: &SeenBlock| is_same_block(s, &b);
                // At the grasp itself, the fingers must also be able to close there.
                let at_grasp =
                    (planner.kin.forward(q).z_mm - (pick_tip.z + grasp_above_mm)).abs() < 0.5;
                MovePlanner::clear_in(planner, seen, q, Holding::Nothing, &lifted)
                    && (!at_grasp
                        || seen.is_none_or(|p| {
                            closed_fingers_clear(
                                &planner.kin,
                                q,
                                p,
                                planner.finger_past_tip_mm,
                                &lifted,
                            )
                        }))
            },
            hint: &self.planner.from_rad,
        });
        match access {
            Ok(a) => {
                found.picked = true;
                Some(a)
            }
            Err(e) => {
                // A pitch that reaches the block but whose way is blocked says more (moving a
                // block aside may open it) than one that does not reach.
                let blocked = matches!(e, PlanError::Blocked { .. });
                if found.closest.is_none() || (blocked && self.pick_was_unreachable(found)) {
                    found.closest = Some(e);
                }
                None
            }
        }
    }

    /// Whether the failure kept so far is the block's own, out of reach.
    fn pick_was_unreachable(&self, found: &Found) -> bool {
        matches!(&found.closest, Some(PlanError::Unreachable { what, .. }) if what == &self.block_name)
    }

    /// The plan with the block taken by `pick` put down at `place_pitch`: returned when its
    /// way is provably clear; otherwise kept in `found` (the way round, or why it failed).
    fn with_place(
        &self,
        pick: Access,
        grasp_above_mm: f64,
        place_pitch: i32,
        found: &mut Found,
    ) -> Option<Plan> {
        let kin = &self.planner.arm.planner.kin;
        let b = self.mv.pick;
        // The block turns with the fingers: its yaw relative to the closing direction stays,
        // and so does where its centre is in the gripper.
        let offset = grip_offset_rad(kin, &b, &pick);
        let in_tool =
            tool_rotation(kin, &pick.at_rad).transpose() * Vector3::new(0.0, 0.0, -grasp_above_mm);
        let placed = self
            .place(&pick, in_tool, offset, grasp_above_mm, place_pitch)
            .and_then(|place| self.landing_yaw_ok(place, offset));
        match placed {
            Ok(place) => {
                // Carried there by a way provably clear of the blocks seen, or else (when no
                // pitch gives one) by the look pose.
                let clear = self
                    .planner
                    .arm
                    .clear_path(
                        self.seen,
                        &pick.above_rad,
                        &place.above_rad,
                        (b.x_mm, b.y_mm),
                        Holding::Block(in_tool),
                        &|s| is_same_block(s, &b),
                    )
                    .is_some();
                let plan = Plan {
                    mv: self.mv.clone(),
                    pick,
                    place,
                    held_in_tool_mm: in_tool,
                    then: None,
                    way_is_clear: clear,
                };
                if clear {
                    return Some(plan);
                }
                found.unclear_way.get_or_insert(plan);
            }
            Err(e) => {
                if self.pick_was_unreachable(found) || found.closest.is_none() {
                    found.closest = Some(e);
                }
            }
        }
        None
    }

    /// The release access at `place_pitch` for a block held `in_tool` (its yaw `offset` from
    /// the fingers' closing direction), with the tip where the block's centre lands on the
    /// place.
    fn place(
        &self,
        pick: &Access,
        in_tool: Vector3<f64>,
        offset: f64,
        grasp_above_mm: f64,
        place_pitch: i32,
    ) -> Result<Access, PlanError> {
        let planner = &self.planner.arm.planner;
        let b = self.mv.pick;
        let p = &self.mv.place;
        let seen = self.seen;
        let place_min = self.planner.cfg.approach.min_pre_mm;
        let want_yaw = p.yaw_rad;
        let roll_of = |q: &JointVector| match want_yaw {
            Some(y) => planner.roll_for_yaw(q, y - offset),
            None => planner.roll_for_yaw(q, b.yaw_rad),
        };
        // What the block is put down on counts only below its bottom: the stack at the place,
        // and a wall's two supports half a block to either side, which a look a few
        // millimetres off would otherwise put right under the held block's corners.
        let under_place = |s: &SeenBlock| {
            let d = s.distance_xy(p.x_mm, p.y_mm);
            d < BLOCK_MM * 0.6
                || (d < BLOCK_MM && s.top_z_mm <= p.support_z_mm + SUPPORT_TOP_SLACK_MM)
        };
        let place_at = |tip: Vector3<f64>| {
            planner.access(&AccessRequest {
                what: &self.place_name,
                tip,
                pitches_deg: &[place_pitch],
                search: false,
                heights_mm: &self.heights,
                min_height: &|_| place_min,
                roll_of: &roll_of,
                clear: &|q| {
                    MovePlanner::clear_holding_in(planner, seen, q, &b, in_tool, &under_place)
                },
                hint: &pick.above_rad,
            })
        };
        let place_tip = self.place_tip;
        // Where the tip goes so that the block's centre lands on the place. The tool's turn
        // there depends only on the pitch and the place's azimuth (the roll is not in the
        // tool frame): any solution at the place tells it.
        if grasp_above_mm == 0.0 {
            return place_at(place_tip);
        }
        let t = Target {
            x_mm: place_tip.x,
            y_mm: place_tip.y,
            z_mm: place_tip.z,
        };
        let pitch = f64::from(place_pitch).to_radians();
        match planner.kin.inverse(t, pitch, Elbow::Up, &pick.at_rad) {
            Ok(s) => {
                let q = s.with_rest(&pick.at_rad);
                place_at(place_tip - tool_rotation(&planner.kin, &q) * in_tool)
            }
            // Out of reach there: the first try at the place says why.
            Err(_) => place_at(place_tip).and_then(|first| {
                let hang = tool_rotation(&planner.kin, &first.at_rad) * in_tool;
                place_at(place_tip - hang)
            }),
        }
    }

    /// Tilted, the fingers close level: the block lands with the yaw the place pose gives
    /// it, which must be near enough the one wanted.
    fn landing_yaw_ok(&self, place: Access, offset: f64) -> Result<Access, PlanError> {
        let kin = &self.planner.arm.planner.kin;
        let p = &self.mv.place;
        let landed = closing_yaw(kin, &place.at_rad) + offset;
        match p.yaw_rad {
            Some(y)
                if p.yaw_must_match && wrap_quarter(landed - y).abs() > MAX_LANDING_YAW_ERR_RAD =>
            {
                Err(PlanError::Misaligned {
                    what: self.place_name.clone(),
                    off_deg: wrap_quarter(landed - y).to_degrees(),
                })
            }
            _ => Ok(place),
        }
    }
}
