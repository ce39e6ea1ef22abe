//! HSV tuning: one colour's mask over a frame, cleaned the way the paper's detector cleans it
//! (erosion, then closing, with the kernels of `colors.toml`), the blobs left in it, and the
//! HSV value of one pixel (paper Fig. 2). The console's HSV screen shows these live while the
//! operator moves a colour's bounds.

use super::colors::DetectorParams;
use super::frame::Frame;
use super::hsv::{HsvRange, hsv_ranges_mask};
use super::{CvContext, VisionError};
use opencv::core::{Mat, Point, Size, Vec3b, Vector};
use opencv::imgproc;
use opencv::prelude::*;

/// One connected region of a cleaned mask.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Centroid, RGB pixels.
    pub centre_px: [f64; 2],
    /// Area, pixels.
    pub area_px: f64,
}

/// A colour's mask over a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorMask {
    /// Width of the frame.
    pub width: u32,
    /// Height of the frame.
    pub height: u32,
    /// 255 where the pixel is inside the ranges, 0 elsewhere, before cleaning.
    pub raw: Vec<u8>,
    /// The same after erosion and closing.
    pub cleaned: Vec<u8>,
    /// The cleaned mask's blobs of at least the minimum area, largest first.
    pub blobs: Vec<Blob>,
}

fn rgb_mat(frame: &Frame) -> Result<Mat, VisionError> {
    let expected = (frame.width * frame.height * 3) as usize;
    if frame.rgb.len() != expected {
        return Err(VisionError::BadImage {
            what: "colour frame",
            expected: format!("{expected} bytes ({}x{} RGB)", frame.width, frame.height),
            got: format!("{} bytes", frame.rgb.len()),
        });
    }
    let m =
        Mat::new_rows_cols_with_bytes::<Vec3b>(frame.height as i32, frame.width as i32, &frame.rgb)
            .doing("wrapping the RGB frame")?;
    m.try_clone().doing("copying the RGB frame")
}

fn square(n: u8) -> Result<Mat, VisionError> {
    let n = i32::from(n.max(1));
    imgproc::get_structuring_element(imgproc::MORPH_RECT, Size::new(n, n), Point::new(-1, -1))
        .doing("making a morphology kernel")
}

/// The frame converted to OpenCV's HSV (hue 0-179).
pub fn frame_hsv(frame: &Frame) -> Result<Mat, VisionError> {
    let rgb = rgb_mat(frame)?;
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(&rgb, &mut hsv, imgproc::COLOR_RGB2HSV).doing("converting to HSV")?;
    Ok(hsv)
}

/// The mask of `ranges` over `frame`, cleaned with the detector's kernels, and its blobs of at
/// least `min_area_px` pixels.
pub fn color_mask(
    frame: &Frame,
    ranges: &[HsvRange],
    params: &DetectorParams,
    min_area_px: f64,
) -> Result<ColorMask, VisionError> {
    let hsv = frame_hsv(frame)?;
    let mut raw = Mat::default();
    hsv_ranges_mask(&hsv, ranges, &mut raw)?;
    let mut eroded = Mat::default();
    imgproc::erode_def(&raw, &mut eroded, &square(params.erode_px)?).doing("eroding the mask")?;
    let mut cleaned = Mat::default();
    imgproc::morphology_ex_def(
        &eroded,
        &mut cleaned,
        imgproc::MORPH_CLOSE,
        &square(params.close_px)?,
    )
    .doing("closing the mask")?;
    let mut contours = Vector::<Vector<Point>>::new();
    imgproc::find_contours_def(
        &cleaned,
        &mut contours,
        imgproc::RETR_EXTERNAL,
        imgproc::CHAIN_APPROX_SIMPLE,
    )
    .doing("finding the mask's blobs")?;
    let mut blobs = Vec::new();
    for c in contours {
        let m = imgproc::moments(&c, false).doing("taking a blob's moments")?;
        if m.m00 >= min_area_px.max(1.0) {
            blobs.push(Blob {
                centre_px: [m.m10 / m.m00, m.m01 / m.m00],
                area_px: m.m00,
            });
        }
    }
    blobs.sort_by(|a, b| b.area_px.total_cmp(&a.area_px));
    let bytes = |m: &Mat| -> Result<Vec<u8>, VisionError> {
        Ok(m.data_bytes().doing("reading a mask")?.to_vec())
    };
    Ok(ColorMask {
        width: frame.width,
        height: frame.height,
        raw: bytes(&raw)?,
        cleaned: bytes(&cleaned)?,
        blobs,
    })
}

