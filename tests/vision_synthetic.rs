//! The detector on synthetic RGB-D frames ray-traced from known scenes: seeded random blocks
//! and stacks on the board, seen by a pinhole camera 950 mm up (slightly tilted), top faces
//! in their colour, side faces shaded, depth quantised to raw Kinect values (eq. 4). Every
//! top block must be found with the right colour and level, its centre within 3 mm and its
//! yaw within 3 degrees, and nothing else reported. (The simulator's own frames get the same
//! test once it lands; this one needs no simulator.)

#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use armlab::vision::affine::Affine2;
use armlab::vision::{
    BlockColour, BoardRegion, CameraCalibration, CameraPose, ColorsConfig, Detection, Detector,
    FoundBy, Frame, Intrinsics, m_to_raw_depth,
};
use opencv::core::{Mat, Scalar, Vec3b};
use opencv::imgproc;
use opencv::prelude::*;

/// A small deterministic generator (SplitMix64), so scenes are the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// One stack: blocks of the given colours from the bottom up, one yaw for all. (Also any
/// other box: an arm link is one long, tall "block".)
#[derive(Debug, Clone)]
struct Stack {
    x_mm: f64,
    y_mm: f64,
    yaw_rad: f64,
    colors: Vec<BlockColour>,
    /// Half the footprint along the box's own x and y, mm.
    half_mm: [f64; 2],
    /// Height of each block, mm.
    block_h_mm: f64,
    /// Paint every block this HSV instead of its colour's.
    hsv: Option<[u8; 3]>,
}

impl Stack {
    fn blocks(x_mm: f64, y_mm: f64, yaw_rad: f64, colors: Vec<BlockColour>) -> Stack {
        Stack {
            x_mm,
            y_mm,
            yaw_rad,
            colors,
            half_mm: [BLOCK_MM / 2.0; 2],
            block_h_mm: BLOCK_MM,
            hsv: None,
        }
    }
}

const BLOCK_MM: f64 = 38.0;

/// Typical HSV of each colour on the real frames (OpenCV units).
fn hsv_of(c: BlockColour) -> [u8; 3] {
    match c {
        BlockColour::Black => [140, 60, 35],
        BlockColour::Red => [177, 190, 160],
        BlockColour::Orange => [13, 235, 200],
        BlockColour::Yellow => [26, 230, 250],
        BlockColour::Green => [60, 90, 120],
        BlockColour::Blue => [113, 155, 150],
        BlockColour::Violet => [157, 120, 120],
        BlockColour::Pink => [172, 180, 215],
    }
}

fn rgb_of(hsv: [u8; 3]) -> [u8; 3] {
    let m = Mat::new_rows_cols_with_default(
        1,
        1,
        opencv::core::CV_8UC3,
        Scalar::new(f64::from(hsv[0]), f64::from(hsv[1]), f64::from(hsv[2]), 0.0),
    )
    .unwrap();
    let mut out = Mat::default();
    imgproc::cvt_color_def(&m, &mut out, imgproc::COLOR_HSV2RGB).unwrap();
    let p = out.at_2d::<Vec3b>(0, 0).unwrap();
    [p[0], p[1], p[2]]
}

/// The camera: 950 mm above the board, looking down, a little tilted and turned.
fn calibration() -> CameraCalibration {
    let pose = CameraPose {
        rvec: [std::f64::consts::PI, 0.03, 0.02],
        tvec_mm: [12.0, -8.0, 950.0],
    };
    CameraCalibration::from_pose(
        Intrinsics::KINECT,
        Affine2::IDENTITY,
        pose,
        "synthetic camera for tests",
    )
}

