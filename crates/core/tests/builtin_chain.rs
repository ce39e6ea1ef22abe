//! Forward kinematics of the shipped `arm.toml`'s DH chain (ARM.md's geometry): the
//! kinematics crate knows no configuration file, so the builtin arm's chain is checked here.

use armlab_core::config::ArmConfig;
use armlab_kinematics::DhChain;

use std::f64::consts::FRAC_PI_2;

fn chain() -> DhChain {
    ArmConfig::builtin().chain()
}

#[test]
fn all_zero_points_straight_up() {
    let p = chain().forward(&[0.0; 6]);
    assert!(p.x_mm.abs() < 1e-9 && p.y_mm.abs() < 1e-9);
    assert!((p.z_mm - (120.0 + 100.0 + 100.0 + 155.0)).abs() < 1e-9);
    assert!((p.pitch_rad + FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn shoulder_and_wrist_fold_the_tool_down() {
    // Shoulder -90 lays the upper arm and forearm along +x; wrist -90 points the tool down.
    let q = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.3, 0.0];
    let p = chain().forward(&q);
    assert!((p.x_mm - 200.0).abs() < 1e-9, "{p:?}");
    assert!((p.z_mm - (120.0 - 155.0)).abs() < 1e-9, "{p:?}");
    assert!((p.pitch_rad - FRAC_PI_2).abs() < 1e-12, "{p:?}");
    assert_eq!(p.roll_rad, 0.3);
}

#[test]
fn base_rotates_about_z() {
    let q = [FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0, 0.0];
    let p = chain().forward(&q);
    assert!(
        p.x_mm.abs() < 1e-9 && (p.y_mm - 355.0).abs() < 1e-9,
        "{p:?}"
    );
    assert!(p.pitch_rad.abs() < 1e-12);
}