/// OpenCV's HSV value (hue 0-179, saturation and value 0-255) of pixel (u, v); `None` off the
/// image.
pub fn hsv_at(frame: &Frame, u: f64, v: f64) -> Option<[u8; 3]> {
    if !(u >= 0.0 && v >= 0.0 && u < f64::from(frame.width) && v < f64::from(frame.height)) {
        return None;
    }
    let i = (v as usize * frame.width as usize + u as usize) * 3;
    let px: [u8; 3] = frame.rgb.get(i..i + 3)?.try_into().ok()?;
    let one = Mat::new_rows_cols_with_bytes::<Vec3b>(1, 1, &px).ok()?;
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(&one, &mut hsv, imgproc::COLOR_RGB2HSV).ok()?;
    let p = hsv.at_2d::<Vec3b>(0, 0).ok()?;
    Some([p[0], p[1], p[2]])
}

/// Whether an HSV value falls inside a range (wrapping the hue when `lo` exceeds `hi`).
pub fn range_contains(r: &HsvRange, hsv: [u8; 3]) -> bool {
    let hue = if r.lo[0] <= r.hi[0] {
        (r.lo[0]..=r.hi[0]).contains(&hsv[0])
    } else {
        hsv[0] >= r.lo[0] || hsv[0] <= r.hi[0]
    };
    hue && (r.lo[1]..=r.hi[1]).contains(&hsv[1]) && (r.lo[2]..=r.hi[2]).contains(&hsv[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DetectorParams {
        DetectorParams {
            block_size_mm: 38.0,
            max_level: 8,
            erode_px: 3,
            close_px: 5,
            min_face_side_mm: 26.0,
            max_face_side_mm: 52.0,
            min_color_fraction: 0.3,
            registration_slack_px: 2,
        }
    }

    /// A grey frame with two red squares (20 and 10 px) and one red speck.
    fn frame() -> Frame {
        let mut f = Frame::blank(80, 60);
        for p in f.rgb.chunks_mut(3) {
            p.copy_from_slice(&[120, 120, 120]);
        }
        let mut paint = |x0: u32, y0: u32, n: u32| {
            for v in y0..y0 + n {
                for u in x0..x0 + n {
                    let i = ((v * 80 + u) * 3) as usize;
                    f.rgb[i..i + 3].copy_from_slice(&[210, 20, 30]);
                }
            }
        };
        paint(5, 5, 20);
        paint(50, 30, 10);
        paint(70, 5, 1);
        f
    }

    #[test]
    fn mask_counts_blobs_the_cleaning_keeps() {
        let red = [HsvRange {
            lo: [170, 120, 80],
            hi: [8, 255, 255],
        }];
        let m = color_mask(&frame(), &red, &params(), 40.0).unwrap();
        assert_eq!(m.raw.iter().filter(|&&p| p == 255).count(), 400 + 100 + 1);
        // The speck is eroded away; both squares survive the cleaning: two blobs, the
        // larger first.
        assert_eq!(m.blobs.len(), 2, "{:?}", m.blobs);
        assert!(
            (m.blobs[0].centre_px[0] - 14.5).abs() < 0.6,
            "{:?}",
            m.blobs
        );
        assert_eq!(m.cleaned[(70 + 5 * 80) as usize], 0, "the speck is gone");
        let none = color_mask(&frame(), &red, &params(), 500.0).unwrap();
        assert!(none.blobs.is_empty());
    }

    #[test]
    fn hsv_under_a_pixel_is_opencvs() {
        let f = frame();
        let red = hsv_at(&f, 10.0, 10.0).unwrap();
        assert!(red[0] >= 175 || red[0] <= 2, "{red:?}");
        assert!(red[1] > 200 && red[2] == 210, "{red:?}");
        assert_eq!(hsv_at(&f, 40.0, 50.0).unwrap(), [0, 0, 120]);
        assert_eq!(hsv_at(&f, 80.0, 0.0), None);
        let r = HsvRange {
            lo: [170, 120, 80],
            hi: [8, 255, 255],
        };
        assert!(range_contains(&r, red));
        assert!(!range_contains(&r, [0, 0, 120]));
        assert!(range_contains(&r, [5, 130, 90]) && !range_contains(&r, [9, 130, 90]));
    }
}