/// Ray-traces the scene: colour and raw depth per pixel.
fn render(calib: &CameraCalibration, stacks: &[Stack], rng: &mut Rng) -> Frame {
    let (w, h) = (640u32, 480u32);
    let k = calib.intrinsics;
    let to_world = calib.camera_to_world();
    let origin = to_world.apply([0.0, 0.0, 0.0]);
    let board = [205u8, 203, 210];
    let table = [30u8, 28, 26];
    let colors: Vec<Vec<([u8; 3], [u8; 3])>> = stacks
        .iter()
        .map(|s| {
            s.colors
                .iter()
                .map(|c| {
                    let hsv = s.hsv.unwrap_or_else(|| hsv_of(*c));
                    let side = [hsv[0], hsv[1], (f64::from(hsv[2]) * 0.72) as u8];
                    (rgb_of(hsv), rgb_of(side))
                })
                .collect()
        })
        .collect();
    let mut frame = Frame::blank(w, h);
    for v in 0..h {
        for u in 0..w {
            // Direction of the pixel's ray in the world, per mm of camera depth.
            let p1 = to_world.apply(k.pixel_to_camera(f64::from(u), f64::from(v), 1.0));
            let d = [p1[0] - origin[0], p1[1] - origin[1], p1[2] - origin[2]];
            // The board plane z = 0.
            let mut best_t = -origin[2] / d[2];
            let hit = [origin[0] + best_t * d[0], origin[1] + best_t * d[1]];
            let mut rgb = if hit[0].abs() <= 304.0 && hit[1].abs() <= 301.5 {
                board
            } else {
                table
            };
            for (s, cols) in stacks.iter().zip(&colors) {
                // Into the stack's frame: rotate by -yaw about z around its centre.
                let (c, sn) = (s.yaw_rad.cos(), s.yaw_rad.sin());
                let o = [origin[0] - s.x_mm, origin[1] - s.y_mm, origin[2]];
                let lo = [c * o[0] + sn * o[1], -sn * o[0] + c * o[1], o[2]];
                let ld = [c * d[0] + sn * d[1], -sn * d[0] + c * d[1], d[2]];
                let top = s.block_h_mm * s.colors.len() as f64;
                let bounds = [
                    (-s.half_mm[0], s.half_mm[0]),
                    (-s.half_mm[1], s.half_mm[1]),
                    (0.0, top),
                ];
                let (mut t0, mut t1, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0);
                let mut miss = false;
                for a in 0..3 {
                    if ld[a].abs() < 1e-12 {
                        if lo[a] < bounds[a].0 || lo[a] > bounds[a].1 {
                            miss = true;
                        }
                        continue;
                    }
                    let (mut ta, mut tb) =
                        ((bounds[a].0 - lo[a]) / ld[a], (bounds[a].1 - lo[a]) / ld[a]);
                    if ta > tb {
                        std::mem::swap(&mut ta, &mut tb);
                    }
                    if ta > t0 {
                        t0 = ta;
                        axis = a;
                    }
                    t1 = t1.min(tb);
                }
                if miss || t0 > t1 || t0 <= 0.0 || t0 >= best_t {
                    continue;
                }
                best_t = t0;
                let z = lo[2] + t0 * ld[2];
                let level = ((z - 1e-6) / BLOCK_MM)
                    .floor()
                    .clamp(0.0, (s.colors.len() - 1) as f64);
                let (top_rgb, side_rgb) = cols[level as usize];
                rgb = if axis == 2 { top_rgb } else { side_rgb };
            }
            let i = (v * w + u) as usize;
            for ch in 0..3 {
                let noise = rng.range(-4.0, 4.0);
                frame.rgb[i * 3 + ch] = (f64::from(rgb[ch]) + noise).clamp(0.0, 255.0) as u8;
            }
            // Camera depth along the optical axis (the ray was scaled per mm of it).
            frame.depth_raw[i] = m_to_raw_depth(best_t / 1000.0);
        }
    }
    frame
}

/// A scene of 4 to 9 stacks (1 to 4 high) that do not touch, inside the arm's reach.
fn scene(rng: &mut Rng) -> Vec<Stack> {
    let n = 4 + (rng.next() % 6) as usize;
    let mut stacks: Vec<Stack> = Vec::new();
    while stacks.len() < n {
        let r = rng.range(90.0, 280.0);
        let a = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
        let (x, y) = (r * a.cos(), r * a.sin());
        if stacks.iter().any(|s| (s.x_mm - x).hypot(s.y_mm - y) < 75.0) {
            continue;
        }
        let height = 1 + match rng.next() % 10 {
            0..=5 => 0,
            6 | 7 => 1,
            8 => 2,
            _ => 3,
        };
        let colors = (0..height)
            .map(|_| BlockColour::ALL[(rng.next() % 8) as usize])
            .collect();
        stacks.push(Stack::blocks(x, y, rng.range(-0.78, 0.78), colors));
    }
    stacks
}

