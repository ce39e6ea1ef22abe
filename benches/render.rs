//! Render time of every screen at 160x48 on ratatui's TestBackend (goal < 1 ms; the camera
//! screens with their pictures in half blocks, the busiest encoding to draw cell by cell;
//! Teach with the path the next replay would take, planned each frame, and after a replay of
//! 20 s, its 2000 samples plotted; Tasks at the end of a run with 40 transitions and the
//! referee's report).

use armlab::arm::{ArmCommand, Controller, ControllerConfig, EstopHandle};
use armlab::autonomy::pilot::PilotEvent;
use armlab::autonomy::teach::sample_of;
use armlab::autonomy::{RunCounts, RunStatus, State, Transition};
use armlab::clock::{Clock, ManualClock};
use armlab::config::ArmConfig;
use armlab::kinematics::Joint;
use armlab::sim::{LayoutRules, SimArm, SimConfig, SimKinect, SimWorld, TaskId, generate};
use armlab::sim::{RefereeRules, RunFacts, referee};
use armlab::tui::app::{App, Msg};
use armlab::tui::camera::CameraFeed;
use armlab::tui::graphics::{Graphics, GraphicsMode};
use armlab::tui::preview::{Job, Renderer};
use armlab::tui::screen::Screen;
use armlab::tui::theme::Theme;
use armlab::tui::view;
use armlab::tui::vision_setup::VisionSetup;
use criterion::{Criterion, criterion_group, criterion_main};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::path::Path;
use std::sync::{Arc, Mutex};

fn busy_app() -> App {
    let cfg = ArmConfig::builtin();
    let clock = ManualClock::new();
    let world = Arc::new(Mutex::new(SimWorld::new(&cfg)));
    let mut ctl = Controller::new(
        SimArm::new(world, Arc::new(clock.clone())),
        ControllerConfig::from_arm(&cfg),
        EstopHandle::new(),
    );
    let mut app = App::new(
        Theme::default_theme(),
        vec!["dark".into()],
        &cfg,
        "simulator".into(),
    );
    clock.advance(0.01);
    ctl.tick(clock.now_s(), []);
    let mut t = ctl.tick(
        clock.now_s(),
        [ArmCommand::Jog {
            joint: Joint::Shoulder,
            delta_rad: -0.5,
        }],
    );
    for _ in 0..20 {
        clock.advance(0.01);
        t = ctl.tick(clock.now_s(), []);
    }
    for e in ctl.take_events() {
        app.update(Msg::Arm(e));
    }
    for i in 0..60 {
        app.log(
            armlab::tui::app::LogLevel::Info,
            format!("log line {i}: something happened"),
        );
    }
    app.update(Msg::Telemetry(Box::new(t)));
    app
}

/// The busy app on a camera screen with its pictures made from a simulated frame.
fn camera_app(screen: Screen) -> App {
    let cfg = ArmConfig::builtin();
    let mut w = SimWorld::new(&cfg);
    w.load_layout(
        &generate(TaskId::LineUp, 4, &LayoutRules::default()).unwrap_or_else(|e| panic!("{e}")),
    );
    w.settle(1.0);
    let frame = Arc::new(SimKinect::new(&SimConfig::builtin(), 1).capture(&w));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration");
    let mut app = busy_app()
        .with_vision(VisionSetup::load(&dir))
        .with_graphics(Graphics::fixed(GraphicsMode::Halfblocks));
    app.update(Msg::Resize(160, 48));
    app.update(Msg::Camera(Box::new(CameraFeed {
        source: "simulated Kinect".into(),
        frame: Some(frame.clone()),
        seq: 1,
        fps: 15.0,
        error: None,
    })));
    app.update(Msg::Key(KeyEvent::new(
        KeyCode::F(screen.function_key()),
        KeyModifiers::NONE,
    )));
    if let Some(spec) = app.preview_spec() {
        let set = Renderer::new(app.feeds().graphics.clone()).render(&Job {
            frame,
            frame_seq: 1,
            spec: Arc::new(spec),
        });
        app.update(Msg::Preview(Arc::new(set)));
    }
    app
}

fn key(app: &mut App, c: KeyCode) {
    app.update(Msg::Key(KeyEvent::new(c, KeyModifiers::NONE)));
}

