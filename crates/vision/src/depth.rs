//! Depth: raw Kinect values to millimetres through a lookup table (paper eq. 4 costs a `tan`
//! per pixel otherwise), registration of the depth image onto the RGB image's pixels, and the
//! height of every pixel above the board.

use super::affine::Affine2;
use super::{CvContext, VisionError};
use opencv::core::{Mat, Rect, Scalar, Size, ToInputArray};
use opencv::imgproc;

/// Largest raw value a 10-bit Kinect reports; the sensor saturates there when it has no
/// reading, so it counts as "no reading" like 0.
pub const RAW_NO_READING_HIGH: u16 = 1023;

/// Eq. 4 on a fractional raw value, in millimetres.
pub fn raw_to_mm(raw: f64) -> f64 {
    1000.0 * 0.1236 * (raw / 2842.5 + 1.1863).tan()
}

/// Whether a raw value is a reading (neither 0 nor the saturated top value).
pub fn is_reading(raw: u16) -> bool {
    raw > 0 && raw < RAW_NO_READING_HIGH
}

/// Raw depth to millimetres for every 10-bit value; NaN where there is no reading.
#[derive(Debug, Clone)]
pub struct DepthLut {
    mm: Vec<f32>,
}

impl DepthLut {
    /// The table for eq. 4.
    pub fn new() -> Self {
        let mm = (0..=RAW_NO_READING_HIGH)
            .map(|raw| {
                if is_reading(raw) {
                    raw_to_mm(f64::from(raw)) as f32
                } else {
                    f32::NAN
                }
            })
            .collect();
        DepthLut { mm }
    }

    /// Millimetres for a raw value (NaN when it is no reading or above 10 bits).
    pub fn mm(&self, raw: u16) -> f32 {
        self.mm.get(usize::from(raw)).copied().unwrap_or(f32::NAN)
    }
}

impl Default for DepthLut {
    fn default() -> Self {
        Self::new()
    }
}

/// The depth image resampled onto the RGB pixels of `roi` through the depth-to-RGB affine
/// (nearest neighbour, so no reading stays no reading and no depth is invented between a block
/// and the board). Returns a `CV_16UC1` image of the size of `roi`.
pub fn register_depth(
    depth: &impl ToInputArray,
    depth_to_rgb: &Affine2,
    roi: Rect,
) -> Result<Mat, VisionError> {
    // Shift the target so pixel (roi.x, roi.y) of the RGB image lands at (0, 0).
    let mut m = *depth_to_rgb;
    m.m[0][2] -= f64::from(roi.x);
    m.m[1][2] -= f64::from(roi.y);
    let mut out = Mat::default();
    imgproc::warp_affine(
        depth,
        &mut out,
        &m.to_mat()?,
        Size::new(roi.width, roi.height),
        imgproc::INTER_NEAREST,
        opencv::core::BORDER_CONSTANT,
        Scalar::all(0.0),
    )
    .doing("registering depth onto the RGB image")?;
    Ok(out)
}

/// Least-squares plane `h = a u + b v + c` through samples, two rounds, the second without
/// the samples the first left more than `outlier_mm` off. `None` with too few samples.
pub fn fit_plane(samples: &[(f32, f32, f32)], outlier_mm: f32) -> Option<[f64; 3]> {
    let mut plane = solve_plane(samples.iter().copied())?;
    for _ in 0..2 {
        let kept = samples.iter().copied().filter(|&(u, v, h)| {
            let p = plane[0] * f64::from(u) + plane[1] * f64::from(v) + plane[2];
            (f64::from(h) - p).abs() <= f64::from(outlier_mm)
        });
        plane = solve_plane(kept)?;
    }
    Some(plane)
}

fn solve_plane(samples: impl Iterator<Item = (f32, f32, f32)>) -> Option<[f64; 3]> {
    // Normal equations of [u v 1] x = h, centred for conditioning.
    let pts: Vec<(f64, f64, f64)> = samples
        .map(|(u, v, h)| (f64::from(u), f64::from(v), f64::from(h)))
        .collect();
    if pts.len() < 30 {
        return None;
    }
    let n = pts.len() as f64;
    let (mu, mv) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (mut suu, mut suv, mut svv, mut suh, mut svh, mut sh) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(u, v, h) in &pts {
        let (du, dv) = (u - mu, v - mv);
        suu += du * du;
        suv += du * dv;
        svv += dv * dv;
        suh += du * h;
        svh += dv * h;
        sh += h;
    }
    let det = suu * svv - suv * suv;
    if det.abs() < 1e-9 {
        return None;
    }
    let a = (suh * svv - svh * suv) / det;
    let b = (svh * suu - suh * suv) / det;
    let c = sh / n - a * mu - b * mv;
    Some([a, b, c])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lut_matches_eq4_and_marks_no_reading() {
        let lut = DepthLut::new();
        assert!((f64::from(lut.mm(724)) - raw_to_mm(724.0)).abs() < 1e-3);
        assert!((f64::from(lut.mm(724)) - 947.0).abs() < 2.0);
        assert!(lut.mm(0).is_nan());
        assert!(lut.mm(1023).is_nan());
        assert!(lut.mm(2047).is_nan());
    }

    #[test]
    fn registration_moves_depth_onto_rgb_pixels() {
        use opencv::prelude::*;
        let mut raw = vec![0u16; 20 * 10];
        raw[3 * 20 + 5] = 700;
        let depth = Mat::new_rows_cols_with_data::<u16>(10, 20, &raw).unwrap();
        // Depth pixel (5, 3) is RGB pixel (7, 4); the ROI starts at (1, 1).
        let shift = Affine2 {
            m: [[1.0, 0.0, 2.0], [0.0, 1.0, 1.0]],
        };
        let reg = register_depth(&depth, &shift, Rect::new(1, 1, 15, 8)).unwrap();
        assert_eq!((reg.cols(), reg.rows()), (15, 8));
        assert_eq!(*reg.at_2d::<u16>(3, 6).unwrap(), 700);
        let total: u32 = reg
            .data_typed::<u16>()
            .unwrap()
            .iter()
            .map(|v| u32::from(*v))
            .sum();
        assert_eq!(total, 700, "nearest neighbour: no depth invented");
    }

    #[test]
    fn plane_fit_ignores_outliers() {
        let mut s = Vec::new();
        for u in 0..20 {
            for v in 0..20 {
                let h = 0.1 * u as f32 - 0.05 * v as f32 + 3.0;
                // A block standing on a quarter of the samples.
                let h = if u < 6 && v < 6 { h + 38.0 } else { h };
                s.push((u as f32 * 10.0, v as f32 * 10.0, h));
            }
        }
        let p = fit_plane(&s, 5.0).unwrap();
        assert!(
            (p[0] - 0.01).abs() < 1e-6 && (p[1] + 0.005).abs() < 1e-6,
            "{p:?}"
        );
        assert!((p[2] - 3.0).abs() < 1e-4);
        assert!(fit_plane(&s[..10], 5.0).is_none());
    }
}
