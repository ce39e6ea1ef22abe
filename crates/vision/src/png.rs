//! Frames to PNG files in the format of the real Kinect frames in `shared/data/kinect/`:
//! `rgb.png` 8-bit colour, `depth16.png` 16-bit grey holding the raw 10-bit depth shifted
//! left by 6 bits. Written with OpenCV's imgcodecs, to a temporary file then renamed, so a
//! failed write never leaves half a file.

use crate::Frame;
use opencv::core::{CV_8UC3, CV_16UC1, Mat, Scalar, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;
use std::path::{Path, PathBuf};

/// Why a frame could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PngError {
    /// OpenCV failed.
    #[error("cannot write \"{path}\": OpenCV said {source}")]
    OpenCv {
        /// The file.
        path: PathBuf,
        /// What OpenCV said.
        source: opencv::Error,
    },
    /// OpenCV declined to write the file.
    #[error(
        "cannot write \"{path}\": the image encoder refused it; check the directory exists and is writable"
    )]
    Refused {
        /// The file.
        path: PathBuf,
    },
    /// The file could not be moved into place.
    #[error("cannot write \"{path}\": {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
}

/// The colour image as an OpenCV BGR matrix.
pub fn rgb_mat(frame: &Frame) -> opencv::Result<Mat> {
    let mut m = Mat::new_rows_cols_with_default(
        frame.height as i32,
        frame.width as i32,
        CV_8UC3,
        Scalar::all(0.0),
    )?;
    let dst = m.data_bytes_mut()?;
    for (d, s) in dst.chunks_exact_mut(3).zip(frame.rgb.chunks_exact(3)) {
        d.copy_from_slice(&[s[2], s[1], s[0]]);
    }
    Ok(m)
}

/// The depth image as a 16-bit matrix of raw << 6, like the real files.
pub fn depth16_mat(frame: &Frame) -> opencv::Result<Mat> {
    let mut m = Mat::new_rows_cols_with_default(
        frame.height as i32,
        frame.width as i32,
        CV_16UC1,
        Scalar::all(0.0),
    )?;
    let dst = m.data_typed_mut::<u16>()?;
    for (d, s) in dst.iter_mut().zip(&frame.depth_raw) {
        *d = (*s).min(1023) << 6;
    }
    Ok(m)
}

fn write(path: &Path, m: &Mat) -> Result<(), PngError> {
    let ext = path
        .extension()
        .map_or("png".into(), |e| e.to_string_lossy().into_owned());
    let tmp = path.with_extension(format!("tmp-{}.{ext}", std::process::id()));
    let ok = imgcodecs::imwrite(&tmp, m, &Vector::new()).map_err(|source| PngError::OpenCv {
        path: path.to_path_buf(),
        source,
    })?;
    if !ok {
        let _ = std::fs::remove_file(&tmp);
        return Err(PngError::Refused {
            path: path.to_path_buf(),
        });
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        PngError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// Writes the colour image.
pub fn write_rgb_png(path: &Path, frame: &Frame) -> Result<(), PngError> {
    let m = rgb_mat(frame).map_err(|source| PngError::OpenCv {
        path: path.to_path_buf(),
        source,
    })?;
    write(path, &m)
}

/// Writes the depth image (raw << 6, 16-bit).
pub fn write_depth_png(path: &Path, frame: &Frame) -> Result<(), PngError> {
    let m = depth16_mat(frame).map_err(|source| PngError::OpenCv {
        path: path.to_path_buf(),
        source,
    })?;
    write(path, &m)
}
