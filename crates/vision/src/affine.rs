//! 2-D affine transforms fitted by least squares from point pairs (paper eqs. 1 and 2).
//!
//! The paper fits the depth-to-RGB registration this way: with more than three pairs the
//! over-determined system `A x = b` of eq. 2 is solved in the least-squares sense, which beats
//! OpenCV's `getAffineTransform` (exactly three pairs, no averaging of click noise). Both are
//! here so a test can show it.

use super::calib_error::CalibrationError;
use super::{CvContext, VisionError};
use nalgebra::{DMatrix, DVector};
use opencv::core::{Mat, Point2f, Vector};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// `[x', y'] = [[a, b, c], [d, e, f]] * [x, y, 1]` (paper eq. 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Affine2 {
    /// Rows `[a, b, c]` and `[d, e, f]`.
    pub m: [[f64; 3]; 2],
}

impl Affine2 {
    /// The identity map.
    pub const IDENTITY: Affine2 = Affine2 {
        m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    };

    /// Maps a point.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let m = &self.m;
        [
            m[0][0] * p[0] + m[0][1] * p[1] + m[0][2],
            m[1][0] * p[0] + m[1][1] * p[1] + m[1][2],
        ]
    }

    /// Determinant of the linear part (0 for a map that collapses the plane).
    pub fn det(&self) -> f64 {
        self.m[0][0] * self.m[1][1] - self.m[0][1] * self.m[1][0]
    }

    /// The inverse map, or `None` when the linear part is singular.
    pub fn inverse(&self) -> Option<Affine2> {
        let det = self.det();
        if !det.is_finite() || det.abs() < 1e-12 {
            return None;
        }
        let [[a, b, c], [d, e, f]] = self.m;
        let (ia, ib, id, ie) = (e / det, -b / det, -d / det, a / det);
        Some(Affine2 {
            m: [[ia, ib, -(ia * c + ib * f)], [id, ie, -(id * c + ie * f)]],
        })
    }

    /// The 2x3 `CV_64F` matrix OpenCV's `warpAffine` takes.
    pub fn to_mat(&self) -> Result<Mat, VisionError> {
        Mat::from_slice_2d(&self.m).doing("building an affine matrix")
    }

    /// Whether every coefficient is a finite number.
    pub fn is_finite(&self) -> bool {
        self.m.iter().flatten().all(|v| v.is_finite())
    }
}

/// A fitted affine with how well it explains the points it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineFit {
    /// The least-squares transform.
    pub transform: Affine2,
    /// Distance between each mapped source point and its target, in target units.
    pub residuals: Vec<f64>,
    /// Root mean square of `residuals`.
    pub rms: f64,
}

/// Root mean square of some values (0 for none).
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// Distances between `t(src[i])` and `dst[i]`.
pub fn residuals(t: &Affine2, src: &[[f64; 2]], dst: &[[f64; 2]]) -> Vec<f64> {
    src.iter()
        .zip(dst)
        .map(|(s, d)| {
            let p = t.apply(*s);
            (p[0] - d[0]).hypot(p[1] - d[1])
        })
        .collect()
}

