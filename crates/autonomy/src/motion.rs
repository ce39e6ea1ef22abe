//! Motions the state machine streams to the arm one setpoint per control tick: smooth
//! joint-space moves (every joint arriving at once) for getting around, and straight
//! Cartesian lines at a fixed tool pitch and roll (solved by the IK every tick) for the
//! vertical descents and lifts near blocks, where a joint-space arc could sweep the gripper
//! into a neighbour. Both are timed by one ease: a speed that rises and falls along half
//! cosines with a cruise at the peak in between.

use armlab_kinematics::{Elbow, IkError, JOINT_COUNT, Joint, JointVector, Kinematics, Target};
use nalgebra::Vector3;

/// A straight tip path at constant pitch and roll, timed by [`ease`] (rest to rest).
#[derive(Debug, Clone, PartialEq)]
pub struct LineMotion {
    /// Start of the tip, mm.
    pub from_mm: Vector3<f64>,
    /// End of the tip, mm.
    pub to_mm: Vector3<f64>,
    /// Tool pitch at the start, radians.
    pub pitch_rad: f64,
    /// Tool pitch at the end, radians: the tool turns evenly along the line between the
    /// two (the same for most lines).
    pub pitch_to_rad: f64,
    /// Elbow branch all along.
    pub elbow: Elbow,
    /// Roll and grip (and the base hint) from this joint vector.
    pub rest: JointVector,
    /// Duration, seconds.
    pub duration_s: f64,
}

/// A straight joint-space move, every joint along its share of [`ease`] (rest to rest).
#[derive(Debug, Clone, PartialEq)]
pub struct JointMotion {
    /// Start, radians.
    pub from_rad: JointVector,
    /// End, radians.
    pub to_rad: JointVector,
    /// Duration, seconds.
    pub duration_s: f64,
}

/// One motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// A joint-space move.
    Joint(JointMotion),
    /// A straight tip line.
    Line(LineMotion),
}

/// A sample of a motion: where the joints should be and how fast they are going.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Joint angles, radians.
    pub position_rad: JointVector,
    /// Joint velocities, rad/s.
    pub velocity_rad_s: JointVector,
}

/// Fraction of a move spent speeding up, and as much slowing down at the end. The speed
/// follows a half cosine up and down, so the acceleration has no jumps, and the middle 40 %
/// runs at the peak. The quintic it replaces spent most of a move below its peak (1.875
/// times the mean speed at the peak, against 1.43 here): at the same speed limits every move
/// took a third longer, and a task's time is mostly moves.
pub const RAMP_FRACTION: f64 = 0.3;

/// Peak speed of [`ease`] over its mean speed.
pub const PEAK_OVER_MEAN: f64 = 1.0 / (1.0 - RAMP_FRACTION);

/// Rest-to-rest ease from 0 to 1 over `u` in `[0, 1]`: position and its derivative.
pub fn ease(u: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let u = u.clamp(0.0, 1.0);
    let r = RAMP_FRACTION;
    let peak = PEAK_OVER_MEAN;
    // The speeding-up part: speed peak * (1 - cos(pi u / r)) / 2, and its integral.
    let ramp = |u: f64| {
        let a = PI * u / r;
        (
            peak / 2.0 * (u - a.sin() * r / PI),
            peak / 2.0 * (1.0 - a.cos()),
        )
    };
    if u < r {
        ramp(u)
    } else if u > 1.0 - r {
        let (s, ds) = ramp(1.0 - u);
        (1.0 - s, ds)
    } else {
        (peak * (r / 2.0 + u - r), peak)
    }
}

impl LineMotion {
    /// The joint angles at fraction `s` of the line.
    fn joints_at(&self, kin: &Kinematics, s: f64) -> Result<JointVector, IkError> {
        let p = self.from_mm + (self.to_mm - self.from_mm) * s;
        let t = Target {
            x_mm: p.x,
            y_mm: p.y,
            z_mm: p.z,
        };
        let pitch = self.pitch_rad + (self.pitch_to_rad - self.pitch_rad) * s;
        kin.inverse(t, pitch, self.elbow, &self.rest)
            .map(|sol| sol.with_rest(&self.rest))
    }

