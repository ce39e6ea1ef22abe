//! Flags mean the same everywhere: `--port` and `--baud` (before or after the subcommand) and
//! the config file's `port` choose the bus `scan` scans, and the commands that run on the
//! simulator only refuse `--port` with a message that says where a real arm is driven.

#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A running `armlab sim-bus`, stopped when dropped (a failed assertion must not leave it
/// running: it would hold the test's output open).
struct SimBus(Child);

impl Drop for SimBus {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `armlab sim-bus` serving the simulated arm at `link` with `extra` flags (faults).
fn sim_bus(link: &Path, extra: &[&str]) -> SimBus {
    let child = SimBus(
        Command::new(env!("CARGO_BIN_EXE_armlab"))
            .args(["sim-bus", "--link"])
            .arg(link)
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let start = Instant::now();
    while !link.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "sim-bus did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// `armlab ARGS` with the config directory `config_home` (no user config unless put there).
fn armlab(args: &[&str], config_home: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armlab"))
        .args(args)
        .env("XDG_CONFIG_HOME", config_home)
        .output()
        .unwrap()
}

/// The IDs a `scan --json` found.
fn ids_found(o: &Output) -> Vec<u64> {
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "{e}: {}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    });
    rows.as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_u64().unwrap())
        .collect()
}

#[test]
fn scan_scans_the_port_given_before_or_after_it_or_in_the_config_file() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("bus");
    // Servo 3 is silent on the served bus: a scan of the built-in simulator finds it. (IDs 1-4
    // speak Protocol 1.0; the gripper's XL-320 speaks 2.0.)
    let _srv = sim_bus(&link, &["--mute", "3"]);
    let port = link.to_str().unwrap();
    let no_config = dir.path().join("empty");
    let scan = ["scan", "--to", "8", "--protocol", "1", "--json"];
    let simulated = armlab(&scan, &no_config);
    assert_eq!(ids_found(&simulated), vec![1, 2, 3, 4]);
    assert!(
        String::from_utf8_lossy(&simulated.stderr).contains("built-in simulated arm"),
        "{}",
        String::from_utf8_lossy(&simulated.stderr)
    );
    let before = armlab(&[&["--port", port][..], &scan[..]].concat(), &no_config);
    let after = armlab(&[&scan[..], &["--port", port][..]].concat(), &no_config);
    for o in [&before, &after] {
        assert_eq!(ids_found(o), vec![1, 2, 4]);
        let said = String::from_utf8_lossy(&o.stderr);
        assert!(
            said.contains(&format!("scanning {port} at 1000000 baud")),
            "{said}"
        );
    }
    // The config file's port, as the console would take it.
    let config_home = dir.path().join("config");
    std::fs::create_dir_all(config_home.join("armlab")).unwrap();
    std::fs::write(
        config_home.join("armlab/config.toml"),
        format!("port = \"{port}\"\n"),
    )
    .unwrap();
    let from_config = armlab(&scan, &config_home);
    assert_eq!(ids_found(&from_config), vec![1, 2, 4]);
}

#[test]
fn the_simulator_only_commands_refuse_a_port_and_say_where_a_real_arm_is_driven() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("taught.toml");
    std::fs::write(&path, "").unwrap();
    let taught = path.to_str().unwrap();
    for args in [
        &["task", "1", "--headless", "--port", "/dev/ttyUSB0"][..],
        &["--port", "/dev/ttyUSB0", "accuracy", "--headless"][..],
        &["repeat", taught, "--port", "/dev/ttyUSB0"][..],
    ] {
        let o = armlab(args, dir.path());
        let said = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {said}");
        assert!(said.contains("runs on the simulator only"), "{said}");
        assert!(said.contains("armlab --port /dev/ttyUSB0"), "{said}");
        assert!(
            o.stdout.is_empty(),
            "nothing run: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
}