fn quarter_diff_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).to_degrees().rem_euclid(90.0);
    d.min(90.0 - d)
}

#[test]
fn synthetic_scenes_are_detected_to_3_mm_and_3_degrees() {
    let (calib, _, det) = setup();
    let mut rng = Rng(20_240_601);
    let (mut worst_xy, mut worst_yaw, mut blocks) = (0.0f64, 0.0f64, 0usize);
    for scene_no in 0..24 {
        let stacks = scene(&mut rng);
        let frame = render(&calib, &stacks, &mut rng);
        let found: Vec<Detection> = det.detect(&frame).unwrap();
        if found.len() != stacks.len() {
            let out = std::env::temp_dir().join(format!("armlab-synthetic-{scene_no}.png"));
            armlab::vision::overlay::write_overlay(&frame, &found, &out).unwrap();
            let brief: Vec<_> = found
                .iter()
                .map(|d| (d.color, d.level, d.world_mm.map(|v| v.round())))
                .collect();
            panic!(
                "scene {scene_no}: {} stacks, {} found (overlay {}):\n{stacks:?}\n{brief:?}",
                stacks.len(),
                found.len(),
                out.display()
            );
        }
        for s in &stacks {
            let d = found
                .iter()
                .min_by(|a, b| {
                    let da = (a.world_mm[0] - s.x_mm).hypot(a.world_mm[1] - s.y_mm);
                    let db = (b.world_mm[0] - s.x_mm).hypot(b.world_mm[1] - s.y_mm);
                    da.total_cmp(&db)
                })
                .unwrap();
            let top = *s.colors.last().unwrap();
            let xy = (d.world_mm[0] - s.x_mm).hypot(d.world_mm[1] - s.y_mm);
            let yaw = quarter_diff_deg(d.yaw_rad, s.yaw_rad);
            let ctx = format!("scene {scene_no}, stack {s:?}, detection {d:?}");
            assert_eq!(d.color, top, "{ctx}");
            assert_eq!(usize::from(d.level), s.colors.len(), "{ctx}");
            assert!(xy <= 3.0, "x-y error {xy:.2} mm: {ctx}");
            assert!(yaw <= 3.0, "yaw error {yaw:.2} deg: {ctx}");
            let z = BLOCK_MM * s.colors.len() as f64;
            assert!((d.world_mm[2] - z).abs() <= 6.0, "top z: {ctx}");
            worst_xy = worst_xy.max(xy);
            worst_yaw = worst_yaw.max(yaw);
            blocks += 1;
        }
    }
    println!(
        "synthetic: {blocks} top blocks in 24 scenes, worst x-y error {worst_xy:.2} mm, worst yaw error {worst_yaw:.2} deg"
    );
}

fn setup() -> (CameraCalibration, ColorsConfig, Detector) {
    let calib = calibration();
    let colors = ColorsConfig::load_from_dir(std::path::Path::new("calibration")).unwrap();
    let region = BoardRegion::from_params(&colors.board);
    let det = Detector::new(&calib, &colors, &region, 640, 480).unwrap();
    (calib, colors, det)
}

#[test]
fn the_arm_and_what_it_holds_are_not_blocks() {
    let (calib, _, det) = setup();
    // An arm reaching out along +x from the base, 120 mm up, holding a red block at its end,
    // and two blocks on the board.
    let mut arm = Stack::blocks(90.0, 0.0, 0.0, vec![BlockColour::Black]);
    arm.half_mm = [110.0, 22.0];
    arm.block_h_mm = 120.0;
    let held = Stack::blocks(190.0, 0.0, 0.0, vec![BlockColour::Red; 4]);
    let blocks = vec![
        Stack::blocks(-150.0, 120.0, 0.2, vec![BlockColour::Green]),
        Stack::blocks(
            60.0,
            -200.0,
            -0.3,
            vec![BlockColour::Blue, BlockColour::Yellow],
        ),
    ];
    let mut scene = blocks.clone();
    scene.push(arm);
    scene.push(held);
    let found = det.detect(&render(&calib, &scene, &mut Rng(3))).unwrap();
    let got: Vec<(BlockColour, u8)> = found.iter().map(|d| (d.color, d.level)).collect();
    assert_eq!(
        got,
        vec![(BlockColour::Yellow, 2), (BlockColour::Green, 1)],
        "{found:?}"
    );
}

