//! The overlay: the frame with each detected block's contour drawn in the colour it was
//! detected as (paper Fig. 3: a wrong colour shows at a glance), its level beside it, and a
//! question mark where the colour is a guess.

use super::detect::{Detection, FoundBy};
use super::frame::Frame;
use super::{CvContext, VisionError};
use opencv::core::{Mat, Point, Scalar, Vec3b, Vector};
use opencv::imgproc;
use std::path::Path;

/// The frame as a BGR image with the detections drawn on it.
pub fn draw_overlay(frame: &Frame, detections: &[Detection]) -> Result<Mat, VisionError> {
    let rgb =
        Mat::new_rows_cols_with_bytes::<Vec3b>(frame.height as i32, frame.width as i32, &frame.rgb)
            .doing("wrapping the RGB frame")?;
    let mut img = Mat::default();
    imgproc::cvt_color_def(&rgb, &mut img, imgproc::COLOR_RGB2BGR)
        .doing("converting the overlay to BGR")?;
    for d in detections {
        let [b, g, r] = d.color.overlay_bgr();
        let colour = Scalar::new(f64::from(b), f64::from(g), f64::from(r), 0.0);
        let outline: Vector<Point> = d.contour.iter().map(|p| Point::new(p[0], p[1])).collect();
        let mut one = Vector::<Vector<Point>>::new();
        one.push(outline);
        imgproc::draw_contours(
            &mut img,
            &one,
            0,
            colour,
            2,
            imgproc::LINE_8,
            &opencv::core::no_array(),
            0,
            Point::new(0, 0),
        )
        .doing("drawing a contour")?;
        let guess = if d.found_by == FoundBy::Depth {
            "?"
        } else {
            ""
        };
        let label = format!("{}{guess}", d.level);
        let at = Point::new(d.pixel[0] as i32 - 4, d.pixel[1] as i32 + 4);
        imgproc::put_text(
            &mut img,
            &label,
            at,
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.4,
            colour,
            1,
            imgproc::LINE_AA,
            false,
        )
        .doing("labelling a block")?;
    }
    Ok(img)
}

/// Draws the overlay and writes it as a PNG.
pub fn write_overlay(
    frame: &Frame,
    detections: &[Detection],
    path: &Path,
) -> Result<(), VisionError> {
    let img = draw_overlay(frame, detections)?;
    let ok =
        opencv::imgcodecs::imwrite(path, &img, &Vector::new()).doing("writing the overlay PNG")?;
    if !ok {
        return Err(VisionError::BadImage {
            what: "overlay",
            expected: format!("a writable PNG path, \"{}\"", path.display()),
            got: "OpenCV could not write it".into(),
        });
    }
    Ok(())
}
