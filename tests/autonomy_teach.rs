//! Teach and repeat on the simulator: a path taught through the target holes (as an operator
//! would, by jogging above each hole, down into it and up again) is saved, loaded, replayed
//! slowly and fast, logged to CSV, and the referee finds every hole entered without the rim
//! being touched.

#![allow(clippy::unwrap_used)]

use armlab::autonomy::teach::{GripState, ReplaySpeed, TaughtPath, Waypoint, path_csv};
use armlab::config::ArmConfig;
use armlab::kinematics::{Elbow, Target};
use armlab::rig::headless::HeadlessSetup;
use armlab::rig::repeat::run_repeat;
use armlab::sim::{LayoutRules, TaskId, generate};
use std::path::PathBuf;

fn setup() -> HeadlessSetup {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("calibration");
    HeadlessSetup::load(&ArmConfig::builtin(), &dir).unwrap()
}

/// What an operator teaches: above each hole, the closed fingertips down into it (half its
/// depth), back up. The tool tip is 15 mm short of the fingertips.
fn taught_through_holes(seed: u64) -> TaughtPath {
    let layout = generate(TaskId::Teach, seed, &LayoutRules::default()).unwrap();
    let kin = ArmConfig::builtin().kinematics();
    let mut waypoints = Vec::new();
    let mut q = [0.0; 6];
    for h in &layout.holes {
        for z in [55.0, 15.0 - h.depth_mm / 2.0, 55.0] {
            let s = kin
                .inverse_any_pitch(
                    Target {
                        x_mm: h.x_mm,
                        y_mm: h.y_mm,
                        z_mm: z,
                    },
                    Elbow::Up,
                    &q,
                )
                .unwrap();
            q = s.with_rest(&q);
            waypoints.push(Waypoint::from_joints(&q, GripState::Closed));
        }
    }
    TaughtPath {
        name: format!("holes of seed {seed}"),
        waypoints,
    }
}

#[test]
fn a_taught_path_through_the_holes_is_replayed_slow_and_fast_and_judged() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("holes.toml");
    taught_through_holes(3).save(&file).unwrap();
    let path = TaughtPath::load(&file).unwrap();
    assert_eq!(path.waypoints.len(), 15);
    let s = setup();
    let slow = run_repeat(&s, &path, ReplaySpeed::Slow, 1, 3).unwrap();
    let fast = run_repeat(&s, &path, ReplaySpeed::Fast, 2, 3).unwrap();
    for (name, out) in [("slow", &slow), ("fast", &fast)] {
        let r = &out.report;
        println!("{name}: {r}");
        assert!(r.success, "{name}: {r}");
        assert!(
            r.hole_passes.iter().all(|p| p.distance_to_centre_mm < 3.0),
            "{name}: {:?}",
            r.hole_passes
        );
        assert!(
            r.hole_passes.iter().all(|p| p.deepest_z_mm < -3.0),
            "{name}: {:?}",
            r.hole_passes
        );
        assert!(r.hole_passes.iter().all(|p| !p.rim_touched));
    }
    assert_eq!(
        fast.report.hole_passes.len(),
        10,
        "two loops pass every hole twice"
    );
    // Fast (two loops) is still quicker than slow (one).
    assert!(
        fast.report.sim_s < slow.report.sim_s,
        "{} vs {}",
        fast.report.sim_s,
        slow.report.sim_s
    );
    // The log has one row per tick with the tip where FK puts it.
    let csv = path_csv(&slow.samples);
    assert!(csv.starts_with("time_s,cmd_base_deg"));
    assert_eq!(csv.lines().count(), slow.samples.len() + 1);
}

#[test]
fn repeat_command_reports_and_writes_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("holes.toml");
    taught_through_holes(5).save(&file).unwrap();
    let csv = dir.path().join("executed.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["repeat"])
        .arg(&file)
        .args([
            "--headless",
            "--speed",
            "fast",
            "--seed",
            "5",
            "--json",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["success"], true);
    assert_eq!(v["hole_passes"].as_array().unwrap().len(), 5);
    assert!(std::fs::read_to_string(&csv).unwrap().lines().count() > 100);
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(["repeat", "/nonexistent/path.toml", "--headless"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent/path.toml"));
}
