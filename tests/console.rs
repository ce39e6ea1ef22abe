//! The console without a terminal: keys become the right commands, and the dashboard renders
//! as committed snapshots on ratatui's TestBackend.

#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use armlab::arm::{
    ArmCommand, ArmEvent, ArmTelemetry, Controller, ControllerConfig, EstopHandle, GripAction,
};
use armlab::clock::{Clock, ManualClock};
use armlab::config::ArmConfig;
use armlab::kinematics::{Joint, Target};
use armlab::sim::{SimArm, SimWorld};
use armlab::tui::app::{App, Effect, JogMode, Msg};
use armlab::tui::theme::Theme;
use armlab::tui::view;
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::sync::{Arc, Mutex};

/// Telemetry of the simulated arm after `cmds`, run for `seconds` of simulated time.
fn telemetry_after(cmds: Vec<ArmCommand>, seconds: f64) -> (ArmTelemetry, Vec<ArmEvent>) {
    let cfg = ArmConfig::builtin();
    let clock = ManualClock::new();
    let world = Arc::new(Mutex::new(SimWorld::new(&cfg)));
    let hw = SimArm::new(world, Arc::new(clock.clone()));
    let mut ctl = Controller::new(hw, ControllerConfig::from_arm(&cfg), EstopHandle::new());
    clock.advance(0.01);
    ctl.tick(clock.now_s(), []);
    clock.advance(0.01);
    ctl.tick(clock.now_s(), cmds);
    let mut t = None;
    for _ in 0..(seconds / 0.01) as usize {
        clock.advance(0.01);
        t = Some(ctl.tick(clock.now_s(), []));
    }
    let mut t = t.unwrap();
    t.control_hz = 100.0;
    (t, ctl.take_events())
}

fn app() -> App {
    let names = vec!["dark".into(), "light".into(), "high-contrast".into()];
    App::new(
        Theme::default_theme(),
        names,
        &ArmConfig::builtin(),
        "simulator".into(),
    )
}

fn app_with(t: ArmTelemetry) -> App {
    let mut a = app();
    a.update(Msg::Telemetry(Box::new(t)));
    a
}

fn key(c: KeyCode) -> Msg {
    Msg::Key(KeyEvent::new(c, KeyModifiers::NONE))
}

fn ch(c: char) -> Msg {
    key(KeyCode::Char(c))
}

#[test]
fn arrows_select_and_jog_joints_with_the_chosen_step() {
    let (t, _) = telemetry_after(vec![], 0.1);
    let mut a = app_with(t);
    assert_eq!(
        a.update(key(KeyCode::Right)),
        vec![Effect::Command(ArmCommand::Jog {
            joint: Joint::Base,
            delta_rad: 2f64.to_radians()
        })]
    );
    a.update(key(KeyCode::Down));
    a.update(key(KeyCode::Down));
    a.update(ch('.'));
    assert_eq!(
        a.update(key(KeyCode::Left)),
        vec![Effect::Command(ArmCommand::Jog {
            joint: Joint::Elbow,
            delta_rad: -(10f64.to_radians())
        })]
    );
    a.update(ch(','));
    a.update(ch(','));
    a.update(ch(','));
    assert_eq!(
        a.update(ch('l')),
        vec![Effect::Command(ArmCommand::Jog {
            joint: Joint::Elbow,
            delta_rad: 0.5f64.to_radians()
        })]
    );
    a.update(key(KeyCode::Up));
    a.update(key(KeyCode::Up));
    a.update(key(KeyCode::Up));
    assert_eq!(a.dashboard().joint, Joint::Grip, "selection wraps around");
}

