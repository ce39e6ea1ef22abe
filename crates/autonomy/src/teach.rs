//! Teach and repeat: waypoints recorded from the arm (the joint vector and the grip state),
//! named and saved as TOML, replayed with smooth joint trajectories (zero velocity at every
//! waypoint) slowly or fast, once or in a loop, with the executed path logged (time, joints,
//! tip) to CSV for plotting taught against executed.

use armlab_core::config::{ConfigError, atomic_write, load_toml, parse_toml};
use armlab_kinematics::{JOINT_COUNT, JointTrajectory, JointVector, Kinematics, Profile};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Grip state at a waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GripState {
    /// Fingers open.
    Open,
    /// Fingers closed.
    Closed,
}

/// One taught waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Base, shoulder, elbow, wrist, roll in degrees.
    pub joints_deg: [f64; 5],
    /// Grip at this waypoint.
    pub grip: GripState,
    /// Seconds to stay at the waypoint once there.
    #[serde(default)]
    pub dwell_s: f64,
}

/// A named path of waypoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaughtPath {
    /// Name.
    pub name: String,
    /// Waypoints in order.
    pub waypoints: Vec<Waypoint>,
}

/// How fast to replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ReplaySpeed {
    /// A quarter of the servos' no-load speed.
    Slow,
    /// Full speed.
    Fast,
}

impl ReplaySpeed {
    /// Fraction of no-load speed.
    pub fn scale(self) -> f64 {
        match self {
            ReplaySpeed::Slow => 0.25,
            ReplaySpeed::Fast => 1.0,
        }
    }
}

impl Waypoint {
    /// A waypoint from a joint vector (radians) and grip state.
    pub fn from_joints(q: &JointVector, grip: GripState) -> Self {
        Waypoint {
            joints_deg: std::array::from_fn(|i| (q[i].to_degrees() * 1000.0).round() / 1000.0),
            grip,
            dwell_s: 0.0,
        }
    }

    /// The joint vector (radians) with the grip angle for its state.
    pub fn joints_rad(&self, grip_open_rad: f64, grip_closed_rad: f64) -> JointVector {
        let mut q = [0.0; JOINT_COUNT];
        for (i, d) in self.joints_deg.iter().enumerate() {
            q[i] = d.to_radians();
        }
        q[5] = match self.grip {
            GripState::Open => grip_open_rad,
            GripState::Closed => grip_closed_rad,
        };
        q
    }
}

impl TaughtPath {
    /// Parses a path file's text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let p: TaughtPath = parse_toml(text, path)?;
        p.validate(path)?;
        Ok(p)
    }

    /// Loads a path file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let p: TaughtPath = load_toml(path)?;
        p.validate(path)?;
        Ok(p)
    }

    fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        if self.waypoints.is_empty() {
            return Err(ConfigError::Invalid {
                path: path.to_path_buf(),
                key: "waypoints".into(),
                problem: "is empty; record at least one waypoint".into(),
            });
        }
        for (i, w) in self.waypoints.iter().enumerate() {
            if w.joints_deg.iter().any(|v| !v.is_finite())
                || !(w.dwell_s.is_finite() && w.dwell_s >= 0.0)
            {
                return Err(ConfigError::Invalid {
                    path: path.to_path_buf(),
                    key: format!("waypoints[{i}]"),
                    problem: "has a value that is not a finite number (or a negative dwell)".into(),
                });
            }
        }
        Ok(())
    }

    /// The path as TOML.
    pub fn to_toml(&self) -> String {
        let mut out = format!(
            "# A taught path for armlab: joint angles in degrees (base, shoulder, elbow, wrist,\n# roll), the grip at each waypoint, and how long to stay there.\nname = {:?}\n",
            self.name
        );
        for w in &self.waypoints {
            let j: Vec<String> = w.joints_deg.iter().map(|v| format!("{v}")).collect();
            let _ = write!(
                out,
                "\n[[waypoints]]\njoints_deg = [{}]\ngrip = \"{}\"\ndwell_s = {}\n",
                j.join(", "),
                match w.grip {
                    GripState::Open => "open",
                    GripState::Closed => "closed",
                },
                w.dwell_s
            );
        }
        out
    }

    /// Saves atomically.
    pub fn save(&self, path: &Path) -> Result<(), ConfigError> {
        atomic_write(path, self.to_toml().as_bytes())
    }
}

/// A replay: one rest-to-rest quintic per leg, from where the arm is through every waypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    legs: Vec<(JointTrajectory, f64)>,
    duration_s: f64,
}

impl Replay {
    /// Plans a replay of `path` from the arm's joints `from`, `loops` times (at least once),
    /// at `speed`, every joint held to `speed`'s share of its no-load speed.
    pub fn new(
        path: &TaughtPath,
        from: &JointVector,
        max_speed_rad_s: &JointVector,
        speed: ReplaySpeed,
        loops: u32,
        grip_rad: (f64, f64),
    ) -> Self {
        let speeds = max_speed_rad_s.map(|v| v * speed.scale());
        let mut legs = Vec::new();
        let mut at = *from;
        let mut t = 0.0;
        for _ in 0..loops.max(1) {
            for w in &path.waypoints {
                let to = w.joints_rad(grip_rad.0, grip_rad.1);
                let traj = JointTrajectory::rest_to_rest(Profile::Quintic, &at, &to, &speeds, 0.1);
                let d = traj.duration_s;
                legs.push((traj, w.dwell_s));
                t += d + w.dwell_s;
                at = to;
            }
        }
        Replay {
            legs,
            duration_s: t,
        }
    }

