//! The simulated Kinect: `armlab sim render` writes frames in the real files' format with
//! their ground truth; colour shows the blocks in their colours with shadows and a settable
//! exposure; depth reads eq. 4's raw values from an offset camera, so registration matters;
//! the arm is in the picture; and the board looks like the real frames' board.

#![allow(clippy::unwrap_used)]

use armlab::config::ArmConfig;
use armlab::sim::{LayoutRules, SimConfig, SimKinect, SimWorld, TaskId, generate};
use armlab::vision::{Frame, raw_depth_to_m};
use nalgebra::Vector3;
use opencv::core::Mat;
use opencv::imgcodecs;
use opencv::prelude::*;
use std::path::PathBuf;
use std::process::Command;

fn world(task: TaskId, seed: u64) -> SimWorld {
    let mut w = SimWorld::new(&ArmConfig::builtin());
    w.load_layout(&generate(task, seed, &LayoutRules::default()).unwrap());
    w.settle(2.0);
    w
}

fn luma(f: &Frame, u: u32, v: u32) -> f64 {
    let [r, g, b] = f.rgb_at(u, v);
    (f64::from(r) + f64::from(g) + f64::from(b)) / 3.0
}

/// Mean luma over a 5x5 patch (noise averages out).
fn patch(f: &Frame, u: f64, v: f64) -> f64 {
    let mut s = 0.0;
    for dv in -2..=2 {
        for du in -2..=2 {
            s += luma(f, (u as i32 + du) as u32, (v as i32 + dv) as u32);
        }
    }
    s / 25.0
}

#[test]
fn render_command_writes_frames_in_the_real_format_with_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let st = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["sim", "render", "--task", "3", "--seed", "2", "--out"])
        .arg(&out)
        .env("HOME", "/nonexistent-armlab-home")
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let rgb = imgcodecs::imread(out.join("rgb.png"), imgcodecs::IMREAD_UNCHANGED).unwrap();
    assert_eq!((rgb.cols(), rgb.rows(), rgb.channels()), (640, 480, 3));
    let depth: Mat =
        imgcodecs::imread(out.join("depth16.png"), imgcodecs::IMREAD_UNCHANGED).unwrap();
    assert_eq!(
        (depth.cols(), depth.rows(), depth.depth()),
        (640, 480, opencv::core::CV_16U)
    );
    let d = depth.data_typed::<u16>().unwrap();
    assert!(
        d.iter().all(|v| v & 0x3F == 0),
        "raw << 6, like the real files"
    );
    let scene: toml::Value =
        toml::from_str(&std::fs::read_to_string(out.join("scene.toml")).unwrap()).unwrap();
    assert_eq!(scene["task"].as_str(), Some("line-up"));
    assert_eq!(scene["seed"].as_integer(), Some(2));
    assert_eq!(scene["blocks"].as_array().unwrap().len(), 8);
    assert_eq!(scene["camera"]["rgb"]["fx"].as_float(), Some(526.31));
    assert!(scene["camera"]["depth"]["position_mm"].as_array().is_some());

    // The board under the depth camera's principal point reads about 724 raw (0.95 m).
    let centre = d[240 * 640 + 420] >> 6;
    assert!((raw_depth_to_m(centre) - 0.95).abs() < 0.01, "raw {centre}");

    // A bad task is refused with the reason.
    let st = Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["sim", "render", "--task", "9", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("unknown task \"9\""));
}

