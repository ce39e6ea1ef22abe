//! Jogging from the keys: joint by joint or in x, y, z and pitch through the IK, and the step
//! sizes and speed scales the keys offer. The dashboard owns the selection; the teach screen
//! shows it and lends the same keys.

/// Joint jog steps offered, degrees.
pub const JOINT_STEPS_DEG: [f64; 3] = [0.5, 2.0, 10.0];
/// Cartesian jog steps offered, millimetres (pitch steps use the joint steps in degrees).
pub const CARTESIAN_STEPS_MM: [f64; 3] = [1.0, 5.0, 20.0];
/// Speed-scale steps offered by `-`/`+`, fraction of no-load speed.
pub const SPEED_SCALES: [f64; 6] = [0.05, 0.1, 0.2, 0.3, 0.5, 1.0];

/// Joint-by-joint or Cartesian jogging.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JogMode {
    /// The arrow keys move the selected joint.
    Joint,
    /// The arrow keys move the tip along x, y, z or change the pitch, through the IK.
    Cartesian,
}

/// Cartesian jog axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CartAxis {
    /// World x, mm.
    X,
    /// World y, mm.
    Y,
    /// World z, mm.
    Z,
    /// Tool pitch, degrees.
    Pitch,
}

impl CartAxis {
    /// All axes in display order.
    pub const ALL: [CartAxis; 4] = [CartAxis::X, CartAxis::Y, CartAxis::Z, CartAxis::Pitch];

    /// Label.
    pub fn name(self) -> &'static str {
        match self {
            CartAxis::X => "x",
            CartAxis::Y => "y",
            CartAxis::Z => "z",
            CartAxis::Pitch => "pitch",
        }
    }
}

/// Index `i` moved by `d` in a cycle of `n`.
pub fn cycle(i: usize, d: i32, n: usize) -> usize {
    ((i as i64 + i64::from(d)).rem_euclid(n as i64)) as usize
}
