//! The hardware boundary: what any arm (the simulator, the Dynamixel bus) must offer the
//! control loop. Values are joint-space (radians, after zero offset and direction).

use armlab_kinematics::JOINT_COUNT;
use serde::Serialize;

/// Servo alarm flags, as the servo reports them (Protocol 1.0 status error bits; Protocol
/// 2.0 hardware-error bits are mapped onto the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Alarms(pub u8);

impl Alarms {
    /// Input voltage out of range.
    pub const VOLTAGE: u8 = 1 << 0;
    /// Goal outside the angle limits.
    pub const ANGLE_LIMIT: u8 = 1 << 1;
    /// Internal temperature too high.
    pub const OVERHEATING: u8 = 1 << 2;
    /// Instruction parameter out of range.
    pub const RANGE: u8 = 1 << 3;
    /// Checksum of the instruction packet wrong.
    pub const CHECKSUM: u8 = 1 << 4;
    /// Load beyond the torque limit.
    pub const OVERLOAD: u8 = 1 << 5;
    /// Unknown instruction.
    pub const INSTRUCTION: u8 = 1 << 6;

    const NAMES: [(u8, &'static str); 7] = [
        (Self::VOLTAGE, "voltage"),
        (Self::ANGLE_LIMIT, "angle limit"),
        (Self::OVERHEATING, "overheating"),
        (Self::RANGE, "range"),
        (Self::CHECKSUM, "checksum"),
        (Self::OVERLOAD, "overload"),
        (Self::INSTRUCTION, "instruction"),
    ];

    /// No alarm raised.
    pub fn is_clear(self) -> bool {
        self.0 == 0
    }

    /// Names of the raised alarms.
    pub fn names(self) -> Vec<&'static str> {
        Self::NAMES
            .iter()
            .filter(|(bit, _)| self.0 & bit != 0)
            .map(|(_, n)| *n)
            .collect()
    }

    /// Alarms that mean the servo cannot be trusted to move (it shuts its torque off).
    pub fn is_fault(self) -> bool {
        self.0 & (Self::OVERLOAD | Self::OVERHEATING | Self::VOLTAGE) != 0
    }
}

/// What one servo reported this tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointReading {
    /// Present angle, radians.
    pub position_rad: f64,
    /// Present speed, rad/s.
    pub speed_rad_s: f64,
    /// Present load as a fraction of the maximum torque, -1..1 (sign is direction).
    pub load_frac: f64,
    /// Supply voltage, volts.
    pub voltage_v: f64,
    /// Internal temperature, degrees Celsius.
    pub temperature_c: f64,
    /// Torque enabled.
    pub torque_on: bool,
    /// The servo says it is still moving towards its goal.
    pub moving: bool,
    /// Alarm flags from the status packet.
    pub alarms: Alarms,
    /// False when this tick's read failed and the values are the last good ones.
    pub fresh: bool,
}

impl Default for JointReading {
    fn default() -> Self {
        JointReading {
            position_rad: 0.0,
            speed_rad_s: 0.0,
            load_frac: 0.0,
            voltage_v: 0.0,
            temperature_c: 0.0,
            torque_on: false,
            moving: false,
            alarms: Alarms::default(),
            fresh: false,
        }
    }
}

/// A goal for one joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointGoal {
    /// Goal angle, radians (already inside the limits).
    pub position_rad: f64,
    /// Speed to move at, rad/s (> 0; the servo never exceeds its no-load speed).
    pub speed_rad_s: f64,
}

/// Counters of the link to the servos, for the bus panel.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LinkStats {
    /// Complete read-and-write cycles per second.
    pub cycle_hz: f64,
    /// Packets (both directions) per second.
    pub packets_per_s: f64,
    /// Replies that never came, in total.
    pub timeouts: u64,
    /// Frames with a wrong checksum or CRC, in total.
    pub integrity_errors: u64,
    /// Intact replies that made no sense (wrong ID or length), in total.
    pub malformed: u64,
    /// Requests tried again, in total.
    pub retries: u64,
    /// Bytes skipped while looking for a header, in total.
    pub garbage_bytes: u64,
    /// Times the port was opened again after it vanished.
    pub reconnects: u64,
}

/// An arm the control loop can drive. Blocking calls with their own timeouts.
pub trait ArmHardware: Send {
    /// What can go wrong talking to this arm.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Reads every joint. A joint whose read failed comes back with `fresh == false`; an
    /// error means the arm as a whole is unreachable (cable unplugged, port gone).
    fn read_joints(&mut self) -> Result<[JointReading; JOINT_COUNT], Self::Error>;

    /// Writes goal positions and speeds to every joint.
    fn write_goals(&mut self, goals: &[JointGoal; JOINT_COUNT]) -> Result<(), Self::Error>;

    /// Switches the torque of every joint on or off.
    fn set_torque(&mut self, enabled: bool) -> Result<(), Self::Error>;

    /// A short description for the status line ("simulator", "/dev/ttyUSB0 at 1000000 baud").
    fn describe(&self) -> String;

    /// Counters of the link, when there is a bus.
    fn link_stats(&self) -> Option<LinkStats> {
        None
    }
}
