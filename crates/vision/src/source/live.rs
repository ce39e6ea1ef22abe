//! Live cameras through OpenCV's `VideoCapture`: a V4L2 RGB camera (no depth: the detector
//! falls back to colour alone), an OpenNI2 depth camera (Kinect, Xtion) with its colour and
//! depth streams, and an image sequence played as a camera (it ends like an unplugged one,
//! which is how the "camera stopped" path is tested without hardware).

use super::files::quiet_opencv;
use super::{CamContext, CameraError, FrameSource};
use crate::frame::{Frame, m_to_raw_depth};
use opencv::core::Mat;
use opencv::imgproc;
use opencv::prelude::*;
use opencv::videoio::{self, VideoCapture};
use std::time::Instant;

/// Which kind of live camera.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LiveKind {
    /// A V4L2 colour camera: `/dev/videoN` or an index.
    V4l2,
    /// An OpenNI2 RGB-D camera, by index.
    OpenNi2,
    /// Numbered image files (`frame-%04d.png`) played as a camera.
    ImageSequence,
}

impl LiveKind {
    fn backend(&self) -> &'static str {
        match self {
            LiveKind::V4l2 => "V4L2",
            LiveKind::OpenNi2 => "OpenNI2",
            LiveKind::ImageSequence => "image sequence",
        }
    }
}

/// A live camera.
pub struct LiveCamera {
    cap: VideoCapture,
    kind: LiveKind,
    device: String,
    frames: u64,
    opened: Instant,
    /// Millimetres (OpenNI2's depth unit) to the raw 10-bit Kinect value, 0..=10 m.
    mm_to_raw: Vec<u16>,
}

impl std::fmt::Debug for LiveCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveCamera")
            .field("kind", &self.kind)
            .field("device", &self.device)
            .field("frames", &self.frames)
            .finish()
    }
}

impl LiveCamera {
    /// Opens a V4L2 camera: a device path (`/dev/video0`) or an index (`0`).
    pub fn open_v4l2(device: &str) -> Result<LiveCamera, CameraError> {
        quiet_opencv();
        let cap = match device.parse::<i32>() {
            Ok(index) => VideoCapture::new(index, videoio::CAP_V4L2),
            Err(_) => {
                if !std::path::Path::new(device).exists() {
                    return Err(CameraError::DeviceNotFound {
                        device: device.to_string(),
                        backend: "V4L2",
                    });
                }
                VideoCapture::from_file(device, videoio::CAP_V4L2)
            }
        }
        .cam("opening a V4L2 camera")?;
        let mut cam = Self::opened(cap, LiveKind::V4l2, device)?;
        // Ask for the Kinect's size; a camera that cannot keeps its own.
        let _ = cam.cap.set(videoio::CAP_PROP_FRAME_WIDTH, 640.0);
        let _ = cam.cap.set(videoio::CAP_PROP_FRAME_HEIGHT, 480.0);
        Ok(cam)
    }

    /// Opens the `index`-th OpenNI2 camera with its colour and depth streams. Hardware
    /// registration stays off: the calibration's depth-to-RGB affine registers the depth.
    pub fn open_openni2(index: i32) -> Result<LiveCamera, CameraError> {
        quiet_opencv();
        let device = format!("OpenNI2 #{index}");
        if !videoio::has_backend(videoio::VideoCaptureAPIs::CAP_OPENNI2).unwrap_or(false) {
            return Err(CameraError::BackendMissing {
                device,
                backend: "OpenNI2",
            });
        }
        let cap =
            VideoCapture::new(index, videoio::CAP_OPENNI2).cam("opening an OpenNI2 camera")?;
        Self::opened(cap, LiveKind::OpenNi2, &device)
    }

    /// Plays numbered images (a printf pattern such as `dir/frame-%04d_rgb.png`) as a colour
    /// camera that stops after the last one.
    pub fn open_image_sequence(pattern: &str) -> Result<LiveCamera, CameraError> {
        quiet_opencv();
        let cap = VideoCapture::from_file(pattern, videoio::CAP_IMAGES)
            .cam("opening an image sequence")?;
        Self::opened(cap, LiveKind::ImageSequence, pattern)
    }

