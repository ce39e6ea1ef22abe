//! End to end: the real binary in tmux, on frames of the simulated Kinect, doing what an
//! operator does on the camera screens. Calibrate (pick the four board corners in the colour
//! and the depth frame, accept, find `camera.toml` written with the residuals the screen
//! showed, read world coordinates under the crosshair); tune a colour threshold and save it;
//! look at the detections; and the same pictures as plain ASCII.

#![allow(clippy::unwrap_used)]

mod support;

use armlab::sim::SimConfig;
use armlab::sim::camera::pinhole::Pinhole;
use armlab::vision::{CameraCalibration, ColorsConfig};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use support::tmux::{Tmux, available};

const WAIT: Duration = Duration::from_secs(60);

/// A calibration directory of its own (saves go there) and simulated frames of task 1's
/// layout, seed 1, rendered by `armlab sim render`.
fn setup() -> (tempfile::TempDir, PathBuf, String) {
    let tmp = tempfile::tempdir().unwrap();
    let calib = tmp.path().join("calibration");
    std::fs::create_dir(&calib).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration");
    for f in [
        "arm.toml",
        "camera.toml",
        "colors.toml",
        "sim.toml",
        "referee.toml",
    ] {
        std::fs::copy(shipped.join(f), calib.join(f)).unwrap();
    }
    let frames = tmp.path().join("frames");
    let out = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["sim", "render", "--task", "1", "--seed", "1", "--out"])
        .arg(&frames)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let camera = format!(
        "files:{},{}",
        frames.join("rgb.png").display(),
        frames.join("depth16.png").display()
    );
    (tmp, calib, camera)
}

fn console(tag: &str, calib: &Path, camera: &str, graphics: &str) -> Tmux {
    let bin = env!("CARGO_BIN_EXE_armlab");
    let calib = calib.to_str().unwrap();
    Tmux::start(
        tag,
        120,
        40,
        &[
            bin,
            "--calibration",
            calib,
            "--camera",
            camera,
            "--graphics",
            graphics,
        ],
        &[("HOME", "/nonexistent-armlab-home")],
    )
}

/// The numbers in "NAME (a, b)" on the screen.
fn pair_after(screen: &str, name: &str) -> Option<(i64, i64)> {
    let at = screen.find(&format!("{name} ("))? + name.len() + 2;
    let rest = &screen[at..];
    let end = rest.find(')')?;
    let mut it = rest[..end].split(',').map(|s| s.trim().parse::<i64>());
    Some((it.next()?.ok()?, it.next()?.ok()?))
}

/// Where the crosshair is, from the loupe's title, once two reads 150 ms apart agree (a key
/// still in flight, or a screen captured half drawn, does not count).
fn crosshair_at(t: &Tmux) -> (i64, i64) {
    let mut last = None;
    for _ in 0..200 {
        let s = t.screen();
        let now = pair_after(&s, "loupe");
        if let Some(p) = now.filter(|_| now == last) {
            return p;
        }
        last = now;
        std::thread::sleep(Duration::from_millis(150));
    }
    panic!("no steady crosshair position on screen:\n{}", t.screen());
}

