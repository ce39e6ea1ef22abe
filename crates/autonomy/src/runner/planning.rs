//! Planning a move: the grasp and release accesses at matching pitches and heights, clear
//! of the blocks seen, with the task's other blocks as alternatives, a relay spot when the
//! block cannot reach its place as held, and a block moved aside when every way is blocked.

use super::*;

impl TaskRun {
    /// Grasp and release accesses for a move, and whether transit must go high.
    pub(super) fn plan_move(&self, mv: &Move) -> Result<Plan, PlanError> {
        self.plan_move_seeing(mv, self.percept.as_ref())
    }

    /// [`Self::plan_move`] with the board as `seen` (a relay plans its second move on the
    /// board as the first will leave it).
    pub(super) fn plan_move_seeing(
        &self,
        mv: &Move,
        seen: Option<&Percept>,
    ) -> Result<Plan, PlanError> {
        self.plan_move_telling(mv, seen).map_err(|(e, _)| e)
    }

    /// [`Self::plan_move_seeing`], telling with a failure whether the block could be picked up
    /// at some pitch (then only its place failed; otherwise no other place will do).
    pub(super) fn plan_move_telling(
        &self,
        mv: &Move,
        seen: Option<&Percept>,
    ) -> Result<Plan, (PlanError, bool)> {
        // A crowded board can make every way fail; each failed plan costs a full search.
        let left = self.plans_left.get();
        if left == 0 {
            return Err((
                PlanError::Blocked {
                    what: block_name(&mv.pick),
                },
                true,
            ));
        }
        self.plans_left.set(left - 1);
        let ap = &self.cfg.approach;
        let mut picked = false;
        // Approach heights from the preferred one down, 10 mm at a time; each side cuts them
        // at its own minimum.
        let heights: Vec<f64> = {
            let mut h = Vec::new();
            let mut x = ap.pre_grasp_mm;
            while x > 0.0 {
                h.push(x);
                x -= 10.0;
            }
            h
        };
        let place_min = ap.min_pre_mm;
        let b = mv.pick;
        let planner = &self.planner;
        let pick_tip = Vector3::new(b.x_mm, b.y_mm, b.centre_z_mm());
        let p = &mv.place;
        let place_tip = Vector3::new(
            p.x_mm,
            p.y_mm,
            Planner::centre_on(p.support_z_mm, ap.release_gap_mm),
        );
        let block_name = block_name(&b);
        let place_name = place_name(&b);
        // What the block is put down on counts only below its bottom: the stack at the
        // place, and a wall's two supports half a block to either side, which a look a few
        // millimetres off would otherwise put right under the held block's corners.
        let under_place = |s: &SeenBlock| {
            let d = s.distance_xy(p.x_mm, p.y_mm);
            d < BLOCK_MM * 0.6
                || (d < BLOCK_MM && s.top_z_mm <= p.support_z_mm + SUPPORT_TOP_SLACK_MM)
        };
        // A grasp that failed is tried next across the block's other two faces first (when
        // pointing down): the fingers may have come down on a block beside it that the looks
        // did not place right, and the same grasp would fail the same way.
        let other_faces = self.attempts_on_block % 2 == 1;
        // A cube held at one pitch lands upright only at that pitch or a quarter turn from it:
        // for each place pitch (preferred first, then the pitch search), a pick at a matching
        // pitch.
        let order = place_pitch_order(&p.pitches_deg);
        let mut closest: Option<PlanError> = None;
        let mut unclear_way: Option<Plan> = None;
        // Near the base the arm cannot bring the tip down to a block's centre: it takes the
        // block a little above its centre instead (the fingers still reach well down its
        // sides), and the block then hangs that much below the tip.
        for grasp_above_mm in GRASP_ABOVE_CENTRE_MM {
            for &place_pitch in &order {
                let pick_pitches: Vec<i32> = [place_pitch, place_pitch - 90, place_pitch + 90]
                    .into_iter()
                    .filter(|q| PICK_PITCHES_DEG.contains(q))
                    .collect();
                let face_yaw = b.yaw_rad;
                let pick = match planner.access(
                    &block_name,
                    pick_tip + Vector3::new(0.0, 0.0, grasp_above_mm),
                    &pick_pitches,
                    false,
                    &heights,
                    &|pitch| planner.pick_approach_min_mm(pitch),
                    &|q| planner.roll_for_yaw_across(q, face_yaw, other_faces),
                    &|q| {
                        let lifted = |s: &SeenBlock| is_same_block(s, &b);
                        // At the grasp itself, the fingers must also be able to close there.
                        let at_grasp =
                            (planner.kin.forward(q).z_mm - (pick_tip.z + grasp_above_mm)).abs()
                                < 0.5;
                        Self::clear_in(planner, seen, q, Holding::Nothing, &lifted)
                            && (!at_grasp
                                || seen.is_none_or(|p| {
                                    crate::clearance::closed_fingers_clear(
                                        &planner.kin,
                                        q,
                                        p,
                                        planner.finger_past_tip_mm,
                                        &lifted,
                                    )
                                }))
                    },
                    &self.last_goal,
                ) {
                    Ok(a) => {
                        picked = true;
                        a
                    }
                    Err(e) => {
                        // A pitch that reaches the block but whose way is blocked says more
                        // (moving a block aside may open it) than one that does not reach.
                        let blocked = matches!(e, PlanError::Blocked { .. });
                        let was_unreachable = matches!(closest, Some(PlanError::Unreachable { ref what, .. }) if what == &block_name);
                        if closest.is_none() || (blocked && was_unreachable) {
                            closest = Some(e);
                        }
                        continue;
                    }
                };
                // The block turns with the fingers: its yaw relative to the closing direction
                // stays, and so does where its centre is in the gripper.
                let offset = grip_offset_rad(&planner.kin, &b, &pick);
                let in_tool = tool_rotation(&planner.kin, &pick.at_rad).transpose()
                    * Vector3::new(0.0, 0.0, -grasp_above_mm);
                let want_yaw = p.yaw_rad;
                let roll_of = |q: &JointVector| match want_yaw {
                    Some(y) => planner.roll_for_yaw(q, y - offset),
                    None => planner.roll_for_yaw(q, b.yaw_rad),
                };
                let place_at = |tip: Vector3<f64>| {
                    planner.access(
                        &place_name,
                        tip,
                        &[place_pitch],
                        false,
                        &heights,
                        &|_| place_min,
                        &roll_of,
                        &|q| Self::clear_holding_in(planner, seen, q, &b, in_tool, &under_place),
                        &pick.above_rad,
                    )
                };
                // Where the tip goes so that the block's centre lands on the place.
                // The tool's turn there depends only on the pitch and the place's azimuth (the
                // roll is not in the tool frame): any solution at the place tells it.
                let placed = if grasp_above_mm == 0.0 {
                    place_at(place_tip)
                } else {
                    let t = armlab_kinematics::Target {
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
                };
                // Tilted, the fingers close level: the block lands with the yaw the place
                // pose gives it, which must be near enough the one wanted.
                let placed = placed.and_then(|place| {
                    let landed = closing_yaw(&planner.kin, &place.at_rad) + offset;
                    match want_yaw {
                        Some(y)
                            if p.yaw_must_match
                                && wrap_quarter(landed - y).abs() > MAX_LANDING_YAW_ERR_RAD =>
                        {
                            Err(PlanError::Misaligned {
                                what: place_name.clone(),
                                off_deg: wrap_quarter(landed - y).to_degrees(),
                            })
                        }
                        _ => Ok(place),
                    }
                });
                match placed {
                    Ok(place) => {
                        // Carried there by a way provably clear of the blocks seen, or else
                        // (when no pitch gives one) by the look pose.
                        let clear = self
                            .clear_path(
                                seen,
                                &pick.above_rad,
                                &place.above_rad,
                                (b.x_mm, b.y_mm),
                                Holding::Block(in_tool),
                                &|s| is_same_block(s, &b),
                            )
                            .is_some();
                        let plan = Plan {
                            mv: mv.clone(),
                            pick,
                            place,
                            held_in_tool_mm: in_tool,
                            then: None,
                            way_is_clear: clear,
                        };
                        if clear {
                            return Ok(plan);
                        }
                        unclear_way.get_or_insert(plan);
                    }
                    Err(e) => {
                        let pick_failed_before = matches!(closest, Some(PlanError::Unreachable { ref what, .. }) if what == &block_name);
                        if pick_failed_before || closest.is_none() {
                            closest = Some(e);
                        }
                    }
                }
            }
        }
        if let Some(plan) = unclear_way {
            return Ok(plan);
        }
        Err((
            closest.unwrap_or(PlanError::BelowBoard {
                what: place_name,
                z_mm: place_tip.z,
            }),
            picked,
        ))
    }

    /// Whether the arm at `q` stays off the blocks `seen` (those `lowered` accepts count
    /// only below their bottom: the block being picked, the stack being built on).
    pub(super) fn clear_in(
        planner: &Planner,
        seen: Option<&Percept>,
        q: &JointVector,
        holding: Holding,
        lowered: &dyn Fn(&SeenBlock) -> bool,
    ) -> bool {
        seen.is_none_or(|p| {
            crate::clearance::pose_is_clear(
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
    pub(super) fn clear_holding_in(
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
            crate::clearance::pose_is_clear(
                &planner.kin,
                q,
                &rest,
                planner.finger_past_tip_mm,
                Holding::Block(held_in_tool_mm),
                lowered,
            )
        })
    }

    /// A plan for `mv` or, when every way to its block or place is blocked or out of reach,
    /// for one of the task's alternatives (another block that does as well), straight or by
    /// a relay; the error is `mv`'s own.
    pub(super) fn plan_with_alternatives(
        &self,
        mv: &Move,
        percept: &Percept,
    ) -> Result<Plan, PlanError> {
        // A way provably clear with another block beats one round by the look pose with
        // this one (a swing that cannot be checked may sweep the held block through others).
        let first = self.plan_move(mv);
        if matches!(&first, Ok(plan) if plan.way_is_clear) {
            return first;
        }
        let others = self.logic.alternatives();
        let mut tried: Vec<(&Move, PlanError)> = Vec::new();
        let mut unclear: Option<Plan> = None;
        for other in &others {
            match self.plan_move(other) {
                Ok(plan) if plan.way_is_clear => return Ok(plan),
                Ok(plan) => {
                    unclear.get_or_insert(plan);
                }
                Err(e) => tried.push((other, e)),
            }
        }
        let first_error = match first {
            Ok(plan) => return Ok(plan),
            Err(e) => e,
        };
        if let Some(plan) = unclear {
            return Ok(plan);
        }
        tried.insert(0, (mv, first_error.clone()));
        // A relay: for the block first chosen whatever failed (it may be picked up at
        // another pitch than the place needs), for the others only if the place failed. Each
        // costs many plans, so only the first few are tried.
        let place_failed = |m: &Move, e: &PlanError| {
            !matches!(e, PlanError::Blocked { what } | PlanError::Unreachable { what, .. }
                if *what == block_name(&m.pick))
        };
        tried
            .iter()
            .enumerate()
            .filter(|(k, (m, e))| *k == 0 || place_failed(m, e))
            .map(|(_, t)| t)
            .take(MAX_RELAYED_CANDIDATES)
            .find_map(|(m, _)| self.relay(m, percept))
            .ok_or(first_error)
    }

    /// When a block cannot go straight to its place (picked at one pitch, it can only land at
    /// that pitch or a quarter turn from it, and the place may need another), a relay: put
    /// it down first where it can be picked up again the way the place needs.
    pub(super) fn relay(&self, mv: &Move, percept: &Percept) -> Option<Plan> {
        let b = mv.pick;
        let mut r = 100.0;
        let mut candidates = Vec::new();
        while r <= 285.0 {
            let n = ((2.0 * std::f64::consts::PI * r) / 25.0).ceil() as usize;
            for k in 0..n {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                let (x, y) = (r * a.cos(), r * a.sin());
                if (y.atan2(x).abs() - std::f64::consts::PI).abs() < 2f64.to_radians()
                    || self.logic.reserved(x, y)
                    || !percept.is_free(x, y, BLOCK_MM * 1.9, &[(mv.place.x_mm, mv.place.y_mm)])
                {
                    continue;
                }
                candidates.push((b.distance_xy(x, y), x, y));
            }
            r += 15.0;
        }
        // The second move picks the block up at a pitch its place is reached at (or a
        // quarter turn from one): spots where no such pitch reaches down to a block on the
        // board are skipped before any costly plan (near the base a tilted pick is past the
        // elbow's limit, and a high place takes a tilted pick).
        let place_pitches = self.reachable_pitches(
            Vector3::new(
                mv.place.x_mm,
                mv.place.y_mm,
                Planner::centre_on(mv.place.support_z_mm, self.cfg.approach.release_gap_mm),
            ),
            &place_pitch_order(&mv.place.pitches_deg),
        );
        let pick_pitches: Vec<i32> = place_pitches
            .iter()
            .flat_map(|&q| [q, q - 90, q + 90])
            .filter(|q| PICK_PITCHES_DEG.contains(q))
            .collect();
        // The first move puts it down level or pointing straight down if it can (see
        // below), or else at any pitch.
        let relay_pitches = [0, 90];
        let put_down_pitches = place_pitch_order(&relay_pitches);
        let release_gap = self.cfg.approach.release_gap_mm;
        // A block taken above its centre is held that much higher (see
        // `plan_move_telling`): the tip may be that much higher at either end.
        let reaches = |x: f64, y: f64, centre_z_mm: f64, pitches: &[i32]| {
            GRASP_ABOVE_CENTRE_MM.iter().any(|above| {
                let tip = Vector3::new(x, y, centre_z_mm + above);
                self.reaches_at_some(tip, pitches)
            })
        };
        let put_down = Planner::centre_on(0.0, release_gap);
        candidates.retain(|&(_, x, y)| {
            (pick_pitches.is_empty() || reaches(x, y, BLOCK_MM / 2.0, &pick_pitches))
                && reaches(x, y, put_down, &put_down_pitches)
        });
        let candidates = relay_spot_order(percept, &b, candidates);
        let azimuth = |x: f64, y: f64| y.atan2(x);
        let pick_fails = std::cell::Cell::new(false);
        candidates.into_iter().take(80).find_map(|(x, y)| {
            if pick_fails.get() {
                return None;
            }
            // Tilted, the fingers close across the arm's plane: a block that must land at a
            // yaw relative to its place's azimuth is put down at the same yaw relative to
            // the relay's, so that the same tilted pick works there.
            let relay_yaw = mv
                .place
                .yaw_rad
                .map(|w| w - azimuth(mv.place.x_mm, mv.place.y_mm) + azimuth(x, y));
            let first = Move {
                pick: b,
                place: crate::tasks::PlaceTarget {
                    x_mm: x,
                    y_mm: y,
                    support_z_mm: 0.0,
                    yaw_rad: relay_yaw,
                    // Wanted, not needed: the second move checks the yaw it really gets.
                    yaw_must_match: false,
                    pitches_deg: relay_pitches.to_vec(),
                },
                purpose: format!(
                    "{:?} to a relay spot first (it cannot reach its place as held)",
                    b.color
                )
                .to_lowercase(),
            };
            let plan = match self.plan_move_telling(&first, Some(percept)) {
                Ok(plan) => plan,
                Err((_, picked)) => {
                    // The block itself cannot be picked up (the pick is tried at every
                    // pitch, whatever the spot): no other spot will do.
                    pick_fails.set(!picked);
                    return None;
                }
            };
            // The yaw it lands with at the relay: it keeps its yaw relative to the fingers.
            let kin = &self.planner.kin;
            let offset = grip_offset_rad(kin, &b, &plan.pick);
            let relayed = SeenBlock {
                x_mm: x,
                y_mm: y,
                top_z_mm: BLOCK_MM,
                level: 1,
                yaw_rad: closing_yaw(kin, &plan.place.at_rad) + offset,
                ..b
            };
            // The second move is planned on the board as the first leaves it: the block at
            // the relay spot, no longer where it was.
            let mut after = percept.clone();
            take_off(&mut after, &b);
            after.blocks.push(relayed);
            let then = Move {
                pick: relayed,
                ..mv.clone()
            };
            self.plan_move_seeing(&then, Some(&after))
                .ok()
                .map(|then| Plan {
                    then: Some(Box::new(then)),
                    ..plan
                })
        })
    }

    /// Whether the arm brings its tip to `tip_mm` at `pitch_deg` within its joint limits
    /// (elbow up; clearance aside).
    pub(super) fn reaches_at(&self, tip_mm: Vector3<f64>, pitch_deg: i32) -> bool {
        let t = Target {
            x_mm: tip_mm.x,
            y_mm: tip_mm.y,
            z_mm: tip_mm.z,
        };
        let pitch = f64::from(pitch_deg).to_radians();
        self.planner
            .kin
            .inverse(t, pitch, Elbow::Up, &self.last_goal)
            .is_ok()
    }

    /// Whether the arm reaches `tip_mm` at any of `pitches_deg` (see [`Self::reaches_at`]).
    pub(super) fn reaches_at_some(&self, tip_mm: Vector3<f64>, pitches_deg: &[i32]) -> bool {
        pitches_deg.iter().any(|&q| self.reaches_at(tip_mm, q))
    }

    /// The pitches of `pitches_deg` the arm reaches `tip_mm` at (see [`Self::reaches_at`]).
    pub(super) fn reachable_pitches(&self, tip_mm: Vector3<f64>, pitches_deg: &[i32]) -> Vec<i32> {
        pitches_deg
            .iter()
            .copied()
            .filter(|&q| self.reaches_at(tip_mm, q))
            .collect()
    }

    /// When every way to a block or its place runs the arm into other blocks: a move that
    /// puts the tallest block in the way aside (out of the corridors to both), or `e` again.
    pub(super) fn clear_the_way(
        &self,
        mv: &Move,
        percept: &Percept,
        e: PlanError,
    ) -> Result<Plan, PlanError> {
        let PlanError::Blocked { what } = &e else {
            return Err(e);
        };
        if self.clearings >= crate::way::MAX_CLEARINGS_PER_BLOCK {
            return Err(e);
        }
        let (pick, place) = ((mv.pick.x_mm, mv.pick.y_mm), (mv.place.x_mm, mv.place.y_mm));
        // The end named first, then the other: a move whose block could be picked up at
        // one pitch and not put down at it names the pick's failure.
        let targets = if *what == place_name(&mv.pick) {
            [place, pick]
        } else {
            [pick, place]
        };
        let in_a_way = |x: f64, y: f64| {
            crate::way::in_corridor(x, y, pick.0, pick.1)
                || crate::way::in_corridor(x, y, place.0, place.1)
        };
        self.plans_left.set(PLANS_TO_CLEAR_THE_WAY);
        let mut blockers: Vec<SeenBlock> = Vec::new();
        for b in targets
            .iter()
            .flat_map(|t| crate::way::blockers(percept, t.0, t.1))
        {
            if !blockers.iter().any(|o| is_same_block(o, &b)) {
                blockers.push(b);
            }
        }
        for blocker in blockers {
            // Never the block itself, nor one of the goal's own (one the task put there, or
            // will move itself).
            if is_same_block(&blocker, &mv.pick) || self.logic.in_goals_way(&blocker) {
                continue;
            }
            // Out of the way and off the goal, nearest the blocker first; a block that can
            // only be picked up tilted may need a spot farther out, where that pitch reaches.
            let spots = crate::scene::free_spots(
                percept,
                (blocker.x_mm, blocker.y_mm),
                crate::way::ASIDE_BAND_MM,
                BLOCK_MM * 1.9,
                &[pick, place],
                |x, y| self.logic.reserved(x, y) || in_a_way(x, y),
            );
            for spot in spots.into_iter().take(crate::way::ASIDE_SPOTS_TRIED) {
                let aside = Move {
                    pick: blocker,
                    place: crate::tasks::PlaceTarget {
                        x_mm: spot.0,
                        y_mm: spot.1,
                        support_z_mm: 0.0,
                        yaw_rad: None,
                        yaw_must_match: false,
                        pitches_deg: vec![90, 85, 80],
                    },
                    purpose: format!("{:?} aside: it stands in the way to {what}", blocker.color)
                        .to_lowercase(),
                };
                match self.plan_move_telling(&aside, Some(percept)) {
                    Ok(plan) => return Ok(plan),
                    // It cannot be picked up at all: no other spot will do.
                    Err((_, false)) => break,
                    Err(_) => {}
                }
            }
        }
        Err(e)
    }
}

/// The order relay spots `(distance, x, y)` for block `moving` are tried in: those with
/// nothing seen on the line from the base to them first (put down level, the block is
/// picked up again level, and the hand sweeps the board along that line), then the nearest.
fn relay_spot_order(
    percept: &Percept,
    moving: &SeenBlock,
    spots: Vec<(f64, f64, f64)>,
) -> Vec<(f64, f64)> {
    let line_taken = |x: f64, y: f64| {
        percept
            .blocks
            .iter()
            .any(|s| !is_same_block(s, moving) && crate::way::in_corridor(s.x_mm, s.y_mm, x, y))
    };
    let mut keyed: Vec<(bool, f64, f64, f64)> = spots
        .into_iter()
        .map(|(d, x, y)| (line_taken(x, y), d, x, y))
        .collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    keyed.into_iter().map(|(_, _, x, y)| (x, y)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relay_spots_with_an_open_line_from_the_base_come_first_then_the_nearest() {
        let moving = SeenBlock::exact(BlockColour::Red, 100.0, 100.0, 1, 0.0);
        // A block half way out to (200, 0); nothing on the lines to (0, 200) or (0, 250).
        let percept = Percept {
            time_s: 0.0,
            blocks: vec![
                moving,
                SeenBlock::exact(BlockColour::Blue, 100.0, 0.0, 1, 0.0),
            ],
        };
        let spots = vec![
            (141.0, 200.0, 0.0),
            (158.0, 0.0, 250.0),
            (141.0, 0.0, 200.0),
        ];
        let order = relay_spot_order(&percept, &moving, spots);
        assert_eq!(order, vec![(0.0, 200.0), (0.0, 250.0), (200.0, 0.0)]);
        // The block being moved is not in its own way.
        let alone = Percept {
            time_s: 0.0,
            blocks: vec![SeenBlock::exact(BlockColour::Red, 100.0, 0.0, 1, 0.0)],
        };
        let order = relay_spot_order(
            &alone,
            &alone.blocks[0],
            vec![(141.0, 200.0, 0.0), (150.0, 0.0, 200.0)],
        );
        assert_eq!(order[0], (200.0, 0.0));
    }
}