#[test]
fn estop_quit_grip_torque_speed_and_home_keys() {
    let (t, _) = telemetry_after(vec![], 0.1);
    let mut a = app_with(t);
    assert!(matches!(a.update(ch(' '))[..], [Effect::Estop(_)]));
    assert_eq!(
        a.update(ch('c')),
        vec![Effect::Command(ArmCommand::ClearEstop)]
    );
    assert_eq!(
        a.update(ch('g')),
        vec![Effect::Command(ArmCommand::Grip(GripAction::Close))]
    );
    assert_eq!(
        a.update(ch('o')),
        vec![Effect::Command(ArmCommand::Grip(GripAction::Open))]
    );
    assert_eq!(
        a.update(ch('t')),
        vec![Effect::Command(ArmCommand::Torque(false))]
    );
    assert_eq!(a.update(ch('H')), vec![Effect::Command(ArmCommand::Home)]);
    assert_eq!(
        a.update(ch('-')),
        vec![Effect::Command(ArmCommand::SetSpeedScale(0.2))]
    );
    assert_eq!(
        a.update(ch('+')),
        vec![Effect::Command(ArmCommand::SetSpeedScale(0.5))]
    );
    assert!(!a.quitting());
    assert_eq!(a.update(ch('q')), vec![Effect::Quit]);
    assert!(a.quitting());
    let mut b = app();
    assert_eq!(
        b.update(Msg::Key(KeyEvent::new(
            KeyCode::Char('c'),
            KeyModifiers::CONTROL
        ))),
        vec![Effect::Quit]
    );
}

#[test]
fn help_overlay_closes_on_any_key_but_space_still_stops() {
    let (t, _) = telemetry_after(vec![], 0.1);
    let mut a = app_with(t);
    a.update(ch('?'));
    assert!(a.help_shown());
    assert!(matches!(a.update(ch(' '))[..], [Effect::Estop(_)]));
    assert!(a.help_shown());
    assert_eq!(
        a.update(key(KeyCode::Right)),
        vec![],
        "closes help, does not jog"
    );
    assert!(!a.help_shown());
}

#[test]
fn cartesian_jog_moves_the_tip_through_the_ik_and_refuses_the_unreachable() {
    // Start from a pose with the tool pointing down over the board.
    let cfg = ArmConfig::builtin();
    let kin = cfg.kinematics();
    let s = kin
        .inverse(
            Target {
                x_mm: 150.0,
                y_mm: 0.0,
                z_mm: 60.0,
            },
            90f64.to_radians(),
            armlab::kinematics::Elbow::Up,
            &[0.0; 6],
        )
        .unwrap();
    let (t, _) = telemetry_after(
        vec![
            ArmCommand::SetSpeedScale(1.0),
            ArmCommand::MoveTo {
                target_rad: s.with_rest(&cfg.home_rad()),
            },
        ],
        3.0,
    );
    let mut a = app_with(t.clone());
    a.update(ch('m'));
    assert_eq!(a.dashboard().mode, JogMode::Cartesian);
    let before = kin.forward(&t.goal_rad);
    match &a.update(key(KeyCode::Right))[..] {
        [Effect::Command(ArmCommand::MoveTo { target_rad })] => {
            let after = kin.forward(target_rad);
            assert!((after.x_mm - before.x_mm - 5.0).abs() < 1e-6);
            assert!(
                (after.y_mm - before.y_mm).abs() < 1e-6 && (after.z_mm - before.z_mm).abs() < 1e-6
            );
            assert!(
                (after.pitch_rad - before.pitch_rad).abs() < 1e-9,
                "pitch kept"
            );
        }
        other => panic!("expected a MoveTo, got {other:?}"),
    }
    // 20 mm steps outwards along x: at the pointing-down pitch the arm runs out of reach.
    a.update(ch('.'));
    let mut refused = false;
    let mut goal = t.clone();
    for _ in 0..10 {
        match &a.update(key(KeyCode::Right))[..] {
            [Effect::Command(ArmCommand::MoveTo { target_rad })] => {
                goal.goal_rad = *target_rad;
                a.update(Msg::Telemetry(Box::new(goal.clone())));
            }
            [] => {
                refused = true;
                break;
            }
            other => panic!("{other:?}"),
        }
    }
    assert!(refused, "a step past the reach is refused");
    let (_, msg) = a.message().cloned().unwrap();
    assert!(msg.contains("cannot jog x +20"), "{msg}");
    assert!(
        msg.contains("past the arm's reach") || msg.contains("outside the limits"),
        "{msg}"
    );
}

