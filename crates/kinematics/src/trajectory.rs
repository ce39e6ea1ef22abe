//! Joint-space trajectories: cubic (paper eqs. 21-23) and quintic polynomials, one per
//! joint, sharing one duration so every joint arrives at once.

use super::joint::{JOINT_COUNT, JointVector};
use serde::{Deserialize, Serialize};

/// Polynomial order of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// Position and velocity given at both ends (acceleration jumps at the ends).
    Cubic,
    /// Position, velocity and acceleration given at both ends (smooth acceleration).
    #[default]
    Quintic,
}

/// Boundary state of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Boundary {
    /// Position, radians.
    pub position_rad: f64,
    /// Velocity, rad/s.
    pub velocity_rad_s: f64,
    /// Acceleration, rad/s^2 (only the quintic honours it).
    pub acceleration_rad_s2: f64,
}

/// Position, velocity and acceleration of one joint at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSample {
    /// radians
    pub position_rad: f64,
    /// rad/s
    pub velocity_rad_s: f64,
    /// rad/s^2
    pub acceleration_rad_s2: f64,
}

/// One joint's polynomial `q(t) = sum c_k t^k` on `[0, duration]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polynomial {
    /// Coefficients c0..c5 (a cubic leaves c4 and c5 at zero).
    pub coefficients: [f64; 6],
}

impl Polynomial {
    /// The cubic through two boundary states over `duration_s` (eq. 23 solved in closed form
    /// with t0 = 0).
    pub fn cubic(start: Boundary, end: Boundary, duration_s: f64) -> Self {
        let t = duration_s;
        let (q0, v0, qf, vf) = (
            start.position_rad,
            start.velocity_rad_s,
            end.position_rad,
            end.velocity_rad_s,
        );
        let dq = qf - q0;
        let c2 = (3.0 * dq - (2.0 * v0 + vf) * t) / (t * t);
        let c3 = (-2.0 * dq + (v0 + vf) * t) / (t * t * t);
        Polynomial {
            coefficients: [q0, v0, c2, c3, 0.0, 0.0],
        }
    }

    /// The quintic through two boundary states (position, velocity, acceleration).
    pub fn quintic(start: Boundary, end: Boundary, duration_s: f64) -> Self {
        let t = duration_s;
        let (q0, v0, a0) = (
            start.position_rad,
            start.velocity_rad_s,
            start.acceleration_rad_s2,
        );
        let (qf, vf, af) = (
            end.position_rad,
            end.velocity_rad_s,
            end.acceleration_rad_s2,
        );
        let (t2, t3, t4, t5) = (t * t, t * t * t, t.powi(4), t.powi(5));
        let c3 =
            (20.0 * (qf - q0) - (8.0 * vf + 12.0 * v0) * t - (3.0 * a0 - af) * t2) / (2.0 * t3);
        let c4 = (30.0 * (q0 - qf) + (14.0 * vf + 16.0 * v0) * t + (3.0 * a0 - 2.0 * af) * t2)
            / (2.0 * t4);
        let c5 = (12.0 * (qf - q0) - 6.0 * (vf + v0) * t - (a0 - af) * t2) / (2.0 * t5);
        Polynomial {
            coefficients: [q0, v0, a0 / 2.0, c3, c4, c5],
        }
    }

    /// Position, velocity and acceleration at local time `t_s`.
    pub fn sample(&self, t_s: f64) -> JointSample {
        let c = &self.coefficients;
        let mut p = 0.0;
        let mut v = 0.0;
        let mut a = 0.0;
        for k in (0..6).rev() {
            p = p * t_s + c[k];
        }
        for k in (1..6).rev() {
            v = v * t_s + k as f64 * c[k];
        }
        for k in (2..6).rev() {
            a = a * t_s + (k * (k - 1)) as f64 * c[k];
        }
        JointSample {
            position_rad: p,
            velocity_rad_s: v,
            acceleration_rad_s2: a,
        }
    }
}

/// A move of all joints from one state to another over one shared duration.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    /// Profile used.
    pub profile: Profile,
    /// Duration, seconds.
    pub duration_s: f64,
    /// One polynomial per joint.
    pub joints: [Polynomial; JOINT_COUNT],
}

/// Per-joint samples at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Positions, radians.
    pub position_rad: JointVector,
    /// Velocities, rad/s.
    pub velocity_rad_s: JointVector,
    /// Accelerations, rad/s^2.
    pub acceleration_rad_s2: JointVector,
}

/// Peak speed of a rest-to-rest move of distance 1 over duration 1, per profile.
fn peak_speed_factor(profile: Profile) -> f64 {
    match profile {
        Profile::Cubic => 1.5,
        Profile::Quintic => 1.875,
    }
}

impl JointTrajectory {
    /// A trajectory between two boundary states of every joint over `duration_s` (> 0).
    pub fn new(
        profile: Profile,
        start: &[Boundary; JOINT_COUNT],
        end: &[Boundary; JOINT_COUNT],
        duration_s: f64,
    ) -> Self {
        let duration_s = duration_s.max(1e-6);
        let joints = std::array::from_fn(|i| match profile {
            Profile::Cubic => Polynomial::cubic(start[i], end[i], duration_s),
            Profile::Quintic => Polynomial::quintic(start[i], end[i], duration_s),
        });
        JointTrajectory {
            profile,
            duration_s,
            joints,
        }
    }

    /// A rest-to-rest move from `from` to `to`, as fast as `max_speed_rad_s` allows for the
    /// slowest joint (every joint arrives together), and never shorter than `min_duration_s`.
    pub fn rest_to_rest(
        profile: Profile,
        from: &JointVector,
        to: &JointVector,
        max_speed_rad_s: &JointVector,
        min_duration_s: f64,
    ) -> Self {
        let duration = (0..JOINT_COUNT)
            .map(|i| {
                let v = max_speed_rad_s[i].max(1e-9);
                peak_speed_factor(profile) * (to[i] - from[i]).abs() / v
            })
            .fold(min_duration_s, f64::max);
        let at_rest = |q: &JointVector| {
            q.map(|p| Boundary {
                position_rad: p,
                ..Boundary::default()
            })
        };
        Self::new(profile, &at_rest(from), &at_rest(to), duration)
    }

    /// The state at time `t_s` from the start; before 0 and after the end it holds the ends.
    pub fn sample(&self, t_s: f64) -> TrajectorySample {
        let t = t_s.clamp(0.0, self.duration_s);
        let s: [JointSample; JOINT_COUNT] = std::array::from_fn(|i| self.joints[i].sample(t));
        let mut out = TrajectorySample {
            position_rad: s.map(|x| x.position_rad),
            velocity_rad_s: s.map(|x| x.velocity_rad_s),
            acceleration_rad_s2: s.map(|x| x.acceleration_rad_s2),
        };
        if t_s >= self.duration_s {
            // After the end the arm rests where it arrived, whatever the end velocity was.
            out.velocity_rad_s = [0.0; JOINT_COUNT];
            out.acceleration_rad_s2 = [0.0; JOINT_COUNT];
        }
        out
    }

    /// The largest absolute velocity any joint reaches (sampled finely), rad/s.
    pub fn peak_speed_rad_s(&self) -> JointVector {
        let mut peak = [0.0f64; JOINT_COUNT];
        let n = 200;
        for k in 0..=n {
            let t = self.duration_s * k as f64 / n as f64;
            for (i, p) in self.joints.iter().enumerate() {
                peak[i] = peak[i].max(p.sample(t).velocity_rad_s.abs());
            }
        }
        peak
    }
}
