#![allow(clippy::unwrap_used, missing_docs)]
//! Tasks seen through the simulated camera and the detector, as `armlab task N --headless`
//! runs them.

use armlab::autonomy::headless::{HeadlessRun, HeadlessSetup, run_headless};
use armlab::config::ArmConfig;
use armlab::sim::TaskId;
use armlab::sim::bus::SimFaults;
use std::path::PathBuf;

fn setup() -> HeadlessSetup {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("calibration");
    HeadlessSetup::load(&ArmConfig::builtin(), &dir).unwrap()
}

/// Task 2, seed 6: the green block stands 79 mm from the base, where the arm standing up at
/// the look pose hides it from the camera; the task looks again with the arm leaning aside,
/// finds it and succeeds.
#[test]
fn a_block_the_arm_hides_is_found_by_looking_again_leaning_aside() {
    let run = HeadlessRun {
        task: TaskId::PickStack,
        seed: 6,
        faults: SimFaults::default(),
        extra_camera_noise: 0.0,
        blackout: false,
        max_sim_s: 120.0,
    };
    let mut log = Vec::new();
    let o = run_headless(&setup(), &run, |t| log.push(t.to_string())).unwrap();
    assert!(
        log.iter()
            .any(|t| t.contains("green block is not seen: looking again")),
        "{log:#?}"
    );
    assert!(o.report.success, "{}\n{log:#?}", o.report);
}

/// `armlab task 1 --headless` with 1 % of the servos' reply bytes corrupted and a noisier
/// camera: the task still succeeds, and the report says what the faults did to the bus.
#[test]
fn task_1_rides_out_bus_faults_and_camera_noise_and_reports_them() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_armlab"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["task", "1", "--headless", "--seed", "2"])
        .args(["--fault-rate", "0.01", "--camera-noise", "4"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("SUCCESS"), "{stdout}");
    let bus = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("bus:"))
        .unwrap_or_else(|| panic!("no bus line: {stdout}"));
    let count = |what: &str| -> u64 {
        let words: Vec<&str> = bus.split([':', ',']).map(str::trim).collect();
        words
            .iter()
            .find_map(|w| w.strip_suffix(what).map(|n| n.trim().parse().unwrap()))
            .unwrap_or_else(|| panic!("no {what} in {bus}"))
    };
    assert!(count("bad replies") > 100, "{bus}");
    assert!(count("retries") > 100, "{bus}");
}