    /// Checks that every point of the line can be reached (sampled every few millimetres), so
    /// a motion is refused before it starts rather than half way.
    pub fn check(&self, kin: &Kinematics) -> Result<(), IkError> {
        let len = (self.to_mm - self.from_mm).norm();
        let n = ((len / 5.0).ceil() as usize).max(1);
        (0..=n).try_for_each(|k| self.joints_at(kin, k as f64 / n as f64).map(|_| ()))
    }
}

impl Motion {
    /// Duration, seconds.
    pub fn duration_s(&self) -> f64 {
        match self {
            Motion::Joint(t) => t.duration_s,
            Motion::Line(l) => l.duration_s,
        }
    }

    /// The setpoint `t_s` seconds into the motion (holding the end after it).
    pub fn sample(&self, kin: &Kinematics, t_s: f64) -> Result<Setpoint, IkError> {
        match self {
            Motion::Joint(j) => {
                let d = j.duration_s.max(1e-6);
                let (s, ds) = ease(t_s / d);
                let step = |i: usize| j.to_rad[i] - j.from_rad[i];
                Ok(Setpoint {
                    position_rad: std::array::from_fn(|i| j.from_rad[i] + step(i) * s),
                    velocity_rad_s: std::array::from_fn(|i| step(i) * ds / d),
                })
            }
            Motion::Line(l) => {
                let d = l.duration_s.max(1e-6);
                let (s, ds) = ease(t_s / d);
                let q = l.joints_at(kin, s)?;
                // Joint velocity by a small step along the line (the IK is cheap).
                let h = 1e-3;
                let q2 = l.joints_at(kin, (s + h).min(1.0))?;
                let q1 = l.joints_at(kin, (s - h).max(0.0))?;
                let span = ((s + h).min(1.0) - (s - h).max(0.0)).max(1e-9);
                let v: JointVector = std::array::from_fn(|i| (q2[i] - q1[i]) / span * ds / d);
                Ok(Setpoint {
                    position_rad: q,
                    velocity_rad_s: v,
                })
            }
        }
    }

    /// The joint angles where the motion ends.
    pub fn end_rad(&self, kin: &Kinematics) -> Result<JointVector, IkError> {
        self.sample(kin, self.duration_s()).map(|s| s.position_rad)
    }
}

/// Shortest motion, seconds (a few control ticks).
const MIN_MOVE_S: f64 = 0.05;

/// A joint move from `from` to `to` at `speed_scale` of each servo's no-load speed.
pub fn joint_move(
    from: &JointVector,
    to: &JointVector,
    max_speed_rad_s: &JointVector,
    speed_scale: f64,
) -> Motion {
    // The slowest joint sets the time; none goes faster than its share of the limit.
    let duration_s = (0..JOINT_COUNT)
        .map(|i| {
            let v = (max_speed_rad_s[i] * speed_scale).max(1e-9);
            PEAK_OVER_MEAN * (to[i] - from[i]).abs() / v
        })
        .fold(MIN_MOVE_S, f64::max);
    Motion::Joint(JointMotion {
        from_rad: *from,
        to_rad: *to,
        duration_s,
    })
}

/// A straight line of the tip from `from_mm` to `to_mm` at a fixed pitch, timed so that no
/// joint exceeds `speed_scale` of its servo's no-load speed and the tip stays under
/// `max_tip_mm_s`.
#[allow(clippy::too_many_arguments)]
pub fn line_move(
    kin: &Kinematics,
    from_mm: Vector3<f64>,
    to_mm: Vector3<f64>,
    pitch_rad: f64,
    elbow: Elbow,
    rest: &JointVector,
    max_speed_rad_s: &JointVector,
    speed_scale: f64,
    max_tip_mm_s: f64,
) -> Result<Motion, IkError> {
    line_move_turning(
        kin,
        from_mm,
        to_mm,
        (pitch_rad, pitch_rad),
        elbow,
        rest,
        max_speed_rad_s,
        speed_scale,
        max_tip_mm_s,
    )
}

