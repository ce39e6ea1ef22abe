//! The motion model of one simulated Dynamixel: it turns towards its goal at the commanded
//! moving speed, never faster than the model's no-load speed, and reports its position in
//! whole ticks, as the real servo does. With torque off it goes limp and follows whatever
//! moves it from outside (a hand, in teach-and-repeat). An external torque (supplied by the
//! physics: fingers closed on a block) shows up as present load and can stall the motion.

use armlab_dynamixel::ModelSpec;

/// External load, as a fraction of the maximum torque, at which the motor stalls.
pub const STALL_LOAD_FRAC: f64 = 0.98;

/// One simulated servo's physical state, in servo angles (radians from the centre tick).
#[derive(Debug, Clone, PartialEq)]
pub struct ServoMotion {
    /// The model's data sheet.
    pub spec: ModelSpec,
    /// Continuous shaft angle, radians from centre.
    angle_rad: f64,
    /// Goal angle, radians from centre (already a whole tick).
    goal_rad: f64,
    /// Commanded moving speed, rad/s (capped by the no-load speed).
    speed_rad_s: f64,
    /// Speed in the last step, rad/s (signed).
    velocity_rad_s: f64,
    /// Torque enabled.
    pub torque_on: bool,
    /// Torque from outside as a fraction of the servo's maximum (signed; physics sets it).
    pub external_load_frac: f64,
    /// Angle beyond which an external obstacle stops the shaft, if any (set by physics).
    pub blocked_at_rad: Option<f64>,
    /// Internal temperature, degrees Celsius.
    pub temperature_c: f64,
    /// Supply voltage, volts.
    pub voltage_v: f64,
    /// How long the external load has stayed at or above the stall torque, seconds (a knock
    /// that lasts a physics step is not an overload; a jammed joint is).
    pub stalled_s: f64,
}

impl ServoMotion {
    /// A servo at rest at `angle_rad`, torque off.
    pub fn new(spec: ModelSpec, angle_rad: f64) -> Self {
        let quantised = spec.tick_to_rad(spec.rad_to_tick(angle_rad));
        ServoMotion {
            spec,
            angle_rad: quantised,
            goal_rad: quantised,
            speed_rad_s: spec.no_load_rad_s(),
            velocity_rad_s: 0.0,
            torque_on: false,
            external_load_frac: 0.0,
            blocked_at_rad: None,
            temperature_c: 32.0,
            voltage_v: if spec.name == "XL-320" { 7.4 } else { 12.0 },
            stalled_s: 0.0,
        }
    }

    /// Sets the goal (rounded to a whole tick, saturated to the range) and the moving speed.
    pub fn command(&mut self, goal_rad: f64, speed_rad_s: f64) {
        self.goal_rad = self.spec.tick_to_rad(self.spec.rad_to_tick(goal_rad));
        self.speed_rad_s = speed_rad_s.abs().min(self.spec.no_load_rad_s());
    }

    /// Sets the goal tick and the moving-speed register value directly (the bus does this).
    pub fn command_ticks(&mut self, goal_tick: u16, speed_value: u16) {
        self.goal_rad = self.spec.tick_to_rad(goal_tick.min(self.spec.ticks - 1));
        self.speed_rad_s = self.spec.speed_of_value(speed_value);
    }

    /// Moves the shaft from outside (only takes effect with torque off).
    pub fn push_to(&mut self, angle_rad: f64) {
        if !self.torque_on {
            let (lo, hi) = self.spec.angle_range_rad();
            self.angle_rad = angle_rad.clamp(lo, hi);
        }
    }

