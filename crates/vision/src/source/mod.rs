//! Camera sources: anything that yields [`Frame`]s. Files (one RGB PNG and one 16-bit depth
//! PNG), a directory of recorded pairs played in a loop, live cameras through OpenCV's
//! `VideoCapture` (a V4L2 RGB camera; an OpenNI2 depth camera with both streams), and the
//! simulated Kinect (its adapter lives with the simulator). Every failure is a
//! [`CameraError`] that says what to do, never a panic: the console shows it and carries on.

mod files;
mod live;

pub use files::{
    DirectorySource, FileSource, Recorder, read_depth_png, read_pair, read_rgb_png, write_pair,
};
pub use live::{LiveCamera, LiveKind};

use super::frame::Frame;
use std::path::PathBuf;

/// Something that produces RGB-D frames.
pub trait FrameSource: Send {
    /// The next frame; an error when the source has none to give (a missing or broken
    /// file, an unplugged camera). A source that failed may work on the next call.
    fn next_frame(&mut self) -> Result<Frame, CameraError>;
    /// What this source is, for the console ("files ex0_rgb.png + ex0_depth16.png").
    fn describe(&self) -> String;
}

/// Why a camera source has no frame.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CameraError {
    /// A file is not there.
    #[error("\"{path}\" does not exist. Check the path")]
    FileMissing {
        /// The file.
        path: PathBuf,
    },
    /// A file is there but is not a readable image.
    #[error("\"{path}\" is not a readable PNG ({reason}). Re-record or replace it")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// An image has the wrong pixel type.
    #[error("\"{path}\": expected {expected}, got {got}")]
    WrongFormat {
        /// The file.
        path: PathBuf,
        /// What it should be.
        expected: &'static str,
        /// What it is.
        got: String,
    },
    /// The RGB and depth images differ in size.
    #[error(
        "\"{path}\" is {got_w}x{got_h} but its pair is {expected_w}x{expected_h}. RGB and depth must be the same size"
    )]
    WrongSize {
        /// The file.
        path: PathBuf,
        /// The pair's width.
        expected_w: u32,
        /// The pair's height.
        expected_h: u32,
        /// This file's width.
        got_w: u32,
        /// This file's height.
        got_h: u32,
    },
    /// A directory has no frame pairs to play.
    #[error(
        "\"{dir}\" has no frame pairs (NAME_rgb.png with NAME_depth16.png, or rgb.png with depth16.png, also one level down). Record some, or pick another directory"
    )]
    NoPairs {
        /// The directory.
        dir: PathBuf,
    },
    /// A directory cannot be listed.
    #[error("cannot list \"{dir}\": {source}")]
    DirUnreadable {
        /// The directory.
        dir: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A recording could not be written.
    #[error("cannot write \"{path}\": {reason}. Nothing was overwritten")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// No camera answers at that device.
    #[error(
        "no {backend} camera at \"{device}\". Check it is plugged in, that the device exists and that you may open it"
    )]
    DeviceNotFound {
        /// The device (path or index).
        device: String,
        /// The capture backend.
        backend: &'static str,
    },
    /// This OpenCV cannot talk to such a camera.
    #[error(
        "this OpenCV was built without {backend} support, so it cannot open \"{device}\". Install an OpenCV with {backend}, or use files"
    )]
    BackendMissing {
        /// The device.
        device: String,
        /// The capture backend.
        backend: &'static str,
    },
    /// A camera that was working stopped delivering frames.
    #[error(
        "the camera \"{device}\" stopped after {frames} frames (unplugged or the stream ended). Reconnect it and reopen the source"
    )]
    Stopped {
        /// The device.
        device: String,
        /// Frames it delivered before.
        frames: u64,
    },
    /// OpenCV failed unexpectedly.
    #[error("OpenCV failed while {doing}: {source}")]
    OpenCv {
        /// What armlab was doing.
        doing: &'static str,
        /// OpenCV's error.
        source: opencv::Error,
    },
}

/// Attaches what armlab was doing to an OpenCV error.
pub(crate) trait CamContext<T> {
    fn cam(self, doing: &'static str) -> Result<T, CameraError>;
}

impl<T> CamContext<T> for opencv::Result<T> {
    fn cam(self, doing: &'static str) -> Result<T, CameraError> {
        self.map_err(|source| CameraError::OpenCv { doing, source })
    }
}