/// Fits `dst ≈ T(src)` by least squares over all pairs (paper eq. 2), at least three pairs not
/// on one line.
pub fn fit_affine(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Result<AffineFit, CalibrationError> {
    if src.len() != dst.len() {
        return Err(CalibrationError::MismatchedPoints {
            what: "affine fit",
            sources: src.len(),
            targets: dst.len(),
        });
    }
    if src.len() < 3 {
        return Err(CalibrationError::TooFewPoints {
            what: "an affine fit",
            needed: 3,
            got: src.len(),
        });
    }
    let n = src.len();
    // Eq. 2: one row per coordinate, unknowns [a b c d e f].
    let mut a = DMatrix::<f64>::zeros(2 * n, 6);
    let mut b = DVector::<f64>::zeros(2 * n);
    for (i, (s, d)) in src.iter().zip(dst).enumerate() {
        a[(2 * i, 0)] = s[0];
        a[(2 * i, 1)] = s[1];
        a[(2 * i, 2)] = 1.0;
        a[(2 * i + 1, 3)] = s[0];
        a[(2 * i + 1, 4)] = s[1];
        a[(2 * i + 1, 5)] = 1.0;
        b[2 * i] = d[0];
        b[2 * i + 1] = d[1];
    }
    let x = solve_least_squares(a, b, "the source points lie on one line")?;
    let transform = Affine2 {
        m: [[x[0], x[1], x[2]], [x[3], x[4], x[5]]],
    };
    let residuals = residuals(&transform, src, dst);
    Ok(AffineFit {
        rms: rms(&residuals),
        transform,
        residuals,
    })
}

/// Solves `a x ≈ b` by SVD, refusing a rank-deficient system.
pub(crate) fn solve_least_squares(
    a: DMatrix<f64>,
    b: DVector<f64>,
    degenerate: &'static str,
) -> Result<DVector<f64>, CalibrationError> {
    let cols = a.ncols();
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(CalibrationError::NotFinite);
    }
    let svd = a.svd(true, true);
    let s_max = svd.singular_values.max();
    let s_min = svd.singular_values.min();
    // Relative conditioning: point sets spanning a few pixels in a 640 px image are fine,
    // collinear or repeated points are not.
    if svd.singular_values.len() < cols || s_max <= 0.0 || s_min / s_max < 1e-9 {
        return Err(CalibrationError::Degenerate {
            problem: degenerate,
        });
    }
    svd.solve(&b, 0.0)
        .map_err(|_| CalibrationError::Degenerate {
            problem: degenerate,
        })
        .map(|x| x.column(0).into_owned())
}

/// OpenCV's three-point `getAffineTransform` (exact through the first three pairs), for
/// comparison with [`fit_affine`].
pub fn opencv_three_point_affine(
    src: &[[f64; 2]; 3],
    dst: &[[f64; 2]; 3],
) -> Result<Affine2, VisionError> {
    let pts = |p: &[[f64; 2]; 3]| -> Vector<Point2f> {
        p.iter()
            .map(|q| Point2f::new(q[0] as f32, q[1] as f32))
            .collect()
    };
    let m = opencv::imgproc::get_affine_transform(&pts(src), &pts(dst))
        .doing("computing getAffineTransform")?;
    let mut out = [[0.0; 3]; 2];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = *m
                .at_2d::<f64>(r as i32, c as i32)
                .doing("reading getAffineTransform's result")?;
        }
    }
    Ok(Affine2 { m: out })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_points_give_the_exact_map_and_zero_residuals() {
        let t = Affine2 {
            m: [[0.926, -0.0016, -3.20], [-0.0098, 0.933, 41.6]],
        };
        let src = [[10.0, 20.0], [600.0, 30.0], [620.0, 470.0], [15.0, 460.0]];
        let dst: Vec<_> = src.iter().map(|p| t.apply(*p)).collect();
        let fit = fit_affine(&src, &dst).unwrap();
        for (r, row) in fit.transform.m.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                assert!((v - t.m[r][c]).abs() < 1e-9, "{:?}", fit.transform);
            }
        }
        assert!(fit.rms < 1e-9);
        let inv = t.inverse().unwrap();
        let back = inv.apply(t.apply([123.0, 45.0]));
        assert!((back[0] - 123.0).abs() < 1e-9 && (back[1] - 45.0).abs() < 1e-9);
    }

    #[test]
    fn collinear_or_too_few_points_are_refused() {
        let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]];
        assert!(matches!(
            fit_affine(&line, &line),
            Err(CalibrationError::Degenerate { .. })
        ));
        assert!(matches!(
            fit_affine(&line[..2], &line[..2]),
            Err(CalibrationError::TooFewPoints {
                needed: 3,
                got: 2,
                ..
            })
        ));
        assert!(matches!(
            fit_affine(&line, &line[..3]),
            Err(CalibrationError::MismatchedPoints { .. })
        ));
    }

    #[test]
    fn opencv_three_point_matches_on_exact_points() {
        let t = Affine2 {
            m: [[1.1, 0.1, 5.0], [-0.2, 0.9, -7.0]],
        };
        let src = [[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]];
        let dst = [t.apply(src[0]), t.apply(src[1]), t.apply(src[2])];
        let cv = opencv_three_point_affine(&src, &dst).unwrap();
        for p in [[50.0, 50.0], [300.0, -20.0]] {
            let (a, b) = (cv.apply(p), t.apply(p));
            assert!((a[0] - b[0]).abs() < 1e-3 && (a[1] - b[1]).abs() < 1e-3);
        }
    }
}
