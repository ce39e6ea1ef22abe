//! The camera screens without a terminal: the calibration wizard, the vision and HSV screens
//! and the log, driven by keys and mouse clicks on the update logic, with pictures made by
//! the preview renderer from a simulated Kinect frame, and committed snapshots of every screen
//! on ratatui's TestBackend (ASCII pictures, so the snapshots show the picture).

#![allow(clippy::unwrap_used)]

use armlab::config::{ArmConfig, ConfigError};
use armlab::sim::{LayoutRules, SimConfig, SimKinect, SimWorld, TaskId, generate};
use armlab::tui::app::{App, Effect, LogLevel, Msg, Saved};
use armlab::tui::calib::CalibStep;
use armlab::tui::camera::CameraFeed;
use armlab::tui::graphics::{Graphics, GraphicsMode};
use armlab::tui::layout;
use armlab::tui::preview::{Job, PaneId, Picture, Renderer};
use armlab::tui::screen::Screen;
use armlab::tui::theme::Theme;
use armlab::tui::view;
use armlab::tui::vision_setup::VisionSetup;
use armlab::vision::{BlockColour, Frame};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// The simulated Kinect's picture of task 1's layout, seed 1 (rendered once).
fn sim_frame() -> Arc<Frame> {
    static F: OnceLock<Arc<Frame>> = OnceLock::new();
    F.get_or_init(|| {
        let cfg = ArmConfig::builtin();
        let mut w = SimWorld::new(&cfg);
        w.load_layout(&generate(TaskId::PickPlace, 1, &LayoutRules::default()).unwrap());
        w.settle(1.0);
        Arc::new(SimKinect::new(&SimConfig::builtin(), 1).capture(&w))
    })
    .clone()
}

/// The shipped calibration, by the relative path the console shows (tests run in the
/// package directory; an absolute path would differ from checkout to checkout).
fn calibration_dir() -> &'static Path {
    Path::new("calibration")
}

fn key(c: KeyCode) -> Msg {
    Msg::Key(KeyEvent::new(c, KeyModifiers::NONE))
}

fn ch(c: char) -> Msg {
    key(KeyCode::Char(c))
}

fn shift(c: KeyCode) -> Msg {
    Msg::Key(KeyEvent::new(c, KeyModifiers::SHIFT))
}

/// A console on `screen` with the shipped calibration, ASCII pictures, a `w` x `h` terminal
/// and the simulated frame from the camera.
fn app_on(screen: Screen, w: u16, h: u16, mode: GraphicsMode) -> App {
    let mut a = App::new(
        Theme::default_theme(),
        vec!["dark".into(), "light".into()],
        &ArmConfig::builtin(),
        "simulator".into(),
    )
    .with_vision(VisionSetup::load(calibration_dir()))
    .with_graphics(Graphics::fixed(mode));
    a.update(Msg::Resize(w, h));
    a.update(Msg::Camera(Box::new(CameraFeed {
        source: "simulated Kinect".into(),
        frame: Some(sim_frame()),
        seq: 1,
        fps: 15.0,
        error: None,
    })));
    match screen {
        Screen::Dashboard => {}
        s => {
            a.update(key(KeyCode::F(s.function_key())));
        }
    }
    assert_eq!(a.screen(), screen);
    a
}

/// Makes the screen's pictures as the worker would, with the timings fixed so snapshots do
/// not change from run to run.
fn with_pictures(a: &mut App) {
    let spec = a.preview_spec().expect("a camera screen wants pictures");
    let mut set = Renderer::new(a.feeds().graphics.clone()).render(&Job {
        frame: sim_frame(),
        frame_seq: 1,
        spec: Arc::new(spec),
    });
    set.work_ms = 0.0;
    set.rate_hz = 15.0;
    if let Some(Ok(d)) = &mut set.detected {
        d.ms = 1.0;
    }
    a.update(Msg::Preview(Arc::new(set)));
}

fn render(a: &App, w: u16, h: u16) -> String {
    let mut term = Terminal::new(TestBackend::new(w, h)).unwrap();
    term.draw(|f| view::draw(f, a)).unwrap();
    format!("{}", term.backend())
}

/// The crosshair position the calibration screen shows in the loupe's title.
fn loupe_title(s: &str) -> (i64, i64) {
    let at = s.find("loupe (").unwrap() + 7;
    let end = at + s[at..].find(')').unwrap();
    let mut it = s[at..end].split(',').map(|v| v.trim().parse().unwrap());
    (it.next().unwrap(), it.next().unwrap())
}

