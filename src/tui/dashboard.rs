//! The dashboard's state and the arm's keys: jogging joint by joint or in x, y, z and pitch
//! through the IK (the selection and the step are the dashboard's; the teach screen lends the
//! same keys), speed, gripper, torque, home, the E-stop release, and task layouts on the
//! simulator.

use super::ctx::Ctx;
use super::jog::{CARTESIAN_STEPS_MM, CartAxis, JOINT_STEPS_DEG, JogMode, SPEED_SCALES, cycle};
use super::keymap;
use super::keys::{Action, Binding};
use super::msg::{Effect, LogLevel};
use super::outcome::Outcome;
use super::sim_board::SimBoard;
use crate::arm::{ArmCommand, GripAction};
use crate::config::ArmConfig;
use crate::kinematics::{Elbow, Joint, Target};

/// The dashboard's state: what the jog keys move, and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct DashboardScreen {
    /// Jog mode.
    pub mode: JogMode,
    /// Selected joint (joint mode).
    pub joint: Joint,
    /// Selected axis (Cartesian mode).
    pub axis: CartAxis,
    /// Index into the step tables.
    pub step_index: usize,
    /// Servo model of each joint, for the joint table.
    pub servo_names: Vec<String>,
}

impl DashboardScreen {
    /// Joint mode on the base, the middle step.
    pub fn new(arm: &ArmConfig) -> Self {
        DashboardScreen {
            mode: JogMode::Joint,
            joint: Joint::Base,
            axis: CartAxis::X,
            step_index: 1,
            servo_names: arm.joints.iter().map(|j| j.servo.to_string()).collect(),
        }
    }

    /// Current joint step, degrees.
    pub fn joint_step_deg(&self) -> f64 {
        JOINT_STEPS_DEG[self.step_index]
    }

    /// Current Cartesian step, mm.
    pub fn cartesian_step_mm(&self) -> f64 {
        CARTESIAN_STEPS_MM[self.step_index]
    }