#[test]
fn touching_blocks_of_two_colours_are_two_blocks() {
    let (calib, _, det) = setup();
    let scene = vec![
        Stack::blocks(120.0, 80.0, 0.0, vec![BlockColour::Orange]),
        Stack::blocks(158.5, 80.0, 0.0, vec![BlockColour::Violet]),
    ];
    let found = det.detect(&render(&calib, &scene, &mut Rng(4))).unwrap();
    assert_eq!(found.len(), 2, "{found:?}");
    for (d, s) in found.iter().zip(&scene) {
        assert_eq!(d.color, s.colors[0]);
        let err = (d.world_mm[0] - s.x_mm).hypot(d.world_mm[1] - s.y_mm);
        assert!(err < 4.0, "{err} mm: {d:?}");
    }
}

#[test]
fn a_block_of_no_known_colour_is_still_found_with_low_confidence() {
    let (calib, _, det) = setup();
    // Pale cyan-grey: inside no colour's thresholds.
    let mut odd = Stack::blocks(-100.0, -150.0, 0.4, vec![BlockColour::Green]);
    odd.hsv = Some([90, 30, 150]);
    let scene = vec![
        odd,
        Stack::blocks(150.0, 150.0, 0.0, vec![BlockColour::Pink]),
    ];
    let found = det.detect(&render(&calib, &scene, &mut Rng(5))).unwrap();
    assert_eq!(found.len(), 2, "{found:?}");
    let guess = found
        .iter()
        .find(|d| d.found_by == FoundBy::Depth)
        .expect("the odd block, found by depth alone");
    assert!((guess.world_mm[0] + 100.0).abs() < 5.0 && (guess.world_mm[1] + 150.0).abs() < 5.0);
    assert!(guess.confidence < 0.5, "{guess:?}");
    let pink = found.iter().find(|d| d.color == BlockColour::Pink).unwrap();
    assert_eq!(pink.found_by, FoundBy::DepthAndColor);
    assert!(pink.confidence > 0.7, "{pink:?}");
}

#[test]
fn without_depth_the_paper_detector_finds_blocks_by_colour() {
    // An RGB-only camera: no depth reading anywhere.
    let (calib, _, det) = setup();
    let scene = vec![
        Stack::blocks(-120.0, 100.0, 0.3, vec![BlockColour::Red]),
        Stack::blocks(140.0, -90.0, -0.2, vec![BlockColour::Blue]),
        Stack::blocks(100.0, 170.0, 0.0, vec![BlockColour::Yellow]),
    ];
    let mut frame = render(&calib, &scene, &mut Rng(6));
    frame.depth_raw.iter_mut().for_each(|d| *d = 0);
    let found = det.detect(&frame).unwrap();
    assert_eq!(found.len(), 3, "{found:?}");
    for s in &scene {
        let d = found.iter().find(|d| d.color == s.colors[0]).unwrap();
        assert_eq!((d.found_by, d.level), (FoundBy::Color, 1));
        let err = (d.world_mm[0] - s.x_mm).hypot(d.world_mm[1] - s.y_mm);
        assert!(err < 6.0, "{err} mm: {d:?}");
    }
}

#[test]
fn frames_that_do_not_fit_the_detector_are_errors() {
    let (_, _, det) = setup();
    let err = det.detect(&Frame::blank(320, 240)).unwrap_err();
    assert!(err.to_string().contains("640x480"), "{err}");
    let mut short = Frame::blank(640, 480);
    short.depth_raw.truncate(100);
    let err = det.detect(&short).unwrap_err();
    assert!(err.to_string().contains("depth values"), "{err}");
    // An empty board is no blocks.
    let calib = calibration();
    let empty = render(&calib, &[], &mut Rng(1));
    assert!(det.detect(&empty).unwrap().is_empty());
}