    fn opened(cap: VideoCapture, kind: LiveKind, device: &str) -> Result<LiveCamera, CameraError> {
        if !cap.is_opened().unwrap_or(false) {
            return Err(CameraError::DeviceNotFound {
                device: device.to_string(),
                backend: kind.backend(),
            });
        }
        let mm_to_raw = (0..=10_000u32)
            .map(|mm| {
                if mm == 0 {
                    0
                } else {
                    m_to_raw_depth(f64::from(mm) / 1000.0)
                }
            })
            .collect();
        Ok(LiveCamera {
            cap,
            kind,
            device: device.to_string(),
            frames: 0,
            opened: Instant::now(),
            mm_to_raw,
        })
    }

    fn stopped(&self) -> CameraError {
        CameraError::Stopped {
            device: self.device.clone(),
            frames: self.frames,
        }
    }

    fn rgb_of(&self, bgr: &Mat) -> Result<(u32, u32, Vec<u8>), CameraError> {
        if bgr.empty() || bgr.typ() != opencv::core::CV_8UC3 {
            return Err(self.stopped());
        }
        let mut rgb = Mat::default();
        imgproc::cvt_color_def(bgr, &mut rgb, imgproc::COLOR_BGR2RGB)
            .cam("converting BGR to RGB")?;
        let bytes = rgb.data_bytes().cam("reading camera pixels")?.to_vec();
        Ok((rgb.cols() as u32, rgb.rows() as u32, bytes))
    }
}

impl FrameSource for LiveCamera {
    fn next_frame(&mut self) -> Result<Frame, CameraError> {
        let time_s = self.opened.elapsed().as_secs_f64();
        let frame = match self.kind {
            LiveKind::V4l2 | LiveKind::ImageSequence => {
                let mut bgr = Mat::default();
                // A read error from a camera that went away is the same as "no frame".
                if !self.cap.read(&mut bgr).unwrap_or(false) {
                    return Err(self.stopped());
                }
                let (w, h, rgb) = self.rgb_of(&bgr)?;
                Frame {
                    width: w,
                    height: h,
                    rgb,
                    depth_raw: vec![0; (w * h) as usize],
                    time_s,
                }
            }
            LiveKind::OpenNi2 => {
                if !self.cap.grab().unwrap_or(false) {
                    return Err(self.stopped());
                }
                let mut bgr = Mat::default();
                let mut depth_mm = Mat::default();
                let ok = self
                    .cap
                    .retrieve(&mut bgr, videoio::CAP_OPENNI_BGR_IMAGE)
                    .unwrap_or(false)
                    && self
                        .cap
                        .retrieve(&mut depth_mm, videoio::CAP_OPENNI_DEPTH_MAP)
                        .unwrap_or(false);
                if !ok || depth_mm.typ() != opencv::core::CV_16UC1 {
                    return Err(self.stopped());
                }
                let (w, h, rgb) = self.rgb_of(&bgr)?;
                if (depth_mm.cols() as u32, depth_mm.rows() as u32) != (w, h) {
                    return Err(CameraError::WrongSize {
                        path: self.device.clone().into(),
                        expected_w: w,
                        expected_h: h,
                        got_w: depth_mm.cols() as u32,
                        got_h: depth_mm.rows() as u32,
                    });
                }
                let mm = depth_mm.data_typed::<u16>().cam("reading camera depth")?;
                let depth_raw = mm
                    .iter()
                    .map(|&d| self.mm_to_raw.get(usize::from(d)).copied().unwrap_or(0))
                    .collect();
                Frame {
                    width: w,
                    height: h,
                    rgb,
                    depth_raw,
                    time_s,
                }
            }
        };
        self.frames += 1;
        Ok(frame)
    }

    fn describe(&self) -> String {
        format!("{} camera {}", self.kind.backend(), self.device)
    }
}