#[test]
fn blocks_show_their_colour_in_rgb_and_their_height_in_the_offset_depth_camera() {
    let w = world(TaskId::PickPlace, 5);
    let cfg = SimConfig::builtin();
    let mut k = SimKinect::new(&cfg, 5);
    let f = k.capture(&w);
    let (rgb, depth) = (*k.rgb_camera(), *k.depth_camera());
    for b in w.blocks() {
        let top = b.centre() + Vector3::new(0.0, 0.0, 19.0);
        let (u, v, _) = rgb.project(&top);
        let [r, g, bl] = f.rgb_at(u.round() as u32, v.round() as u32);
        let (r, g, bl) = (i32::from(r), i32::from(g), i32::from(bl));
        match b.colour {
            armlab::sim::BlockColour::Red => assert!(r > g + 60 && r > bl + 60, "{r} {g} {bl}"),
            armlab::sim::BlockColour::Green => assert!(g > r + 15 && g > bl + 15, "{r} {g} {bl}"),
            _ => assert!(bl > r + 30 && bl > g + 20, "{r} {g} {bl}"),
        }
        // The depth camera sees the block's top where it projects the top, not where the
        // RGB camera does: the two are tens of pixels apart.
        let (ud, vd, zd) = depth.project(&top);
        assert!(
            (ud - u).hypot(vd - v) > 15.0,
            "registration matters: {u},{v} vs {ud},{vd}"
        );
        let raw = f.depth_at(ud.round() as u32, vd.round() as u32);
        let z_m = raw_depth_to_m(raw);
        assert!(
            (z_m - zd / 1000.0).abs() < 0.006,
            "block top at {zd} mm reads {z_m} m"
        );
        let board = f.depth_at(ud.round() as u32 + 40, vd.round() as u32);
        assert!(
            board > raw + 8,
            "the board is deeper than the block: {board} vs {raw}"
        );
    }
}

#[test]
fn exposure_shadows_noise_and_the_arm_are_visible() {
    let mut w = world(TaskId::PickPlace, 5);
    // Lean the arm out over the board.
    for s in &mut w.servos {
        s.torque_on = true;
    }
    w.servos[1].command(-0.7, 10.0);
    w.servos[3].command(-0.9, 10.0);
    w.advance_to(w.time_s() + 1.0);
    let cfg = SimConfig::builtin();
    let mut k = SimKinect::new(&cfg, 1);
    let f = k.capture(&w);
    let cam = *k.rgb_camera();
    // Open board near a corner of the annulus: bright, not saturated.
    let open = Vector3::new(-250.0, -250.0, 0.0);
    let (u, v, _) = cam.project(&open);
    let board = patch(&f, u, v);
    assert!((150.0..240.0).contains(&board), "board luma {board}");
    // The palm seen from above is the gripper's grey, darker than the board.
    let palm = w
        .arm_parts()
        .iter()
        .find(|p| p.kind == armlab::sim::body::PartKind::Hand)
        .unwrap();
    let (pu, pv, _) = cam.project(&(palm.pose.translation.vector + Vector3::new(0.0, 0.0, 14.0)));
    assert!(
        patch(&f, pu, pv) < board - 60.0,
        "the arm is in the picture"
    );
    // Beside a block, away from the lamp, the board is in shadow.
    let b = w.blocks()[0];
    let l = Vector3::new(0.3, -0.45, 1.0).normalize();
    let shadow = b.centre() - l * (19.0 / l.z) + Vector3::new(0.0, 0.0, -19.0);
    let (su, sv, _) = cam.project(&shadow);
    assert!(
        patch(&f, su, sv) < board - 30.0,
        "shadow {} vs board {board}",
        patch(&f, su, sv)
    );
    // Exposure: over-exposed, the board saturates (colour thresholds must cope).
    k.set_exposure(1.6);
    let bright = k.capture(&w);
    assert!(patch(&bright, u, v) > 250.0, "{}", patch(&bright, u, v));
    // Noise: two frames differ pixel by pixel but not on average; same seed, same frames.
    k.set_exposure(1.0);
    let g = k.capture(&w);
    let differ = f.rgb.iter().zip(&g.rgb).filter(|(a, b)| a != b).count();
    assert!(differ > f.rgb.len() / 2, "sensor noise changes most pixels");
    assert!((patch(&g, u, v) - board).abs() < 3.0);
    let mut k2 = SimKinect::new(&cfg, 1);
    assert_eq!(k2.capture(&w), f, "same seed, same first frame");
}