    /// The dashboard's key tables, in status-line order.
    pub fn key_tables(on_sim: bool) -> Vec<&'static [Binding]> {
        let mut t = vec![keymap::DASHBOARD];
        if on_sim {
            t.push(keymap::DASHBOARD_SIM);
        }
        t
    }

    /// Carries out an arm key (from the dashboard or the teach screen).
    pub fn update(&mut self, a: Action, ctx: &Ctx<'_>, board: &mut SimBoard) -> Outcome {
        let mut out = Outcome::none();
        // While a task or a replay drives the arm, keys that move it or change the board
        // would fight it: they are refused with what to do instead.
        let moves = matches!(
            a,
            Action::JogMinus
                | Action::JogPlus
                | Action::GripOpen
                | Action::GripClose
                | Action::ToggleTorque
                | Action::Home
                | Action::LoadTask(_)
                | Action::ResetLayout
        );
        if let Some(why) = ctx.driving.busy().filter(|_| moves) {
            out.say(LogLevel::Warn, why);
            return out;
        }
        let command = |c| Outcome::effect(Effect::Command(c));
        match a {
            Action::ClearEstop => return command(ArmCommand::ClearEstop),
            Action::ToggleMode => {
                self.mode = match self.mode {
                    JogMode::Joint => JogMode::Cartesian,
                    JogMode::Cartesian => JogMode::Joint,
                };
            }
            Action::SelectPrev | Action::SelectNext => {
                let d = if a == Action::SelectNext { 1 } else { -1 };
                match self.mode {
                    JogMode::Joint => {
                        self.joint = Joint::ALL[cycle(self.joint.index(), d, Joint::ALL.len())]
                    }
                    JogMode::Cartesian => {
                        let i = CartAxis::ALL
                            .iter()
                            .position(|x| *x == self.axis)
                            .unwrap_or(0);
                        self.axis = CartAxis::ALL[cycle(i, d, CartAxis::ALL.len())];
                    }
                }
            }
            Action::JogMinus => return self.jog(-1.0, ctx),
            Action::JogPlus => return self.jog(1.0, ctx),
            Action::StepSmaller => self.step_index = self.step_index.saturating_sub(1),
            Action::StepLarger => {
                self.step_index = (self.step_index + 1).min(JOINT_STEPS_DEG.len() - 1)
            }
            Action::SpeedDown | Action::SpeedUp => {
                let current = ctx.telemetry().map_or(0.3, |t| t.speed_scale);
                let i = SPEED_SCALES
                    .iter()
                    .position(|s| (s - current).abs() < 1e-9)
                    .unwrap_or(3);
                let j = if a == Action::SpeedUp {
                    (i + 1).min(SPEED_SCALES.len() - 1)
                } else {
                    i.saturating_sub(1)
                };
                return command(ArmCommand::SetSpeedScale(SPEED_SCALES[j]));
            }
            Action::GripOpen => return command(ArmCommand::Grip(GripAction::Open)),
            Action::GripClose => return command(ArmCommand::Grip(GripAction::Close)),
            Action::ToggleTorque => {
                let on = ctx.telemetry().is_some_and(|t| t.torque_on);
                out.log(
                    LogLevel::Info,
                    if on {
                        "torque off: the arm goes limp"
                    } else {
                        "torque on"
                    },
                );
                out.push(Effect::Command(ArmCommand::Torque(!on)));
            }
            Action::Home => return command(ArmCommand::Home),
            Action::LoadTask(task) => {
                board.lay_out(task, ctx.sim().is_some(), &mut out);
            }
            Action::ResetLayout => {
                if ctx.sim().is_none() {
                    out.say(LogLevel::Warn, "reset works on the simulator only");
                    return out;
                }
                out.say(LogLevel::Info, "layout reset to its start");
                board.reset(&mut out);
            }
            _ => {}
        }
        out
    }

    fn jog(&self, sign: f64, ctx: &Ctx<'_>) -> Outcome {
        let mut out = Outcome::none();
        let Some(t) = ctx.telemetry() else {
            out.say(LogLevel::Warn, "no contact with the arm yet");
            return out;
        };
        match self.mode {
            JogMode::Joint => out.push(Effect::Command(ArmCommand::Jog {
                joint: self.joint,
                delta_rad: sign * self.joint_step_deg().to_radians(),
            })),
            JogMode::Cartesian => {
                let kinematics = &ctx.feeds.kinematics;
                let goal = t.goal_rad;
                let pose = kinematics.forward(&goal);
                let mut target = Target {
                    x_mm: pose.x_mm,
                    y_mm: pose.y_mm,
                    z_mm: pose.z_mm,
                };
                let mut pitch = pose.pitch_rad;
                let step = self.cartesian_step_mm() * sign;
                match self.axis {
                    CartAxis::X => target.x_mm += step,
                    CartAxis::Y => target.y_mm += step,
                    CartAxis::Z => target.z_mm += step,
                    CartAxis::Pitch => pitch += sign * self.joint_step_deg().to_radians(),
                }
                let elbow = if goal[Joint::Elbow.index()] <= 0.0 {
                    Elbow::Up
                } else {
                    Elbow::Down
                };
                match kinematics.inverse(target, pitch, elbow, &goal) {
                    Ok(s) => {
                        out.clear_message = true;
                        out.push(Effect::Command(ArmCommand::MoveTo {
                            target_rad: s.with_rest(&goal),
                        }));
                    }
                    Err(e) => out.say(
                        LogLevel::Warn,
                        format!("cannot jog {} {:+}: {e}", self.axis.name(), step),
                    ),
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::TaskId;
    use crate::tui::ctx::Driving;
    use crate::tui::test_feeds::{feeds, holding, keys};

    fn dashboard() -> DashboardScreen {
        DashboardScreen::new(&ArmConfig::builtin())
    }

    #[test]
    fn arrows_select_and_jog_the_joint_by_the_step() {
        let f = feeds(Some(holding()));
        let mut d = dashboard();
        let mut board = SimBoard::default();
        for a in [Action::SelectNext, Action::SelectNext, Action::StepLarger] {
            assert_eq!(d.update(a, &keys(&f), &mut board), Outcome::none());
        }
        assert_eq!((d.joint, d.step_index), (Joint::Elbow, 2));
        let out = d.update(Action::JogMinus, &keys(&f), &mut board);
        assert_eq!(
            out.effects,
            vec![Effect::Command(ArmCommand::Jog {
                joint: Joint::Elbow,
                delta_rad: -(10f64.to_radians())
            })]
        );
        d.update(Action::SelectPrev, &keys(&f), &mut board);
        d.update(Action::SelectPrev, &keys(&f), &mut board);
        d.update(Action::SelectPrev, &keys(&f), &mut board);
        assert_eq!(d.joint, Joint::Grip, "the selection wraps round");
    }

    #[test]
    fn a_cartesian_jog_moves_the_tip_and_clears_the_message() {
        let f = feeds(Some(holding()));
        let mut d = dashboard();
        let mut board = SimBoard::default();
        // At home the arm stands straight up, at full reach: down is the way it can go.
        for a in [Action::ToggleMode, Action::SelectNext, Action::SelectNext] {
            d.update(a, &keys(&f), &mut board);
        }
        assert_eq!((d.mode, d.axis), (JogMode::Cartesian, CartAxis::Z));
        let out = d.update(Action::JogMinus, &keys(&f), &mut board);
        let [Effect::Command(ArmCommand::MoveTo { target_rad })] = out.effects.as_slice() else {
            panic!("{out:?}")
        };
        assert!(out.clear_message);
        let k = &f.kinematics;
        let before = k.forward(&f.telemetry.as_ref().map(|t| t.goal_rad).unwrap_or_default());
        let after = k.forward(target_rad);
        assert!((before.z_mm - after.z_mm - 5.0).abs() < 0.1, "{after:?}");
        assert!((after.x_mm - before.x_mm).abs() < 0.1, "{after:?}");
        let far = d.update(Action::JogPlus, &keys(&f), &mut board);
        assert!(far.effects.is_empty() && far.texts()[0].starts_with("cannot jog z +5"));
    }

    #[test]
    fn moving_keys_are_refused_while_a_task_drives_and_without_telemetry() {
        let f = feeds(Some(holding()));
        let mut d = dashboard();
        let mut board = SimBoard::default();
        let busy = f.ctx(Driving::Task(TaskId::PickPlace));
        let out = d.update(Action::JogPlus, &busy, &mut board);
        assert!(out.effects.is_empty());
        assert!(
            out.texts()[0].contains("Esc on the Tasks screen (F6)"),
            "{out:?}"
        );
        assert!(out.notices[0].message);
        // Selecting still works: it moves nothing.
        d.update(Action::SelectNext, &busy, &mut board);
        assert_eq!(d.joint, Joint::Shoulder);

        let none = feeds(None);
        let out = d.update(Action::JogPlus, &keys(&none), &mut board);
        assert_eq!(out.texts(), vec!["no contact with the arm yet"]);
    }

    #[test]
    fn torque_toggles_from_what_the_arm_reports() {
        let f = feeds(Some(holding()));
        let out = dashboard().update(Action::ToggleTorque, &keys(&f), &mut SimBoard::default());
        assert_eq!(
            out.effects,
            vec![Effect::Command(ArmCommand::Torque(false))]
        );
        assert_eq!(out.texts(), vec!["torque off: the arm goes limp"]);
    }

    #[test]
    fn layouts_need_the_simulator() {
        let f = feeds(Some(holding()));
        let mut board = SimBoard::default();
        let out = dashboard().update(Action::ResetLayout, &keys(&f), &mut board);
        assert!(out.effects.is_empty());
        assert_eq!(out.texts(), vec!["reset works on the simulator only"]);
        let out = dashboard().update(Action::LoadTask(TaskId::LineUp), &keys(&f), &mut board);
        assert!(out.effects.is_empty());
        assert_eq!(board.next_seed, 1);
    }
}
