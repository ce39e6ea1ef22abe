//! Why a calibration could not be computed.

/// Why a calibration solve failed. Each says what to do about it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Not enough point pairs.
    #[error("{what} needs at least {needed} points, got {got}. Click more points")]
    TooFewPoints {
        /// What was being fitted.
        what: &'static str,
        /// The minimum.
        needed: usize,
        /// How many there were.
        got: usize,
    },
    /// The two point lists differ in length.
    #[error(
        "{what}: {sources} source points but {targets} target points. Give one target per source"
    )]
    MismatchedPoints {
        /// What was being fitted.
        what: &'static str,
        /// Source points.
        sources: usize,
        /// Target points.
        targets: usize,
    },
    /// The points do not pin the transform down.
    #[error("the calibration points are degenerate: {problem}. Spread the points over the board")]
    Degenerate {
        /// What is wrong with them.
        problem: &'static str,
    },
    /// A point has a coordinate that is not a finite number.
    #[error("a calibration point is not a finite number. Check the clicked points")]
    NotFinite,
    /// A calibration point has no depth reading.
    #[error(
        "calibration point {index} at pixel ({u:.1}, {v:.1}) has no depth reading (raw \"{raw}\"). Pick a point on the board where the depth image is valid"
    )]
    NoDepth {
        /// Index of the point.
        index: usize,
        /// Pixel column.
        u: f64,
        /// Pixel row.
        v: f64,
        /// The raw depth found there.
        raw: f64,
    },
    /// OpenCV's `solvePnP` failed.
    #[error("solvePnP found no camera pose: {reason}")]
    Pnp {
        /// OpenCV's message.
        reason: String,
    },
}