/// Teach with three waypoints recorded (the telemetry changed between them by hand) and,
/// with `replayed`, a replay of 20 s reported sample by sample.
fn teach_app(replayed: bool) -> App {
    let mut app = busy_app();
    app.update(Msg::Resize(160, 48));
    key(&mut app, KeyCode::F(2));
    let Some(t0) = app.feeds().telemetry.clone() else {
        panic!("no telemetry")
    };
    for k in 0..3 {
        let mut t = t0.clone();
        t.joints[0].position_rad = 0.3 * f64::from(k);
        t.joints[1].position_rad = -0.2 * f64::from(k);
        app.update(Msg::Telemetry(Box::new(t)));
        key(&mut app, KeyCode::Enter);
    }
    if replayed {
        key(&mut app, KeyCode::Char('p'));
        app.update(Msg::Pilot(PilotEvent::ReplayPass {
            name: "untitled".into(),
            pass: 1,
            loops: Some(1),
            pass_s: 20.0,
        }));
        let kin = app.feeds().kinematics.clone();
        for i in 0..2000 {
            let s = f64::from(i) / 2000.0;
            let mut q = t0.present_rad();
            q[0] = 0.6 * s;
            q[1] = -0.4 * s;
            let mut r = q;
            r[0] -= 0.01;
            app.update(Msg::Pilot(PilotEvent::ReplaySample(sample_of(
                &kin,
                f64::from(i) * 0.01,
                &q,
                &r,
            ))));
        }
    }
    app
}

/// Tasks after an aborted run of task 3 with 40 transitions and the referee's report.
fn tasks_app() -> App {
    let mut app = busy_app();
    app.update(Msg::Resize(160, 48));
    key(&mut app, KeyCode::F(6));
    key(&mut app, KeyCode::Char('3'));
    app.update(Msg::Pilot(PilotEvent::Started(TaskId::LineUp)));
    let cycle = [
        State::Plan,
        State::MoveToPreGrasp,
        State::DescendToGrasp,
        State::Grasp,
        State::CheckGrasp,
        State::Lift,
        State::Transit,
        State::DescendToRelease,
    ];
    let mut from = State::Detect;
    for i in 0..40 {
        let to = cycle[i % cycle.len()];
        app.update(Msg::Pilot(PilotEvent::Transition(Transition {
            time_s: 0.5 * i as f64,
            from,
            to,
            reason: format!("step {i} of the line, block {}", i / 8),
        })));
        from = to;
    }
    let counts = RunCounts {
        grasp_attempts: 5,
        grasp_retries: 1,
        placed: 4,
        place_retries: 0,
        looks: 6,
    };
    app.update(Msg::Pilot(PilotEvent::Status(RunStatus {
        state: from,
        progress: (4, 5),
        elapsed_s: 20.0,
        doing: Some("blue to slot 5".into()),
        counts,
        reason: None,
    })));
    let reason = Some("aborted by the operator (Esc)".to_string());
    app.update(Msg::Pilot(PilotEvent::Finished {
        task: TaskId::LineUp,
        counts,
        reason: reason.clone(),
        elapsed_s: 20.0,
    }));
    let cfg = ArmConfig::builtin();
    let mut w = SimWorld::new(&cfg);
    w.load_layout(
        &generate(TaskId::LineUp, 4, &LayoutRules::default()).unwrap_or_else(|e| panic!("{e}")),
    );
    w.settle(1.0);
    let facts = RunFacts {
        sim_s: 20.0,
        wall_s: 20.0,
        grasp_attempts: 5,
        grasp_retries: 1,
        clamped_commands: 0,
        abort_reason: reason,
    };
    let report = referee::report_world(&RefereeRules::builtin(), &w, &facts, &[]);
    app.update(Msg::Report(Box::new(report)));
    app
}

fn render(c: &mut Criterion) {
    let mut term = Terminal::new(TestBackend::new(160, 48)).unwrap_or_else(|e| panic!("{e}"));
    let app = busy_app();
    c.bench_function("render/dashboard_160x48", |b| {
        b.iter(|| {
            term.draw(|f| view::draw(f, &app))
                .unwrap_or_else(|e| panic!("{e}"));
        })
    });
    for (screen, name) in [
        (Screen::Calibrate, "calibrate"),
        (Screen::Vision, "vision"),
        (Screen::Hsv, "hsv"),
        (Screen::Log, "log"),
    ] {
        let app = camera_app(screen);
        c.bench_function(&format!("render/{name}_160x48_halfblocks"), |b| {
            b.iter(|| {
                term.draw(|f| view::draw(f, &app))
                    .unwrap_or_else(|e| panic!("{e}"));
            })
        });
    }
}

fn render_teach_tasks(c: &mut Criterion) {
    let mut term = Terminal::new(TestBackend::new(160, 48)).unwrap_or_else(|e| panic!("{e}"));
    for (app, name) in [
        (teach_app(false), "teach_planned"),
        (teach_app(true), "teach_replayed_2000_samples"),
        (tasks_app(), "tasks_report"),
    ] {
        c.bench_function(&format!("render/{name}_160x48"), |b| {
            b.iter(|| {
                term.draw(|f| view::draw(f, &app))
                    .unwrap_or_else(|e| panic!("{e}"));
            })
        });
    }
}

criterion_group!(benches, render, render_teach_tasks);
criterion_main!(benches);