/// [`line_move`] with the tool turning evenly from the first pitch of `pitches_rad` at
/// `from_mm` to the second at `to_mm` (a vertical access whose grasp pitch the arm cannot
/// hold all the way up).
#[allow(clippy::too_many_arguments)]
pub fn line_move_turning(
    kin: &Kinematics,
    from_mm: Vector3<f64>,
    to_mm: Vector3<f64>,
    pitches_rad: (f64, f64),
    elbow: Elbow,
    rest: &JointVector,
    max_speed_rad_s: &JointVector,
    speed_scale: f64,
    max_tip_mm_s: f64,
) -> Result<Motion, IkError> {
    let mut line = LineMotion {
        from_mm,
        to_mm,
        pitch_rad: pitches_rad.0,
        pitch_to_rad: pitches_rad.1,
        elbow,
        rest: *rest,
        duration_s: 1.0,
    };
    line.check(kin)?;
    let len = (to_mm - from_mm).norm();
    let mut duration = (PEAK_OVER_MEAN * len / max_tip_mm_s.max(1.0)).max(MIN_MOVE_S);
    // Joint speeds: sample the line and make sure none goes too fast.
    let n = 20;
    let qs: Vec<JointVector> = (0..=n)
        .map(|k| line.joints_at(kin, k as f64 / n as f64))
        .collect::<Result<_, _>>()?;
    for i in 0..JOINT_COUNT {
        if i == Joint::Roll.index() || i == Joint::Grip.index() {
            continue;
        }
        let max_step = qs
            .windows(2)
            .map(|w| (w[1][i] - w[0][i]).abs())
            .fold(0.0, f64::max);
        // Peak joint speed ~ PEAK_OVER_MEAN x (largest local rate) x n / duration.
        let need =
            PEAK_OVER_MEAN * max_step * n as f64 / (max_speed_rad_s[i] * speed_scale).max(1e-6);
        duration = duration.max(need);
    }
    line.duration_s = duration;
    Ok(Motion::Line(line))
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_core::config::ArmConfig;

    #[test]
    fn a_turning_line_stays_straight_and_turns_the_tool_evenly() {
        let cfg = ArmConfig::builtin();
        let kin = cfg.kinematics();
        let (from, to) = (
            Vector3::new(80.0, 0.0, 100.0),
            Vector3::new(80.0, 0.0, 60.0),
        );
        let (top, bottom) = (70f64.to_radians(), 100f64.to_radians());
        let speed = [6.0; JOINT_COUNT];
        let m = line_move_turning(
            &kin,
            from,
            to,
            (top, bottom),
            Elbow::Up,
            &[0.0; JOINT_COUNT],
            &speed,
            0.5,
            200.0,
        )
        .unwrap();
        let d = m.duration_s();
        for k in 0..=10 {
            let q = m.sample(&kin, d * k as f64 / 10.0).unwrap().position_rad;
            let p = kin.forward(&q);
            assert!((p.x_mm - 80.0).abs() < 1e-6 && p.y_mm.abs() < 1e-6, "{p:?}");
            // The pitch keeps pace with the tip along the line.
            let along = (100.0 - p.z_mm) / 40.0;
            let pitch = top + (bottom - top) * along;
            assert!((p.pitch_rad - pitch).abs() < 1e-6, "{k}: {p:?}");
        }
    }

    #[test]
    fn a_line_stays_straight_and_ends_at_rest() {
        let cfg = ArmConfig::builtin();
        let kin = cfg.kinematics();
        let from = Vector3::new(150.0, 40.0, 60.0);
        let to = Vector3::new(150.0, 40.0, 20.0);
        let m = line_move(
            &kin,
            from,
            to,
            90f64.to_radians(),
            Elbow::Up,
            &[0.0; 6],
            &cfg.max_speed_rad_s(),
            0.5,
            200.0,
        )
        .unwrap();
        let d = m.duration_s();
        assert!(d >= PEAK_OVER_MEAN * 40.0 / 200.0 - 1e-9);
        for k in 0..=50 {
            let s = m.sample(&kin, d * k as f64 / 50.0).unwrap();
            let p = kin.forward(&s.position_rad);
            assert!(
                (p.x_mm - 150.0).abs() < 1e-6 && (p.y_mm - 40.0).abs() < 1e-6,
                "{p:?}"
            );
            assert!((p.pitch_rad - 90f64.to_radians()).abs() < 1e-9);
        }
        let end = m.sample(&kin, d).unwrap();
        assert!(end.velocity_rad_s.iter().all(|v| v.abs() < 1e-6));
        assert!((kin.forward(&end.position_rad).z_mm - 20.0).abs() < 1e-6);
    }

    #[test]
    fn the_ease_starts_and_ends_at_rest_climbs_smoothly_and_cruises_at_its_peak() {
        assert_eq!(ease(0.0), (0.0, 0.0));
        let (end, end_speed) = ease(1.0);
        assert!((end - 1.0).abs() < 1e-12 && end_speed.abs() < 1e-12);
        let n = 1000;
        let mut last = ease(0.0);
        for k in 1..=n {
            let u = k as f64 / n as f64;
            let (s, ds) = ease(u);
            // Never backwards, never past the peak, and the speed is the position's slope
            // with no jumps (the acceleration stays finite).
            assert!(
                s >= last.0 && (0.0..=PEAK_OVER_MEAN + 1e-12).contains(&ds),
                "{u}"
            );
            let slope = (s - last.0) * n as f64;
            assert!(
                (slope - (ds + last.1) / 2.0).abs() < 1e-3,
                "{u}: {slope} {ds}"
            );
            assert!((ds - last.1).abs() < 0.02, "a jump in speed at {u}");
            last = (s, ds);
        }
        // The middle of a move runs at the peak: that is what makes it quicker than a
        // quintic (peak 1.875 times the mean).
        assert!((ease(0.5).1 - PEAK_OVER_MEAN).abs() < 1e-12);
        const { assert!(PEAK_OVER_MEAN < 1.5) };
    }

    #[test]
    fn a_joint_move_keeps_every_joint_under_its_limit_and_arrives_together() {
        let cfg = ArmConfig::builtin();
        let kin = cfg.kinematics();
        let limit = cfg.max_speed_rad_s();
        let from = [0.0, 0.2, -0.5, -0.8, 0.0, 0.0];
        let to = [1.2, -0.3, -1.1, -0.2, 0.6, 0.4];
        let m = joint_move(&from, &to, &limit, 0.5);
        let d = m.duration_s();
        let mut fastest = [0.0f64; JOINT_COUNT];
        for k in 0..=400 {
            let sp = m.sample(&kin, d * k as f64 / 400.0).unwrap();
            for i in 0..JOINT_COUNT {
                assert!(
                    sp.velocity_rad_s[i].abs() <= limit[i] * 0.5 + 1e-9,
                    "joint {i}"
                );
                fastest[i] = fastest[i].max(sp.velocity_rad_s[i].abs() / (limit[i] * 0.5));
            }
        }
        // The slowest joint sets the time and reaches its limit.
        assert!(
            fastest.iter().any(|f| (f - 1.0).abs() < 1e-3),
            "{fastest:?}"
        );
        let end = m.sample(&kin, d).unwrap();
        assert!((0..JOINT_COUNT).all(|i| (end.position_rad[i] - to[i]).abs() < 1e-12));
        assert!(end.velocity_rad_s.iter().all(|v| v.abs() < 1e-9));
        let start = m.sample(&kin, 0.0).unwrap();
        assert_eq!(start.position_rad, from);
    }

    #[test]
    fn an_unreachable_line_is_refused_before_it_starts() {
        let cfg = ArmConfig::builtin();
        let kin = cfg.kinematics();
        let r = line_move(
            &kin,
            Vector3::new(150.0, 0.0, 40.0),
            Vector3::new(290.0, 0.0, 40.0),
            90f64.to_radians(),
            Elbow::Up,
            &[0.0; 6],
            &cfg.max_speed_rad_s(),
            1.0,
            300.0,
        );
        assert!(r.is_err());
    }
}