#[test]
fn tab_and_function_keys_switch_screens_and_each_shows_its_keys() {
    let mut a = app_on(Screen::Dashboard, 120, 40, GraphicsMode::Ascii);
    for s in [
        Screen::Teach,
        Screen::Calibrate,
        Screen::Vision,
        Screen::Hsv,
        Screen::Tasks,
        Screen::Log,
    ] {
        a.update(key(KeyCode::Tab));
        assert_eq!(a.screen(), s);
    }
    a.update(key(KeyCode::Tab));
    assert_eq!(a.screen(), Screen::Dashboard);
    a.update(Msg::Key(KeyEvent::new(
        KeyCode::BackTab,
        KeyModifiers::SHIFT,
    )));
    assert_eq!(a.screen(), Screen::Log);
    // Each screen's status line shows its own keys and the shared ones.
    for (s, own) in [
        (Screen::Dashboard, "joint/Cartesian"),
        (Screen::Teach, "record"),
        (Screen::Calibrate, "take point"),
        (Screen::Vision, "select block"),
        (Screen::Hsv, "lower/raise"),
        (Screen::Tasks, "start task"),
        (Screen::Log, "oldest/newest"),
    ] {
        a.update(key(KeyCode::F(s.function_key())));
        let text = render(&a, 120, 40);
        let last = text.lines().last().unwrap();
        assert!(
            last.contains(own) && last.contains("E-STOP"),
            "{s:?}: {last}"
        );
    }
    // Space is the E-stop on every screen.
    for s in Screen::ALL {
        a.update(key(KeyCode::F(s.function_key())));
        assert!(
            matches!(a.update(ch(' ')).as_slice(), [Effect::Estop(_)]),
            "{s:?}"
        );
    }
    // Only the camera screens want frames.
    assert!(
        a.preview_spec().is_none(),
        "the log screen shows no picture"
    );
    a.update(key(KeyCode::F(4)));
    assert!(a.preview_spec().is_some());
}