    /// Advances the motion by `dt_s` seconds.
    pub fn step(&mut self, dt_s: f64) {
        if dt_s <= 0.0 {
            return;
        }
        let before = self.angle_rad;
        if self.torque_on {
            let err = self.goal_rad - self.angle_rad;
            let max_step = self.speed_rad_s * dt_s;
            let mut next = if err.abs() <= max_step {
                self.goal_rad
            } else {
                self.angle_rad + max_step * err.signum()
            };
            if let Some(stop) = self.blocked_at_rad {
                // An obstacle between here and the goal stops the shaft at the obstacle; a
                // shaft found already past it (the obstacle appeared between two steps) is
                // pushed back to it.
                let towards_goal = (self.goal_rad - stop).signum();
                if towards_goal != 0.0 && (next - stop).signum() == towards_goal {
                    next = stop;
                }
            }
            self.angle_rad = next;
        }
        self.velocity_rad_s = (self.angle_rad - before) / dt_s;
        if self.torque_on && self.external_load_frac.abs() >= STALL_LOAD_FRAC {
            self.stalled_s += dt_s;
        } else {
            self.stalled_s = 0.0;
        }
        // Heating follows load slowly; cooling towards ambient.
        let load = self.load_frac().abs();
        self.temperature_c += dt_s * (load * 0.05 - (self.temperature_c - 32.0) * 0.002);
    }

    /// Present position in ticks (what the servo reports).
    pub fn present_tick(&self) -> u16 {
        self.spec.rad_to_tick(self.angle_rad)
    }

    /// Present position, radians from centre, quantised to the tick the servo reports.
    pub fn present_rad(&self) -> f64 {
        self.spec.tick_to_rad(self.present_tick())
    }

    /// True continuous shaft angle, radians from centre (the simulator's ground truth).
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// Goal, radians from centre.
    pub fn goal_rad(&self) -> f64 {
        self.goal_rad
    }

    /// Present speed, rad/s (signed).
    pub fn velocity_rad_s(&self) -> f64 {
        self.velocity_rad_s
    }

    /// Whether the shaft is still travelling to its goal.
    pub fn is_moving(&self) -> bool {
        self.torque_on
            && self.present_tick() != self.spec.rad_to_tick(self.goal_rad)
            && self.velocity_rad_s != 0.0
    }

    /// Present load as a fraction of maximum torque: the external torque while the motor
    /// holds against it, plus a little friction while turning.
    pub fn load_frac(&self) -> f64 {
        if !self.torque_on {
            return 0.0;
        }
        let friction =
            0.02 * self.velocity_rad_s.signum() * (self.velocity_rad_s != 0.0) as u8 as f64;
        (self.external_load_frac + friction).clamp(-1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_dynamixel::ServoModel;

    #[test]
    fn moves_at_no_load_speed_at_most_and_arrives_on_a_tick() {
        let spec = ServoModel::Ax12a.spec();
        let mut s = ServoMotion::new(spec, 0.0);
        s.torque_on = true;
        s.command(1.0, 100.0);
        let v = spec.no_load_rad_s();
        s.step(0.1);
        assert!(
            (s.velocity_rad_s() - v).abs() < 1e-9,
            "{}",
            s.velocity_rad_s()
        );
        for _ in 0..100 {
            s.step(0.01);
        }
        assert_eq!(s.present_tick(), spec.rad_to_tick(1.0));
        assert!(!s.is_moving());
        let per_tick = spec.rad_per_tick();
        assert!((s.present_rad() / per_tick - (s.present_rad() / per_tick).round()).abs() < 1e-9);
    }

    #[test]
    fn torque_off_goes_limp_and_follows_hands() {
        let mut s = ServoMotion::new(ServoModel::Mx28.spec(), 0.0);
        s.command(1.0, 1.0);
        s.step(1.0);
        assert_eq!(s.present_tick(), 2048, "no torque, no motion");
        s.push_to(0.5);
        assert_eq!(s.present_tick(), s.spec.rad_to_tick(0.5));
        s.torque_on = true;
        s.push_to(-0.5);
        assert_eq!(s.present_tick(), s.spec.rad_to_tick(0.5), "torque holds");
    }

    #[test]
    fn an_obstacle_stalls_the_shaft_and_shows_as_load() {
        let mut s = ServoMotion::new(ServoModel::Xl320.spec(), -0.5);
        s.torque_on = true;
        s.blocked_at_rad = Some(0.2);
        s.command(0.7, 10.0);
        for _ in 0..100 {
            s.step(0.01);
        }
        assert!((s.present_rad() - 0.2).abs() < s.spec.rad_per_tick());
        s.external_load_frac = 0.4;
        assert!((s.load_frac() - 0.4).abs() < 1e-9);
    }
}
