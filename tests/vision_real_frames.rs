//! The detector on the real Kinect frames (ROB 550, `../shared/data/kinect` or
//! `$ARMLAB_REAL_FRAMES`) with the shipped calibration: ex0 gives exactly its eight blocks;
//! ex1 and ex2 are scored against the hand labels in `tests/labels/` (precision and recall of
//! the top blocks' colours, printed). These frames were taken without the arm, so the base
//! exclusion is off (blocks sit where the base would be). When the frames are absent the
//! tests say so and pass.

#![allow(clippy::unwrap_used)]

use armlab::vision::source::read_pair;
use armlab::vision::{
    BlockColour, BoardRegion, CameraCalibration, ColorsConfig, Detection, Detector, Frame,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

fn frames_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("ARMLAB_REAL_FRAMES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/kinect"));
    if dir.join("ex0_rgb.png").is_file() {
        Some(dir)
    } else {
        println!(
            "SKIPPED: the real Kinect frames are not at {} (set ARMLAB_REAL_FRAMES)",
            dir.display()
        );
        None
    }
}

fn frame(dir: &Path, name: &str) -> Frame {
    read_pair(
        &dir.join(format!("{name}_rgb.png")),
        &dir.join(format!("{name}_depth16.png")),
        0.0,
    )
    .unwrap()
}

fn detector() -> Detector {
    let cal_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration");
    let calib = CameraCalibration::load_from_dir(&cal_dir).unwrap();
    let colors = ColorsConfig::load_from_dir(&cal_dir).unwrap();
    let mut region = BoardRegion::from_params(&colors.board);
    // No arm in these frames.
    region.base.radius_mm = 0.0;
    Detector::new(&calib, &colors, &region, 640, 480).unwrap()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Labels {
    #[allow(dead_code)]
    note: String,
    #[allow(dead_code)]
    frame: String,
    block: Vec<Label>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Label {
    color: BlockColour,
    pixel: [f64; 2],
    level: u8,
}

fn labels(name: &str) -> Vec<Label> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/labels/{name}.toml"));
    let l: Labels = toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    l.block
}

/// How far (pixels) a detection may be from a label's centre to be that block.
const MATCH_PX: f64 = 15.0;

/// Score of detections against labels.
#[derive(Debug)]
struct Score {
    true_pos: usize,
    detections: usize,
    labels: usize,
    level_right: usize,
    matched: usize,
}

impl Score {
    fn precision(&self) -> f64 {
        self.true_pos as f64 / self.detections.max(1) as f64
    }
    fn recall(&self) -> f64 {
        self.true_pos as f64 / self.labels.max(1) as f64
    }
}

/// Greedy matching by pixel distance, closest pairs first; a match with the right colour is
/// a true positive.
fn score(found: &[Detection], labels: &[Label]) -> Score {
    let mut pairs = Vec::new();
    for (i, d) in found.iter().enumerate() {
        for (j, l) in labels.iter().enumerate() {
            let dist = (d.pixel[0] - l.pixel[0]).hypot(d.pixel[1] - l.pixel[1]);
            if dist <= MATCH_PX {
                pairs.push((dist, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_d, mut used_l) = (vec![false; found.len()], vec![false; labels.len()]);
    let (mut true_pos, mut level_right, mut matched) = (0, 0, 0);
    for (_, i, j) in pairs {
        if used_d[i] || used_l[j] {
            continue;
        }
        used_d[i] = true;
        used_l[j] = true;
        matched += 1;
        if found[i].color == labels[j].color {
            true_pos += 1;
        }
        if found[i].level == labels[j].level {
            level_right += 1;
        }
    }
    Score {
        true_pos,
        detections: found.len(),
        labels: labels.len(),
        level_right,
        matched,
    }
}

/// World positions the calibration gives must be plausible: on the board, the top face
/// about one block per level above it.
fn assert_plausible(found: &[Detection]) {
    for d in found {
        assert!(
            d.world_mm[0].abs() < 304.0 && d.world_mm[1].abs() < 301.5,
            "off the board: {d:?}"
        );
        let expected = 38.0 * f64::from(d.level);
        assert!(
            (d.world_mm[2] - expected).abs() < 10.0 + 2.0 * f64::from(d.level),
            "top z {} for level {}",
            d.world_mm[2],
            d.level
        );
        assert!(d.confidence > 0.0 && d.confidence <= 1.0);
    }
}

#[test]
fn ex0_gives_exactly_its_eight_blocks() {
    let Some(dir) = frames_dir() else { return };
    let found = detector().detect(&frame(&dir, "ex0")).unwrap();
    let colours: Vec<BlockColour> = found.iter().map(|d| d.color).collect();
    assert_eq!(colours, BlockColour::ALL.to_vec(), "{found:?}");
    let s = score(&found, &labels("ex0"));
    assert_eq!((s.true_pos, s.detections, s.labels), (8, 8, 8), "{s:?}");
    assert!(found.iter().all(|d| d.level == 1));
    assert_plausible(&found);
}

fn report(name: &str) -> Score {
    let dir = frames_dir().unwrap();
    let det = detector();
    let f = frame(&dir, name);
    let found = det.detect(&f).unwrap();
    let s = score(&found, &labels(name));
    println!(
        "{name}: {} labels, {} detections, {} matched, {} right colour: precision {:.1} %, recall {:.1} %, levels right {}/{}",
        s.labels,
        s.detections,
        s.matched,
        s.true_pos,
        100.0 * s.precision(),
        100.0 * s.recall(),
        s.level_right,
        s.matched
    );
    let paper = score(&det.detect_color_only(&f).unwrap(), &labels(name));
    println!(
        "{name} with the paper's colour-only detector: {} detections, precision {:.1} %, recall {:.1} %",
        paper.detections,
        100.0 * paper.precision(),
        100.0 * paper.recall()
    );
    assert_plausible(&found);
    s
}

#[test]
fn ex1_stacks_precision_and_recall_above_95_percent() {
    if frames_dir().is_none() {
        return;
    }
    let s = report("ex1");
    assert!(s.precision() >= 0.95 && s.recall() >= 0.95, "{s:?}");
    assert_eq!(s.level_right, s.labels, "every stack height: {s:?}");
}

#[test]
fn ex2_single_blocks_precision_and_recall_above_95_percent() {
    if frames_dir().is_none() {
        return;
    }
    let s = report("ex2");
    assert!(s.precision() >= 0.95 && s.recall() >= 0.95, "{s:?}");
    assert_eq!(s.level_right, s.matched, "all on the board: {s:?}");
}

#[test]
fn the_arm_base_exclusion_drops_blocks_at_the_centre() {
    let Some(dir) = frames_dir() else { return };
    // With the shipped region (the arm's base at the board centre) the two ex2 blocks that
    // stand where the base would be are not reported; nothing else changes.
    let cal_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration");
    let calib = CameraCalibration::load_from_dir(&cal_dir).unwrap();
    let colors = ColorsConfig::load_from_dir(&cal_dir).unwrap();
    let region = BoardRegion::from_params(&colors.board);
    let with_arm = Detector::new(&calib, &colors, &region, 640, 480)
        .unwrap()
        .detect(&frame(&dir, "ex2"))
        .unwrap();
    let without = detector().detect(&frame(&dir, "ex2")).unwrap();
    assert!(with_arm.len() < without.len());
    for d in &with_arm {
        assert!(d.world_mm[0].hypot(d.world_mm[1]) >= colors.board.base_exclusion_radius_mm);
    }
}