fn render(a: &App, w: u16, h: u16) -> String {
    let mut term = Terminal::new(TestBackend::new(w, h)).unwrap();
    term.draw(|f| view::draw(f, a)).unwrap();
    format!("{}", term.backend())
}

#[test]
fn snapshot_dashboard_after_a_jog() {
    let (t, events) = telemetry_after(
        vec![
            ArmCommand::Jog {
                joint: Joint::Shoulder,
                delta_rad: (-30f64).to_radians(),
            },
            ArmCommand::Jog {
                joint: Joint::Elbow,
                delta_rad: (-45f64).to_radians(),
            },
        ],
        1.0,
    );
    let mut a = app_with(t);
    for e in events {
        a.update(Msg::Arm(e));
    }
    a.update(key(KeyCode::Down));
    insta::assert_snapshot!("dashboard_160x48", render(&a, 160, 48));
    insta::assert_snapshot!("dashboard_80x24", render(&a, 80, 24));
}

#[test]
fn snapshot_estop_banner_and_out_of_limit_value() {
    let (mut t, _) = telemetry_after(vec![], 0.1);
    t.estop = Some("E-stop pressed by the operator (space)".into());
    // A joint reported outside its limits (a hand-moved joint, or a misconfigured offset).
    t.joints[Joint::Wrist.index()].position_rad = 2.0;
    t.joints[Joint::Elbow.index()].alarms = armlab::arm::Alarms(armlab::arm::Alarms::OVERLOAD);
    // The bus panel with counters as a faulty line would show them.
    t.link = Some(armlab::arm::LinkStats {
        cycle_hz: 97.0,
        packets_per_s: 1340.0,
        timeouts: 12,
        integrity_errors: 30,
        malformed: 2,
        retries: 41,
        garbage_bytes: 7,
        reconnects: 1,
    });
    let a = app_with(t);
    let text = render(&a, 160, 48);
    assert!(text.contains("E-STOP ENGAGED"));
    assert!(
        text.contains("checksum   30") && text.contains("cycle      97 Hz"),
        "{text}"
    );
    insta::assert_snapshot!("dashboard_estop", text);
    // The out-of-limit value and the alarm are drawn in the theme's alarm styles.
    let mut term = Terminal::new(TestBackend::new(160, 48)).unwrap();
    term.draw(|f| view::draw(f, &a)).unwrap();
    let buf = term.backend().buffer().clone();
    let find = |needle: &str| {
        (0..buf.area.height)
            .find_map(|y| {
                let row: String = (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol().to_string())
                    .collect();
                row.find(needle)
                    .map(|i| (row[..i].chars().count() as u16, y))
            })
            .unwrap()
    };
    let (x, y) = find("114.6");
    assert_eq!(buf[(x, y)].style().fg, a.theme().bad().fg);
    let (x, y) = find("overload");
    assert_eq!(buf[(x, y)].style().bg, a.theme().alarm().bg);
}

#[test]
fn snapshot_help_overlay_lists_every_key() {
    let (t, _) = telemetry_after(vec![], 0.1);
    let mut a = app_with(t);
    a.update(ch('?'));
    let text = render(&a, 100, 30);
    let tables = [armlab::tui::keymap::DASHBOARD, armlab::tui::keymap::GLOBAL];
    for b in tables.iter().flat_map(|t| t.iter()) {
        assert!(text.contains(b.what), "help lacks {}", b.what);
    }
    insta::assert_snapshot!("help_overlay", text);
}

#[test]
fn the_theme_key_cycles_through_the_themes() {
    let mut a = app();
    a.update(ch('T'));
    assert_eq!(a.theme().name, "light");
    a.update(ch('T'));
    a.update(ch('T'));
    assert_eq!(a.theme().name, "dark");
}