#[test]
fn calibration_wizard_takes_points_solves_and_asks_to_save() {
    let mut a = app_on(Screen::Calibrate, 120, 40, GraphicsMode::Ascii);
    let calib = a.vision().calib.clone().unwrap();
    // The crosshair starts where the calibration in use sees the first board corner.
    let first = calib.world_to_pixel(a.calibrate().world_mm[0]).unwrap();
    assert_eq!(
        a.calibrate().crosshair,
        [first[0].round(), first[1].round()]
    );
    // Arrows move by the step (4 px), Shift by one pixel, and the step can change.
    let start = a.calibrate().crosshair;
    a.update(key(KeyCode::Right));
    a.update(shift(KeyCode::Down));
    assert_eq!(a.calibrate().crosshair, [start[0] + 4.0, start[1] + 1.0]);
    a.update(ch('.'));
    a.update(key(KeyCode::Left));
    assert_eq!(a.calibrate().crosshair, [start[0] - 12.0, start[1] + 1.0]);
    a.update(ch(','));
    with_pictures(&mut a);
    let s = render(&a, 120, 40);
    assert_eq!(loupe_title(&s), (start[0] as i64 - 12, start[1] as i64 + 1));
    insta::assert_snapshot!("calibrate_rgb_120x40", s);

    // A click on the picture puts the crosshair on the pixel under it.
    let l = layout::calibrate(
        layout::chrome(a.feeds().area).body,
        (640, 480),
        a.feeds().graphics.cell_px(),
    );
    a.update(Msg::Mouse(MouseEvent {
        kind: MouseEventKind::Down(MouseButton::Left),
        column: l.picture.x + l.picture.width / 2,
        row: l.picture.y + l.picture.height / 2,
        modifiers: KeyModifiers::NONE,
    }));
    let [u, v] = a.calibrate().crosshair;
    assert!(
        (u - 320.0).abs() <= 8.0 && (v - 240.0).abs() <= 16.0,
        "{u} {v}"
    );

    // Four points in the colour frame, then the depth frame; Backspace drops the last.
    for i in 0..4 {
        a.update(Msg::Mouse(MouseEvent {
            kind: MouseEventKind::Down(MouseButton::Left),
            column: l.picture.x + 10 + 5 * i,
            row: l.picture.y + 4 + 3 * i,
            modifiers: KeyModifiers::NONE,
        }));
        a.update(key(KeyCode::Enter));
    }
    assert_eq!(a.calibrate().step, CalibStep::Depth);
    assert_eq!(a.calibrate().rgb_px.len(), 4);
    a.update(key(KeyCode::Enter));
    a.update(key(KeyCode::Backspace));
    assert!(a.calibrate().depth_px.is_empty());
    // The depth crosshair starts where the registration maps the RGB point.
    let d = armlab::vision::pick::rgb_to_depth_px(&calib, a.calibrate().rgb_px[0]).unwrap();
    assert_eq!(a.calibrate().crosshair, [d[0].round(), d[1].round()]);
    with_pictures(&mut a);
    insta::assert_snapshot!("calibrate_depth_120x40", render(&a, 120, 40));
    a.update(ch(']'));
    assert_eq!(a.calibrate().gain(), 10.0);
    a.update(ch('['));
    for _ in 0..4 {
        a.update(key(KeyCode::Enter));
    }
    assert_eq!(a.calibrate().step, CalibStep::World);
    assert!(
        matches!(a.calibrate().solution, Some(Ok(_))),
        "{:?}",
        a.calibrate().solution
    );

    // Edit a world coordinate: the solution follows.
    let before = a.calibrate().solution.clone();
    a.update(key(KeyCode::Enter));
    for c in "-290".chars() {
        a.update(ch(c));
    }
    a.update(key(KeyCode::Enter));
    assert_eq!(a.calibrate().world_mm[0][0], -290.0);
    assert_ne!(
        format!("{before:?}"),
        format!("{:?}", a.calibrate().solution)
    );
    // A bad number is refused with the reason, and the coordinate stays.
    a.update(key(KeyCode::Enter));
    a.update(ch('-'));
    a.update(ch('-'));
    a.update(key(KeyCode::Enter));
    assert!(
        a.calibrate()
            .note
            .as_ref()
            .unwrap()
            .1
            .contains("\"--\" is not a number")
    );
    a.update(key(KeyCode::Esc));
    assert_eq!(a.calibrate().world_mm[0][0], -290.0);
    with_pictures(&mut a);
    let s = render(&a, 120, 40);
    assert!(
        s.contains("3 World points and residuals") && s.contains("RMS"),
        "{s}"
    );
    insta::assert_snapshot!("calibrate_world_120x40", s);

    // Accepting asks the runtime to save camera.toml where the calibration came from.
    let fx = a.update(ch('a'));
    let [Effect::SaveCamera { path, calib }] = fx.as_slice() else {
        panic!("{fx:?}")
    };
    assert_eq!(path, &calibration_dir().join("camera.toml"));
    assert_eq!(calib.extrinsics.points.len(), 4);
    let rev = a.vision().revision;
    a.update(Msg::Saved(Saved::Camera {
        path: path.clone(),
        result: Ok(calib.clone()),
    }));
    assert_eq!(a.calibrate().step, CalibStep::Check);
    assert!(
        a.vision().revision > rev,
        "the detector takes the new calibration"
    );
    assert_eq!(a.vision().calib.as_deref(), Some(&**calib));
    with_pictures(&mut a);
    let s = render(&a, 120, 40);
    assert!(s.contains("world x") && s.contains("saved"), "{s}");

    // A failed save says why and keeps the wizard where it was.
    let mut b = app_on(Screen::Calibrate, 120, 40, GraphicsMode::Ascii);
    for _ in 0..8 {
        b.update(key(KeyCode::Enter));
    }
    assert_eq!(b.calibrate().step, CalibStep::World);
    b.update(Msg::Saved(Saved::Camera {
        path: "/read-only/camera.toml".into(),
        result: Err(Arc::new(ConfigError::Write {
            path: "/read-only/camera.toml".into(),
            source: std::io::Error::from(std::io::ErrorKind::PermissionDenied),
        })),
    }));
    assert_eq!(b.calibrate().step, CalibStep::World);
    assert!(
        b.log_lines()
            .iter()
            .any(|l| l.level == LogLevel::Error && l.text.contains("not saved"))
    );
}

#[test]
fn depth_points_need_a_depth_reading() {
    let mut a = app_on(Screen::Calibrate, 120, 40, GraphicsMode::Ascii);
    let mut blank = (*sim_frame()).clone();
    blank.depth_raw.iter_mut().for_each(|d| *d = 0);
    a.update(Msg::Camera(Box::new(CameraFeed {
        source: "simulated Kinect".into(),
        frame: Some(Arc::new(blank)),
        seq: 2,
        fps: 15.0,
        error: None,
    })));
    for _ in 0..5 {
        a.update(key(KeyCode::Enter));
    }
    assert_eq!(a.calibrate().step, CalibStep::Depth);
    assert!(a.calibrate().depth_px.is_empty());
    let note = &a.calibrate().note.as_ref().unwrap().1;
    assert!(note.contains("no depth reading around"), "{note}");
}

