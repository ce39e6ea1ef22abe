//! The runner's fixed numbers: when a motion has ended, how long to wait for the camera,
//! where to look from when a block is hidden, how far to back off or rise.

use crate::scene::BLOCK_MM;

/// Settling tolerance at the end of a motion, in ticks of each joint's servo (a servo may
/// rest a tick from its goal), and never under [`SETTLE_MIN_RAD`].
pub(super) const SETTLE_TICKS: f64 = 1.2;

/// Tightest settling tolerance, radians: an MX-28 joint settles to 3 mrad (under a
/// millimetre at the tip), where a tick and a bit of an AX-12A is 6 mrad.
pub(super) const SETTLE_MIN_RAD: f64 = 0.003;

/// A joint slower than this has stopped, rad/s (about four units of the servos' present
/// speed): the fingers open on a block only once the arm has stopped, since one still
/// catching up with its last setpoint swings the block off its place as it lets go.
pub(super) const STILL_RAD_S: f64 = 0.05;

/// The speed a joint may close its last error at once a motion has ended, rad/s: a loaded
/// servo lags its moving goal and sags off it by a degree or so, which the motion's last
/// crawl (its speed falls to nothing at the end) would take a quarter of a second to close.
pub(super) const SETTLE_SPEED_RAD_S: f64 = 0.3;

/// The most a streamed motion moves on in one control tick, seconds: one and a half ticks of
/// the 100 Hz control loop, so that a late tick or two is made up but a stall is not.
pub(super) const MOTION_STEP_MAX_S: f64 = 0.015;

/// How near its goal every joint must be for a leg that need not settle to end, radians
/// (2 degrees: a few millimetres at the tip, well inside the clearances the paths keep).
pub(super) const PASS_RAD: f64 = 0.035;

/// Longest wait for the arm to settle after a motion, seconds.
pub(super) const SETTLE_TIMEOUT_S: f64 = 1.5;

/// Longest wait for a look at the board, seconds.
pub(super) const LOOK_TIMEOUT_S: f64 = 5.0;

/// Shoulder angles of the looks taken when a block the task needs is not seen, degrees: the
/// arm leaning away one way then the other, so that the board around the base, which the
/// arm standing up hides from the camera above, is in view.
pub(super) const LEANING_LOOKS_DEG: [f64; 2] = [-60.0, 60.0];

/// How many joint moves a move that touched something goes back the way it came in.
pub(super) const BACK_OFF_STEPS: usize = 4;

/// How far above the place the fingers rise after a release before the arm swings away, mm
/// (open, they reach 15 mm past the tip and the block stands 19 mm above its centre).
pub(super) const RETREAT_CLEAR_MM: f64 = 45.0;

/// How far the arm rises from above a relay spot before it turns to pick the block up again
/// there, mm.
pub(super) const REGRASP_LIFT_MM: f64 = 50.0;

/// How near its place a block put down counts as seen near it, mm.
pub(super) const NEAR_PLACE_MM: f64 = BLOCK_MM;

/// How near its place a block put down counts as right over it, mm.
pub(super) const OVER_PLACE_MM: f64 = 5.0;

/// A joint this many times its settle tolerance off its target, and still, has arrived once
/// [`CLOSE_AFTER_S`] have passed since the motion ended (a servo's dead band, or the end of
/// its range, can keep it a tick or two off whatever the goal).
pub(super) const CLOSE_ENOUGH: f64 = 3.0;

/// How long after a motion's end a joint may settle before close is enough, seconds.
pub(super) const CLOSE_AFTER_S: f64 = 0.3;