#[test]
fn the_board_looks_like_the_real_frames_board() {
    let real = std::env::var_os("ARMLAB_REAL_FRAMES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/kinect"));
    let path = real.join("ex0_rgb.png");
    if !path.exists() {
        eprintln!(
            "SKIPPED: no real Kinect frames at {} (set ARMLAB_REAL_FRAMES)",
            real.display()
        );
        return;
    }
    let m = imgcodecs::imread(&path, imgcodecs::IMREAD_COLOR).unwrap();
    let bytes = m.data_bytes().unwrap();
    // Median luma of the real board's open middle band (rows 340-420, columns 150-450).
    let mut real_luma: Vec<f64> = Vec::new();
    for v in 340..420 {
        for u in 150..450 {
            let i = (v * 640 + u) * 3;
            real_luma.push(
                (f64::from(bytes[i]) + f64::from(bytes[i + 1]) + f64::from(bytes[i + 2])) / 3.0,
            );
        }
    }
    real_luma.sort_by(f64::total_cmp);
    let real_median = real_luma[real_luma.len() / 2];
    let w = SimWorld::new(&ArmConfig::builtin());
    let f = SimKinect::new(&SimConfig::builtin(), 1).capture(&w);
    let mut ours: Vec<f64> = Vec::new();
    for v in 340..420 {
        for u in 150..450 {
            ours.push(luma(&f, u, v));
        }
    }
    ours.sort_by(f64::total_cmp);
    let ours_median = ours[ours.len() / 2];
    assert!(
        (ours_median - real_median).abs() < 30.0,
        "board luma: ours {ours_median}, real {real_median}"
    );
}

/// FNV-1a over a frame's RGB bytes and raw depth values (little-endian).
fn frame_hash(f: &Frame) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: u8| {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    f.rgb.iter().for_each(|&b| eat(b));
    f.depth_raw
        .iter()
        .for_each(|d| d.to_le_bytes().into_iter().for_each(&mut eat));
    h
}

/// The renderer's exact output, pinned. Task surveys over 20 seeds are chaotic: one pixel
/// rendered differently shifts where the vision sees a block, and with it every run's
/// results, so a speed-up of the camera must leave every frame byte-identical. When an
/// output change is intended (new lighting, a new part in the scene...), run this test with
/// `-- --nocapture`, check the frames still look right (`armlab sim render`), and paste the
/// printed hashes here.
#[test]
fn frames_are_exactly_the_pinned_ones() {
    let leaning = |task, seed| {
        let mut w = world(task, seed);
        for s in &mut w.servos {
            s.torque_on = true;
        }
        w.servos[1].command(-0.6, 10.0);
        w.servos[3].command(-1.0, 10.0);
        w.settle(2.0);
        w
    };
    let cases: [(&str, SimWorld, u64); 5] = [
        (
            "pyramid 3, arm over the board",
            leaning(TaskId::Pyramid, 3),
            1,
        ),
        (
            "line-up 1, arm over the board",
            leaning(TaskId::LineUp, 1),
            7,
        ),
        ("pick-place 5, arm parked", world(TaskId::PickPlace, 5), 5),
        (
            "teach 1 (holes), arm over the board",
            leaning(TaskId::Teach, 1),
            2,
        ),
        ("empty board", SimWorld::new(&ArmConfig::builtin()), 1),
    ];
    let mut got = Vec::new();
    for (name, w, seed) in &cases {
        let mut k = SimKinect::new(&SimConfig::builtin(), *seed);
        // Two frames (the second has other noise) and an over-exposed one.
        let a = frame_hash(&k.capture(w));
        let b = frame_hash(&k.capture(w));
        k.set_exposure(1.6);
        let c = frame_hash(&k.capture(w));
        println!("(\"{name}\", [{a:#018x}, {b:#018x}, {c:#018x}]),");
        got.push((*name, [a, b, c]));
    }
    let pinned: Vec<(&str, [u64; 3])> = vec![
        (
            "pyramid 3, arm over the board",
            [0x972327da63f6aa43, 0x6c8ce12c862032a7, 0xca5ef7d6d6211507],
        ),
        (
            "line-up 1, arm over the board",
            [0xa6c4adf76896b654, 0x5c97943517606596, 0x20b38039fe37b8c6],
        ),
        (
            "pick-place 5, arm parked",
            [0x62ff25dbe894addb, 0xfba1d3aad294282d, 0xc3769fc5c7e18d8f],
        ),
        (
            "teach 1 (holes), arm over the board",
            [0xd8e883f1977937a7, 0x171946eb21b86733, 0x35b33132a9310f39],
        ),
        (
            "empty board",
            [0xcb293c5a13eb50cd, 0x2fc34b69c6de54e9, 0x333b163308f867c3],
        ),
    ];
    assert_eq!(got, pinned);
}