#[test]
fn vision_screen_outlines_and_lists_the_blocks() {
    let mut a = app_on(Screen::Vision, 120, 40, GraphicsMode::Ascii);
    with_pictures(&mut a);
    let n = a.detection_count();
    assert!(n >= 1, "the simulated blocks are detected");
    let s = render(&a, 120, 40);
    assert!(s.contains(&format!("{n} blocks │ detection 1.0 ms")), "{s}");
    insta::assert_snapshot!("vision_120x40", s);
    a.update(key(KeyCode::Down));
    assert_eq!(a.vision_screen().selected, 1.min(n - 1));
    a.update(ch('p'));
    assert!(a.preview_spec().is_none(), "paused: no new pictures");
    assert!(render(&a, 120, 40).contains("PAUSED"));
    insta::assert_snapshot!("vision_80x24", render(&a, 80, 24));
}

#[test]
fn hsv_keys_move_bounds_and_save_asks_for_colors_toml() {
    let mut a = app_on(Screen::Hsv, 120, 40, GraphicsMode::Ascii);
    assert_eq!(a.hsv().colour, BlockColour::Red);
    let red = *a.hsv_range().unwrap();
    a.update(key(KeyCode::Right));
    assert_eq!(a.hsv_range().unwrap().lo[0], (red.lo[0] + 1) % 180);
    assert!(a.vision().colors_unsaved());
    a.update(ch('z'));
    assert_eq!(*a.hsv_range().unwrap(), red, "z puts the saved bounds back");
    // Blue: raise S lo by 20; the mask holds no more pixels than before.
    for _ in 0..4 {
        a.update(ch('c'));
    }
    assert_eq!(a.hsv().colour, BlockColour::Blue);
    with_pictures(&mut a);
    let kept_before = match a.feeds().preview.as_ref().unwrap().mask.as_ref().unwrap() {
        Ok(m) => m.kept_px,
        Err(e) => panic!("{e}"),
    };
    let rev = a.vision().revision;
    a.update(key(KeyCode::Down));
    a.update(key(KeyCode::Down));
    a.update(ch('.'));
    a.update(ch('.'));
    a.update(key(KeyCode::Right));
    assert_eq!(a.hsv_range().unwrap().lo[1], 100);
    assert!(a.vision().revision > rev, "detection follows the tuning");
    with_pictures(&mut a);
    let m = a
        .feeds()
        .preview
        .as_ref()
        .unwrap()
        .mask
        .clone()
        .unwrap()
        .unwrap();
    assert!(m.kept_px <= kept_before && m.raw_px >= m.kept_px);
    let s = render(&a, 120, 40);
    assert!(
        s.contains("S lo 100") && s.contains("unsaved changes"),
        "{s}"
    );
    assert!(s.contains(&format!("blue mask │ {} blobs", m.blobs)), "{s}");
    insta::assert_snapshot!("hsv_120x40", s);
    insta::assert_snapshot!("hsv_80x24", {
        a.update(Msg::Resize(80, 24));
        with_pictures(&mut a);
        render(&a, 80, 24)
    });
    // Enter asks to save; the saved copy becomes the reference.
    let fx = a.update(key(KeyCode::Enter));
    let [Effect::SaveColors { path, colors }] = fx.as_slice() else {
        panic!("{fx:?}")
    };
    assert_eq!(path, &calibration_dir().join("colors.toml"));
    a.update(Msg::Saved(Saved::Colors {
        path: path.clone(),
        result: Ok(colors.clone()),
    }));
    assert!(!a.vision().colors_unsaved());
}