/// Moves the crosshair to `target` with the arrow keys (4 px) and Shift+arrows (1 px),
/// reading where it is from the loupe's title, as an operator watching the numbers would.
fn steer(t: &Tmux, target: (i64, i64)) {
    for _ in 0..30 {
        let (u, v) = crosshair_at(t);
        let (dx, dy) = (target.0 - u, target.1 - v);
        if (dx, dy) == (0, 0) {
            return;
        }
        let mut keys = Vec::new();
        let axis = |d: i64, minus: &'static str, plus: &'static str, keys: &mut Vec<String>| {
            let name = if d < 0 { minus } else { plus };
            for _ in 0..d.abs() / 4 {
                keys.push(name.to_string());
            }
            for _ in 0..d.abs() % 4 {
                keys.push(format!("S-{name}"));
            }
        };
        axis(dx, "Left", "Right", &mut keys);
        axis(dy, "Up", "Down", &mut keys);
        let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
        t.keys(&keys);
        // Let the keys land before looking again.
        let start = std::time::Instant::now();
        while start.elapsed() < Duration::from_secs(5)
            && pair_after(&t.screen(), "loupe") != Some(target)
        {
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    panic!("the crosshair did not reach {target:?}");
}

/// The board corners as the simulated cameras see them, in the wizard's order.
fn corners(depth: bool) -> Vec<(i64, i64)> {
    let cfg = SimConfig::builtin();
    let cam = if depth {
        Pinhole::depth(&cfg)
    } else {
        Pinhole::rgb(&cfg)
    };
    let (x, y) = (cfg.board.width_mm / 2.0, cfg.board.depth_mm / 2.0);
    [(-x, y), (x, y), (x, -y), (-x, -y)]
        .iter()
        .map(|&(wx, wy)| {
            let (u, v, _) = cam.project(&Vector3::new(wx, wy, 0.0));
            // The corner pixel itself, a little inside the board.
            let inward = |p: f64, c: f64| if p < c { p.ceil() } else { p.floor() };
            (inward(u, 320.0) as i64, inward(v, 240.0) as i64)
        })
        .collect()
}

#[test]
fn calibrate_on_simulated_frames_and_read_world_coordinates() {
    if !available() {
        return;
    }
    let (_tmp, calib, camera) = setup();
    let before = std::fs::read_to_string(calib.join("camera.toml")).unwrap();
    let t = console("calib", &calib, &camera, "halfblocks");
    t.keys(&["F3"]);
    t.wait_for("the RGB step with a picture", WAIT, |s| {
        s.contains("1 RGB") && s.contains("point 1/4: top left") && s.contains('▀')
    });
    for (i, c) in corners(false).into_iter().enumerate() {
        steer(&t, c);
        t.keys(&["Enter"]);
        let next = if i < 3 {
            format!("point {}/4", i + 2)
        } else {
            "2 depth".to_string()
        };
        t.wait_for(&next, WAIT, |s| s.contains(&next));
    }
    // Everything a test reads is in what it waits for: tmux may capture a screen half drawn.
    t.wait_for("the depth step", WAIT, |s| {
        s.contains("2 depth ×6") && s.contains("The same point in depth")
    });
    for (i, c) in corners(true).into_iter().enumerate() {
        steer(&t, c);
        t.keys(&["Enter"]);
        let next = if i < 3 {
            format!("point {}/4", i + 2)
        } else {
            "3 world".to_string()
        };
        t.wait_for(&next, WAIT, |s| s.contains(&next));
    }
    t.wait_for("the solution", WAIT, |s| {
        s.contains("3 World points and residuals")
            && s.contains("RMS")
            && s.contains("residuals in mm")
    });
    t.keys(&["a"]);
    t.wait_for("the save", WAIT, |s| {
        s.contains("world point under the crosshair") && s.contains("saved")
    });

    // The file is written, parses, holds the points picked and the residuals shown.
    let saved = CameraCalibration::load(&calib.join("camera.toml")).unwrap();
    assert_ne!(
        std::fs::read_to_string(calib.join("camera.toml")).unwrap(),
        before
    );
    let pts = &saved.extrinsics.points;
    assert_eq!(pts.len(), 4);
    for (p, c) in pts.iter().zip(corners(false)) {
        assert_eq!(p.rgb_px, [c.0 as f64, c.1 as f64]);
    }
    for (r, c) in saved.registration.points.iter().zip(corners(true)) {
        assert_eq!(r.depth_px, [c.0 as f64, c.1 as f64]);
    }
    assert!(
        saved.extrinsics.affine.rms_mm < 5.0,
        "corners picked to the pixel fit within a few mm: {}",
        saved.extrinsics.affine.rms_mm
    );
    assert!(saved.made_from.contains("console calibration wizard"));

    // Now the crosshair reads world coordinates: put it where the new calibration sees the
    // world point (150, -100) on the board, and read them back.
    let px = saved.world_to_pixel([150.0, -100.0, 0.0]).unwrap();
    steer(&t, (px[0].round() as i64, px[1].round() as i64));
    // The panel is drawn after the loupe's title: let the screen finish.
    std::thread::sleep(Duration::from_millis(500));
    let s = t.wait_for("world coordinates", WAIT, |s| {
        s.contains("world x") && s.contains("world y") && s.contains("world z")
    });
    let read = |name: &str| -> f64 {
        let line = s.lines().find(|l| l.contains(name)).unwrap();
        let at = line.find(name).unwrap() + name.len();
        line[at..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (x, y, z) = (read("world x"), read("world y"), read("world z"));
    assert!(
        (x - 150.0).abs() < 6.0 && (y + 100.0).abs() < 6.0,
        "{x} {y}\n{s}"
    );
    assert!(z.abs() < 10.0, "on the board: {z}");
    t.keys(&["q"]);
    assert_eq!(t.wait_exit(WAIT), 0);
}

#[test]
fn tune_a_threshold_see_the_mask_and_save_it() {
    if !available() {
        return;
    }
    let (_tmp, calib, camera) = setup();
    let path = calib.join("colors.toml");
    let before = std::fs::read_to_string(&path).unwrap();
    let t = console("hsv", &calib, &camera, "halfblocks");
    t.keys(&["F5"]);
    t.wait_for("the red mask", WAIT, |s| {
        s.contains("red mask │") && s.contains("blobs")
    });
    // Four colours on from red is blue.
    t.keys(&["c", "c", "c", "c"]);
    t.wait_for("the blue mask", WAIT, |s| {
        s.contains("blue mask │") && s.contains("H lo  95")
    });
    // Select S lo, steps of 20, raise it by one step.
    t.keys(&["Down", "Down", ".", ".", "Right"]);
    t.wait_for("S lo raised", WAIT, |s| {
        s.contains("S lo 100") && s.contains("unsaved changes")
    });
    // The HSV under the crosshair: move it onto the blue block.
    let cfg = SimConfig::builtin();
    let scene = std::fs::read_to_string(
        Path::new(&camera["files:".len()..camera.find(',').unwrap()])
            .parent()
            .unwrap()
            .join("scene.toml"),
    )
    .unwrap();
    let blue = blue_block_centre(&scene);
    let (u, v, _) = Pinhole::rgb(&cfg).project(&Vector3::new(blue[0], blue[1], 38.0));
    let (u, v) = (u.round() as i64, v.round() as i64);
    loop {
        let s = t.screen();
        let (cu, cv) = pair_after(&s, "at").unwrap();
        if (cu - u).abs() < 8 && (cv - v).abs() < 8 {
            break;
        }
        let key = if (cu - u).abs() >= 8 {
            if cu < u { "d" } else { "a" }
        } else if cv < v {
            "s"
        } else {
            "w"
        };
        t.keys(&[key]);
        t.wait_for("the crosshair to move", WAIT, |s| {
            pair_after(s, "at") != Some((cu, cv))
        });
    }
    t.wait_for("the HSV of the blue block", WAIT, |s| {
        s.contains("inside blue") && s.contains(" H ") && s.contains(" S ") && s.contains(" V ")
    });
    t.keys(&["Enter"]);
    t.wait_for("the save", WAIT, |s| {
        s.contains("saved") && !s.contains("unsaved changes")
    });
    let after = std::fs::read_to_string(&path).unwrap();
    let c = ColorsConfig::load(&path).unwrap();
    assert_eq!(
        c.ranges(armlab::vision::BlockColour::Blue)[0].lo,
        [95, 100, 60]
    );
    let changed: Vec<(&str, &str)> = before
        .lines()
        .zip(after.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 1, "only blue's line changed: {changed:?}");
    assert!(
        after.contains("# Tuned on the real Kinect frames"),
        "comments kept"
    );
    t.keys(&["q"]);
    assert_eq!(t.wait_exit(WAIT), 0);
}

/// x, y of the blue block in a `scene.toml`.
fn blue_block_centre(scene: &str) -> [f64; 2] {
    let v: toml::Value = toml::from_str(scene).unwrap();
    let b = v["blocks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["colour"].as_str() == Some("blue"))
        .unwrap();
    [b["x_mm"].as_float().unwrap(), b["y_mm"].as_float().unwrap()]
}

#[test]
fn ascii_pictures_and_the_detection_table() {
    if !available() {
        return;
    }
    let (_tmp, calib, camera) = setup();
    let t = console("ascii", &calib, &camera, "ascii");
    t.keys(&["F4"]);
    // The white board is drawn with the densest characters, the floor with blanks.
    let s = t.wait_for("detections", WAIT, |s| {
        s.contains("blocks │ detection") && s.contains("@@@@@@@@")
    });
    assert!(
        !s.contains('▀') && !s.contains('▄'),
        "no half blocks in ASCII mode: {s}"
    );
    t.keys(&["F5"]);
    t.wait_for("the mask", WAIT, |s| {
        s.contains("red mask │") && s.contains("H lo")
    });
    // The log screen lists what happened, with levels.
    t.keys(&["F7"]);
    t.wait_for("the log", WAIT, |s| {
        s.contains("Log │ all levels") && s.contains("camera pictures: ascii (chosen)")
    });
    t.keys(&["q"]);
    assert_eq!(t.wait_exit(WAIT), 0);
}

#[test]
fn a_camera_that_stops_is_reported_and_comes_back() {
    if !available() {
        return;
    }
    let (tmp, calib, camera) = setup();
    // The frames as a recording directory, played in a loop.
    let rec = tmp.path().join("rec");
    std::fs::create_dir(&rec).unwrap();
    let files = &camera["files:".len()..];
    let (rgb, depth) = files.split_once(',').unwrap();
    std::fs::copy(rgb, rec.join("a_rgb.png")).unwrap();
    std::fs::copy(depth, rec.join("a_depth16.png")).unwrap();
    let t = console(
        "camstop",
        &calib,
        &format!("dir:{}", rec.display()),
        "halfblocks",
    );
    t.keys(&["F4"]);
    t.wait_for("a picture", WAIT, |s| {
        s.contains('▀') && s.contains("recorded pairs")
    });
    let gone = tmp.path().join("rec-unplugged");
    std::fs::rename(&rec, &gone).unwrap();
    // The message names the source.
    t.wait_for("the camera's failure", WAIT, |s| {
        s.contains("no camera picture") && s.contains("rec")
    });
    // The rest of the console carries on: the dashboard still shows the arm.
    t.keys(&["F1"]);
    t.wait_for("the dashboard", WAIT, |s| s.contains("│ shoulder"));
    std::fs::rename(&gone, &rec).unwrap();
    t.keys(&["F4"]);
    t.wait_for("the picture again", WAIT, |s| {
        s.contains('▀') && !s.contains("no camera picture")
    });
    t.keys(&["F7"]);
    t.wait_for("the log", WAIT, |s| {
        s.contains("Log │") && s.contains("camera: frames from")
    });
    t.keys(&["q"]);
    assert_eq!(t.wait_exit(WAIT), 0);
}

#[test]
fn the_user_config_file_sets_defaults_and_flags_override_it() {
    if !available() {
        return;
    }
    let (tmp, calib, _) = setup();
    let xdg = tmp.path().join("xdg");
    std::fs::create_dir_all(xdg.join("armlab")).unwrap();
    std::fs::write(
        xdg.join("armlab/config.toml"),
        "camera = \"none\"\ngraphics = \"ascii\"\ntheme = \"light\"\n",
    )
    .unwrap();
    let bin = env!("CARGO_BIN_EXE_armlab");
    let xdg_s = xdg.to_str().unwrap();
    let env = [
        ("HOME", "/nonexistent-armlab-home"),
        ("XDG_CONFIG_HOME", xdg_s),
    ];
    let calib_s = calib.to_str().unwrap();
    let t = Tmux::start("config", 120, 40, &[bin, "--calibration", calib_s], &env);
    t.keys(&["F4"]);
    t.wait_for("no camera", WAIT, |s| {
        s.contains("no camera (--camera none)")
    });
    t.keys(&["F7"]);
    t.wait_for("the log", WAIT, |s| {
        s.contains("Log │") && s.contains("camera pictures: ascii (chosen)")
    });
    t.keys(&["q"]);
    assert_eq!(t.wait_exit(WAIT), 0);
    // A flag beats the file.
    let t = Tmux::start(
        "config2",
        120,
        40,
        &[bin, "--calibration", calib_s, "--graphics", "halfblocks"],
        &env,
    );
    t.keys(&["F7"]);
    t.wait_for("the log", WAIT, |s| {
        s.contains("Log │") && s.contains("camera pictures: halfblocks (chosen)")
    });
    t.keys(&["q"]);
    assert_eq!(t.wait_exit(WAIT), 0);
    // A bad value stops armlab before the terminal is touched, naming the file and the key.
    std::fs::write(xdg.join("armlab/config.toml"), "graphics = \"retina\"\n").unwrap();
    let out = Command::new(bin)
        .args(["--calibration", calib_s])
        .env("XDG_CONFIG_HOME", &xdg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("config.toml") && err.contains("\"retina\""),
        "{err}"
    );
    let out = Command::new(bin)
        .args(["--camera", "webcam"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("\"webcam\" is not a camera source"), "{err}");
}
