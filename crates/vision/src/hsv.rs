//! HSV colour thresholds (OpenCV's ranges: hue 0-179, saturation and value 0-255).

use super::{CvContext, VisionError};
use opencv::core::{Mat, Scalar};
use opencv::prelude::*;
use opencv::{core, imgproc};
use serde::{Deserialize, Serialize};

/// An inclusive box in HSV space. A hue range whose `lo` exceeds its `hi` wraps through 0
/// (red sits on both ends of the hue circle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HsvRange {
    /// Lower bounds: hue, saturation, value.
    pub lo: [u8; 3],
    /// Upper bounds: hue, saturation, value.
    pub hi: [u8; 3],
}

fn in_range(hsv: &Mat, lo: [u8; 3], hi: [u8; 3], out: &mut Mat) -> Result<(), VisionError> {
    let s = |v: [u8; 3]| Scalar::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]), 0.0);
    core::in_range(hsv, &s(lo), &s(hi), out).doing("thresholding in HSV")
}

/// The mask (255 inside, 0 outside) of the pixels of an HSV image inside any of `ranges`.
pub fn hsv_ranges_mask(hsv: &Mat, ranges: &[HsvRange], mask: &mut Mat) -> Result<(), VisionError> {
    let mut one = Mat::default();
    for (i, r) in ranges.iter().enumerate() {
        let target: &mut Mat = if i == 0 { &mut *mask } else { &mut one };
        range_mask(hsv, r, target)?;
        if i > 0 {
            let mut joined = Mat::default();
            core::bitwise_or_def(&*mask, &one, &mut joined).doing("joining colour ranges")?;
            *mask = joined;
        }
    }
    if ranges.is_empty() {
        *mask = Mat::zeros(hsv.rows(), hsv.cols(), core::CV_8UC1)
            .doing("making an empty mask")?
            .to_mat()
            .doing("making an empty mask")?;
    }
    Ok(())
}

/// One range on an HSV image, wrapping the hue when `lo` exceeds `hi`.
fn range_mask(hsv: &Mat, range: &HsvRange, mask: &mut Mat) -> Result<(), VisionError> {
    if range.lo[0] <= range.hi[0] {
        in_range(hsv, range.lo, range.hi, mask)
    } else {
        let mut low = Mat::default();
        let mut high = Mat::default();
        in_range(hsv, [0, range.lo[1], range.lo[2]], range.hi, &mut low)?;
        in_range(hsv, range.lo, [179, range.hi[1], range.hi[2]], &mut high)?;
        core::bitwise_or_def(&low, &high, mask).doing("joining a wrapped hue range")
    }
}

/// The mask (255 inside, 0 outside) of the pixels of a BGR image inside `range`.
pub fn hsv_mask(bgr: &Mat, range: &HsvRange) -> Result<Mat, VisionError> {
    if bgr.channels() != 3 {
        return Err(VisionError::BadImage {
            what: "colour frame",
            expected: "3 channels (BGR)".into(),
            got: format!("{} channels", bgr.channels()),
        });
    }
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(bgr, &mut hsv, imgproc::COLOR_BGR2HSV).doing("converting BGR to HSV")?;
    let mut mask = Mat::default();
    range_mask(&hsv, range, &mut mask)?;
    Ok(mask)
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{CV_8UC3, Rect};

    /// A grey frame with a red and a blue block drawn on it.
    fn synthetic_frame() -> Mat {
        let mut img = Mat::new_rows_cols_with_default(
            120,
            160,
            CV_8UC3,
            Scalar::new(128.0, 128.0, 128.0, 0.0),
        )
        .unwrap();
        let red = Scalar::new(30.0, 20.0, 200.0, 0.0); // BGR
        let blue = Scalar::new(200.0, 60.0, 20.0, 0.0);
        imgproc::rectangle(
            &mut img,
            Rect::new(10, 10, 30, 20),
            red,
            imgproc::FILLED,
            imgproc::LINE_8,
            0,
        )
        .unwrap();
        imgproc::rectangle(
            &mut img,
            Rect::new(80, 50, 25, 25),
            blue,
            imgproc::FILLED,
            imgproc::LINE_8,
            0,
        )
        .unwrap();
        img
    }

    #[test]
    fn red_threshold_finds_exactly_the_red_block() {
        let img = synthetic_frame();
        // Red wraps through hue 0.
        let red = HsvRange {
            lo: [170, 120, 80],
            hi: [8, 255, 255],
        };
        let mask = hsv_mask(&img, &red).unwrap();
        assert_eq!(core::count_non_zero(&mask).unwrap(), 30 * 20);
        assert_eq!(*mask.at_2d::<u8>(20, 20).unwrap(), 255);
        assert_eq!(*mask.at_2d::<u8>(60, 90).unwrap(), 0);
        let blue = HsvRange {
            lo: [100, 120, 80],
            hi: [130, 255, 255],
        };
        let mask = hsv_mask(&img, &blue).unwrap();
        assert_eq!(core::count_non_zero(&mask).unwrap(), 25 * 25);
    }

    #[test]
    fn grey_frame_has_no_colour() {
        let img = Mat::new_rows_cols_with_default(10, 10, CV_8UC3, Scalar::all(128.0)).unwrap();
        let any = HsvRange {
            lo: [0, 60, 0],
            hi: [179, 255, 255],
        };
        assert_eq!(
            core::count_non_zero(&hsv_mask(&img, &any).unwrap()).unwrap(),
            0
        );
        let gray = Mat::new_rows_cols_with_default(10, 10, opencv::core::CV_8UC1, Scalar::all(0.0))
            .unwrap();
        assert!(matches!(
            hsv_mask(&gray, &any),
            Err(VisionError::BadImage { .. })
        ));
    }
}