#[test]
fn the_mouse_moves_the_hsv_crosshair_and_p_takes_in_its_pixel() {
    let mut a = app_on(Screen::Hsv, 120, 40, GraphicsMode::Ascii);
    let l = layout::hsv(
        layout::chrome(a.feeds().area).body,
        (640, 480),
        a.feeds().graphics.cell_px(),
    );
    // Over the mask, the same frame pixel as over the frame.
    a.update(Msg::Mouse(MouseEvent {
        kind: MouseEventKind::Moved,
        column: l.mask.x + 2,
        row: l.mask.y + 2,
        modifiers: KeyModifiers::NONE,
    }));
    let on_mask = a.hsv().crosshair;
    a.update(Msg::Mouse(MouseEvent {
        kind: MouseEventKind::Moved,
        column: l.frame.x + 2,
        row: l.frame.y + 2,
        modifiers: KeyModifiers::NONE,
    }));
    assert_eq!(a.hsv().crosshair, on_mask);
    // The floor's pixel is taken into red: the range now holds it.
    let hsv = a.hsv_under_crosshair().unwrap();
    a.update(ch('p'));
    assert!(armlab::vision::tune::range_contains(
        a.hsv_range().unwrap(),
        hsv
    ));
}

#[test]
fn log_screen_scrolls_and_filters_levels() {
    let mut a = app_on(Screen::Log, 120, 40, GraphicsMode::Ascii);
    for i in 0..60 {
        let level = if i % 10 == 0 {
            LogLevel::Error
        } else {
            LogLevel::Info
        };
        a.log(level, format!("line {i}"));
    }
    let s = render(&a, 120, 40);
    assert!(s.contains("line 59") && s.contains("following"), "{s}");
    a.update(key(KeyCode::PageUp));
    let s = render(&a, 120, 40);
    assert!(!s.contains("line 59") && s.contains("line 49"), "{s}");
    a.update(key(KeyCode::End));
    a.update(ch('l'));
    a.update(ch('l'));
    let s = render(&a, 120, 40);
    assert!(s.contains("errors only") && s.contains("line 50") && !s.contains("line 51"));
    a.update(ch('l'));
    a.update(Msg::Mouse(MouseEvent {
        kind: MouseEventKind::ScrollUp,
        column: 10,
        row: 10,
        modifiers: KeyModifiers::NONE,
    }));
    assert_eq!(a.log_screen().back, 3);
    a.update(key(KeyCode::End));
    insta::assert_snapshot!("log_120x40", render(&a, 120, 40));
}

#[test]
fn camera_screens_say_why_there_is_no_picture() {
    let mut a = app_on(Screen::Vision, 100, 30, GraphicsMode::Halfblocks);
    a.update(Msg::Camera(Box::new(CameraFeed {
        source: "V4L2 camera /dev/video9".into(),
        frame: None,
        seq: 0,
        fps: 0.0,
        error: Some("no V4L2 camera at \"/dev/video9\". Check it is plugged in".into()),
    })));
    let s = render(&a, 100, 30);
    assert!(
        s.contains("no camera picture: no V4L2 camera at \"/dev/video9\""),
        "{s}"
    );
    assert!(
        a.log_lines().iter().any(|l| l.text.contains("/dev/video9")),
        "logged once"
    );
    insta::assert_snapshot!("vision_no_camera", s);
}

#[test]
fn halfblock_and_ascii_pictures_fill_exactly_their_cells() {
    for mode in [GraphicsMode::Halfblocks, GraphicsMode::Ascii] {
        let mut a = app_on(Screen::Calibrate, 80, 24, mode);
        with_pictures(&mut a);
        let l = layout::calibrate(
            layout::chrome(a.feeds().area).body,
            (640, 480),
            a.feeds().graphics.cell_px(),
        );
        let set = a.feeds().preview.clone().unwrap();
        let main = set
            .pane(PaneId::Main, l.picture)
            .expect("the picture fits its cells");
        if let Picture::Text(lines) = &main.picture {
            assert_eq!(lines.len(), usize::from(l.picture.height));
            assert!(
                lines
                    .iter()
                    .all(|r| r.chars().count() == usize::from(l.picture.width))
            );
        }
        let s = render(&a, 80, 24);
        if mode == GraphicsMode::Halfblocks {
            assert!(s.contains('▀') || s.contains('▄'), "{s}");
        } else {
            insta::assert_snapshot!("calibrate_rgb_80x24", s);
        }
    }
}

#[test]
fn help_on_a_camera_screen_lists_its_keys() {
    let mut a = app_on(Screen::Hsv, 100, 36, GraphicsMode::Ascii);
    a.update(ch('?'));
    let s = render(&a, 100, 36);
    for b in armlab::tui::keymap::HSV {
        assert!(s.contains(b.what), "help lacks {}:\n{s}", b.what);
    }
    assert!(s.contains("Keys: HSV"), "{s}");
    insta::assert_snapshot!("help_hsv", s);
    a.update(ch('x'));
    assert!(!a.help_shown());
}