    /// Total duration, seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The joints and velocities `t_s` into the replay.
    pub fn sample(&self, t_s: f64) -> (JointVector, JointVector) {
        let mut t = t_s.max(0.0);
        for (traj, dwell) in &self.legs {
            if t <= traj.duration_s + dwell {
                let s = traj.sample(t);
                return (s.position_rad, s.velocity_rad_s);
            }
            t -= traj.duration_s + dwell;
        }
        let last = self
            .legs
            .last()
            .map(|(tr, _)| tr.sample(tr.duration_s).position_rad);
        (last.unwrap_or([0.0; JOINT_COUNT]), [0.0; JOINT_COUNT])
    }
}

/// One row of the executed-path log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathSample {
    /// Time since the start, seconds.
    pub time_s: f64,
    /// Commanded joints, radians.
    pub commanded_rad: JointVector,
    /// Joints as the servos report them, radians.
    pub present_rad: JointVector,
    /// Tip by FK of the present joints, mm.
    pub tip_mm: [f64; 3],
}

/// The executed path as CSV (degrees and millimetres).
pub fn path_csv(samples: &[PathSample]) -> String {
    let mut out = String::from(
        "time_s,cmd_base_deg,cmd_shoulder_deg,cmd_elbow_deg,cmd_wrist_deg,cmd_roll_deg,cmd_grip_deg,base_deg,shoulder_deg,elbow_deg,wrist_deg,roll_deg,grip_deg,tip_x_mm,tip_y_mm,tip_z_mm\n",
    );
    for s in samples {
        let _ = write!(out, "{:.3}", s.time_s);
        for v in s.commanded_rad.iter().chain(s.present_rad.iter()) {
            let _ = write!(out, ",{:.3}", v.to_degrees());
        }
        let _ = writeln!(
            out,
            ",{:.2},{:.2},{:.2}",
            s.tip_mm[0], s.tip_mm[1], s.tip_mm[2]
        );
    }
    out
}

/// A sample for the log from joints.
pub fn sample_of(
    kin: &Kinematics,
    time_s: f64,
    commanded: &JointVector,
    present: &JointVector,
) -> PathSample {
    let p = kin.forward(present);
    PathSample {
        time_s,
        commanded_rad: *commanded,
        present_rad: *present,
        tip_mm: [p.x_mm, p.y_mm, p.z_mm],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_core::config::ArmConfig;

    fn path() -> TaughtPath {
        TaughtPath {
            name: "square".into(),
            waypoints: vec![
                Waypoint {
                    joints_deg: [10.0, -30.0, -40.0, -20.0, 0.0],
                    grip: GripState::Open,
                    dwell_s: 0.0,
                },
                Waypoint {
                    joints_deg: [-20.0, -50.0, -30.0, -10.0, 15.0],
                    grip: GripState::Closed,
                    dwell_s: 0.5,
                },
                Waypoint {
                    joints_deg: [0.0, 0.0, 0.0, 0.0, 0.0],
                    grip: GripState::Open,
                    dwell_s: 0.0,
                },
            ],
        }
    }

    #[test]
    fn paths_round_trip_through_toml_and_bad_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("p.toml");
        path().save(&f).unwrap();
        assert_eq!(TaughtPath::load(&f).unwrap(), path());
        let e =
            TaughtPath::parse("name = \"x\"\nwaypoints = []\n", Path::new("p.toml")).unwrap_err();
        assert!(e.to_string().contains("waypoints"), "{e}");
        let e = TaughtPath::parse(
            "name = \"x\"\n[[waypoints]]\njoints_deg = [1, 2, 3]\ngrip = \"open\"\n",
            Path::new("p.toml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("p.toml"), "{e}");
    }

    #[test]
    fn a_replay_stops_at_every_waypoint_and_fast_beats_slow() {
        let cfg = ArmConfig::builtin();
        let v = cfg.max_speed_rad_s();
        let g = (
            cfg.gripper.open_deg.to_radians(),
            cfg.gripper.closed_deg.to_radians(),
        );
        let fast = Replay::new(&path(), &[0.0; 6], &v, ReplaySpeed::Fast, 2, g);
        let slow = Replay::new(&path(), &[0.0; 6], &v, ReplaySpeed::Slow, 1, g);
        let once = Replay::new(&path(), &[0.0; 6], &v, ReplaySpeed::Fast, 1, g);
        // Motion time (without the half-second dwell) scales with the speed: four times.
        let ratio = (slow.duration_s() - 0.5) / (once.duration_s() - 0.5);
        assert!((ratio - 4.0).abs() < 0.3, "slow/fast motion time {ratio}");
        assert!((fast.duration_s() - 2.0 * once.duration_s()).abs() < 1.0);
        // At the end of each leg the arm is at the waypoint and at rest.
        let mut t = 0.0;
        for (traj, dwell) in &fast.legs {
            t += traj.duration_s;
            let (q, qd) = fast.sample(t);
            let end = traj.sample(traj.duration_s).position_rad;
            for i in 0..6 {
                assert!((q[i] - end[i]).abs() < 1e-9);
                assert!(qd[i].abs() < 1e-9);
            }
            t += dwell;
        }
        assert_eq!(fast.legs.len(), 6);
    }
}
