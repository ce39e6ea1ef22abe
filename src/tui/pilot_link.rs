//! The console's side of the pilot (tasks and replays inside the control loop): the pilot
//! itself, built from the calibration directory's settings, its request and event channels,
//! and the eyes it sees through. The eyes are the console's camera feed and the detector
//! with the calibration and thresholds the console uses now (what the vision screen shows is
//! what a task sees; tuning on the HSV screen or calibrating again reaches the next look).
//! Nothing here reads the simulator's truth.

use super::camera::CameraFeed;
use super::vision_setup::{SetupError, VisionSetup};
use crate::autonomy::AutonomyConfig;
use crate::autonomy::pilot::{Eyes, Pilot, PilotEvent, PilotRequest};
use crate::autonomy::scene::Percept;
use crate::config::ArmConfig;
use crate::vision::{BoardRegion, CameraCalibration, ColorsConfig, Detector, VisionError};
use std::path::Path;
use std::sync::Arc;
use std::sync::mpsc;
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// A camera error counts once it has lasted this long after a look was asked for (the
/// camera thread reopens a failed camera every two seconds; a leftover error from before the
/// frames were wanted is not a reason to end a task).
pub const CAMERA_ERROR_GRACE: Duration = Duration::from_millis(2500);

/// The perception settings the console uses now.
#[derive(Debug, Clone)]
pub struct Perception {
    /// Changes whenever the calibration or the thresholds change.
    pub revision: u64,
    /// The camera calibration, or why there is none.
    pub calib: Result<Arc<CameraCalibration>, SetupError>,
    /// The colour thresholds, or why there are none.
    pub colors: Result<Arc<ColorsConfig>, SetupError>,
}

/// Why the pilot's eyes could not look.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum LookError {
    /// No calibration or no thresholds to detect with.
    #[error("cannot look: {0}")]
    NotSetUp(SetupError),
    /// The detector refused the calibration or the frame size.
    #[error("cannot set up the detector: {0}")]
    Detector(Arc<VisionError>),
    /// Detection failed on the frame.
    #[error("{0}")]
    Detection(Arc<VisionError>),
    /// The camera has failed for longer than [`CAMERA_ERROR_GRACE`].
    #[error("camera: {0}")]
    Camera(String),
}

impl Perception {
    /// The settings of a console's vision setup.
    pub fn of(v: &VisionSetup) -> Self {
        Perception {
            revision: v.revision,
            calib: v
                .calib
                .clone()
                .ok_or_else(|| v.calib_error.clone().unwrap_or(SetupError::NoCalibration)),
            colors: v
                .colors
                .clone()
                .ok_or_else(|| v.colors_error.clone().unwrap_or(SetupError::NoThresholds)),
        }
    }
}

/// The camera feed and the detector, as the pilot's eyes.
pub struct ConsoleEyes {
    feed: watch::Receiver<CameraFeed>,
    settings: watch::Receiver<Perception>,
    detector: Option<(u64, (u32, u32), Detector)>,
    asked: Option<(f64, u64, Instant)>,
}

impl std::fmt::Debug for ConsoleEyes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConsoleEyes")
            .field("asked", &self.asked.map(|a| (a.0, a.1)))
            .finish()
    }
}

impl ConsoleEyes {
    /// Eyes on `feed`, detecting with `settings`.
    pub fn new(feed: watch::Receiver<CameraFeed>, settings: watch::Receiver<Perception>) -> Self {
        ConsoleEyes {
            feed,
            settings,
            detector: None,
            asked: None,
        }
    }

    fn detector(&mut self, size: (u32, u32)) -> Result<&Detector, LookError> {
        let s = self.settings.borrow().clone();
        let kept = self
            .detector
            .take()
            .filter(|(rev, sz, _)| *rev == s.revision && *sz == size);
        let entry = match kept {
            Some(entry) => entry,
            None => {
                let calib = s.calib.map_err(LookError::NotSetUp)?;
                let colors = s.colors.map_err(LookError::NotSetUp)?;
                let region = BoardRegion::from_params(&colors.board);
                let d = Detector::new(&calib, &colors, &region, size.0, size.1)
                    .map_err(|e| LookError::Detector(Arc::new(e)))?;
                (s.revision, size, d)
            }
        };
        Ok(&self.detector.insert(entry).2)
    }
}

impl Eyes for ConsoleEyes {
    fn look(&mut self, after_s: f64) -> Option<Result<Percept, String>> {
        // The camera's clock is not the control loop's (a real camera stamps frames from its
        // own start), so "taken after" is "arrived after the look was asked for".
        let seq_now = self.feed.borrow().seq;
        let (_, seq_at_ask, asked_at) = match self.asked {
            Some(a) if a.0 == after_s => a,
            _ => {
                let a = (after_s, seq_now, Instant::now());
                self.asked = Some(a);
                a
            }
        };
        let (frame, error) = {
            let f = self.feed.borrow();
            (
                f.frame.clone().filter(|_| f.seq > seq_at_ask),
                f.error.clone(),
            )
        };
        let Some(frame) = frame else {
            return match error {
                Some(e) if asked_at.elapsed() >= CAMERA_ERROR_GRACE => {
                    Some(Err(LookError::Camera(e).to_string()))
                }
                _ => None,
            };
        };
        let detections = self.detector((frame.width, frame.height)).and_then(|d| {
            d.detect(&frame)
                .map_err(|e| LookError::Detection(Arc::new(e)))
        });
        // The pilot's eyes speak in words (the autonomy crate knows nothing of the console).
        Some(
            detections
                .map(|d| Percept::from_detections(frame.time_s, &d))
                .map_err(|e| e.to_string()),
        )
    }
}

/// The console's ends of the pilot's channels.
#[derive(Debug)]
pub struct PilotLink {
    /// Requests to the pilot.
    pub requests: mpsc::Sender<PilotRequest>,
    /// Every event from the pilot.
    pub events: mpsc::Receiver<PilotEvent>,
    /// The perception settings the eyes use.
    pub settings: watch::Sender<Perception>,
}

/// A pilot for the console's control loop, seeing through `feed`, with the autonomy
/// settings of `dir` (the built-in ones, and a warning, when `autonomy.toml` is bad).
pub fn pilot_for(
    arm: &ArmConfig,
    dir: &Path,
    finger_past_tip_mm: f64,
    feed: watch::Receiver<CameraFeed>,
    vision: &VisionSetup,
) -> (Pilot, PilotLink, Option<String>) {
    let (cfg, warning) = match AutonomyConfig::load_from_dir(dir) {
        Ok(c) => (c, None),
        Err(e) => (
            AutonomyConfig::builtin(),
            Some(format!("{e}; the tasks use the built-in autonomy settings")),
        ),
    };
    let (req_tx, req_rx) = mpsc::channel();
    let (ev_tx, ev_rx) = mpsc::channel();
    let (settings_tx, settings_rx) = watch::channel(Perception::of(vision));
    let eyes = Box::new(ConsoleEyes::new(feed, settings_rx));
    let pilot = Pilot::new(req_rx, ev_tx, eyes, arm.clone(), cfg, finger_past_tip_mm);
    (
        pilot,
        PilotLink {
            requests: req_tx,
            events: ev_rx,
            settings: settings_tx,
        },
        warning,
    )
}
