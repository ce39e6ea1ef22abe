//! The camera on a thread of its own: it opens the source the operator chose, reads frames
//! while a screen that shows them is open (at most [`CAMERA_MAX_FPS`], so the simulated
//! Kinect does not take a whole core), and publishes the latest one on a watch channel. A
//! camera that cannot be opened or stops is reported on the same channel and tried again
//! every few seconds; the console never stops for it.

use crate::clock::SharedClock;
use crate::config::CameraSpec;
use crate::sim::{SharedWorld, SimCamera, SimConfig};
use crate::vision::source::{DirectorySource, FileSource, LiveCamera};
use crate::vision::{CameraError, Frame, FrameSource};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// Most frames a second the camera thread reads.
pub const CAMERA_MAX_FPS: f64 = 15.0;
/// Wait before opening a failed camera again.
pub const REOPEN_AFTER: Duration = Duration::from_secs(2);

/// The camera as the UI sees it.
#[derive(Debug, Clone, Default)]
pub struct CameraFeed {
    /// What the source is.
    pub source: String,
    /// The latest frame.
    pub frame: Option<Arc<Frame>>,
    /// Frames read so far.
    pub seq: u64,
    /// Frames a second lately.
    pub fps: f64,
    /// Why there is no new frame, if the camera failed.
    pub error: Option<String>,
}

/// Opens a camera source (again, after a failure).
pub type Opener = Box<dyn FnMut() -> Result<Box<dyn FrameSource>, CameraError> + Send>;

/// The camera thread's ends.
#[derive(Debug)]
pub struct CameraHandle {
    /// The latest frame and the camera's state.
    pub feed: watch::Receiver<CameraFeed>,
    /// Whether frames are wanted now.
    pub want: watch::Sender<bool>,
    /// Keeps an absent camera's feed open, so waiting on it waits forever.
    _keep: Option<watch::Sender<CameraFeed>>,
}

/// Why the console has no camera at all (the camera thread is not started).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NoCamera {
    /// The operator chose none.
    #[error(
        "no camera (--camera none). Start armlab with --camera sim, files:RGB,DEPTH, dir:PATH, v4l2:/dev/video0 or openni2:0, or set camera in ~/.config/armlab/config.toml"
    )]
    NoneChosen,
    /// The simulated camera was chosen for a real arm.
    #[error(
        "--camera sim needs the simulator, but armlab drives a real arm; choose a real camera (v4l2:/dev/video0, openni2:0) or files"
    )]
    SimWithoutSimulator,
}

/// How to open the chosen camera, or why it cannot be used at all here.
pub fn opener(
    spec: &CameraSpec,
    world: Option<(SharedWorld, SharedClock)>,
) -> Result<(String, Opener), NoCamera> {
    Ok(match spec.clone() {
        CameraSpec::None => return Err(NoCamera::NoneChosen),
        CameraSpec::Sim => {
            let Some((world, clock)) = world else {
                return Err(NoCamera::SimWithoutSimulator);
            };
            let cfg = world
                .lock()
                .map(|w| w.sim_config().clone())
                .unwrap_or_else(|_| SimConfig::builtin());
            (
                "simulated Kinect".into(),
                Box::new(move || {
                    Ok(
                        Box::new(SimCamera::new(world.clone(), clock.clone(), &cfg, 1))
                            as Box<dyn FrameSource>,
                    )
                }),
            )
        }
        CameraSpec::Files { rgb, depth } => (
            format!("files {} + {}", rgb.display(), depth.display()),
            Box::new(move || Ok(Box::new(FileSource::open(&rgb, &depth)?) as Box<dyn FrameSource>)),
        ),
        CameraSpec::Dir(dir) => (
            format!("recordings in {}", dir.display()),
            Box::new(move || Ok(Box::new(DirectorySource::open(&dir)?) as Box<dyn FrameSource>)),
        ),
        CameraSpec::V4l2(dev) => (
            format!("V4L2 camera {dev}"),
            Box::new(move || Ok(Box::new(LiveCamera::open_v4l2(&dev)?) as Box<dyn FrameSource>)),
        ),
        CameraSpec::OpenNi2(i) => (
            format!("OpenNI2 camera {i}"),
            Box::new(move || Ok(Box::new(LiveCamera::open_openni2(i)?) as Box<dyn FrameSource>)),
        ),
    })
}

/// A feed that only says why there is no camera.
pub fn absent(why: &NoCamera) -> CameraHandle {
    let (tx, feed) = watch::channel(CameraFeed {
        source: "no camera".into(),
        error: Some(why.to_string()),
        ..CameraFeed::default()
    });
    let (want, _) = watch::channel(false);
    CameraHandle {
        feed,
        want,
        _keep: Some(tx),
    }
}

/// Starts the camera thread.
pub fn spawn_camera(source: String, mut open: Opener) -> std::io::Result<CameraHandle> {
    let (tx, feed) = watch::channel(CameraFeed {
        source: source.clone(),
        ..CameraFeed::default()
    });
    let (want, mut wanted) = watch::channel(false);
    let period = Duration::from_secs_f64(1.0 / CAMERA_MAX_FPS);
    std::thread::Builder::new()
        .name("armlab-camera".into())
        .spawn(move || {
            let mut cam: Option<Box<dyn FrameSource>> = None;
            let mut last_try: Option<Instant> = None;
            let mut last_frame: Option<Instant> = None;
            loop {
                if !*wanted.borrow_and_update() {
                    // Idle until a camera screen opens; end with the console.
                    if futures::executor::block_on(wanted.changed()).is_err() {
                        return;
                    }
                    continue;
                }
                if tx.is_closed() {
                    return;
                }
                let started = Instant::now();
                if cam.is_none() && last_try.is_none_or(|t| t.elapsed() >= REOPEN_AFTER) {
                    last_try = Some(Instant::now());
                    match open() {
                        Ok(c) => {
                            let what = c.describe();
                            tx.send_modify(|f| {
                                f.source = what;
                                f.error = None;
                            });
                            cam = Some(c);
                        }
                        Err(e) => tx.send_modify(|f| f.error = Some(e.to_string())),
                    }
                }
                match cam.as_mut().map(|c| c.next_frame()) {
                    Some(Ok(frame)) => {
                        let now = Instant::now();
                        let dt = last_frame.map(|t| now.duration_since(t).as_secs_f64());
                        last_frame = Some(now);
                        tx.send_modify(|f| {
                            f.frame = Some(Arc::new(frame));
                            f.seq += 1;
                            f.error = None;
                            if let Some(dt) = dt.filter(|&d| d > 0.0) {
                                f.fps = if f.fps > 0.0 {
                                    0.8 * f.fps + 0.2 / dt
                                } else {
                                    1.0 / dt
                                };
                            }
                        });
                    }
                    Some(Err(e)) => {
                        tx.send_modify(|f| {
                            f.error = Some(e.to_string());
                            f.fps = 0.0;
                        });
                        cam = None;
                        last_try = Some(Instant::now());
                        last_frame = None;
                    }
                    None => {}
                }
                let wait = if cam.is_some() {
                    period.saturating_sub(started.elapsed())
                } else {
                    Duration::from_millis(200)
                };
                std::thread::sleep(wait);
            }
        })?;
    Ok(CameraHandle {
        feed,
        want,
        _keep: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_camera_that_cannot_be_used_here_says_which_and_what_to_do() {
        assert_eq!(
            opener(&CameraSpec::None, None).err(),
            Some(NoCamera::NoneChosen)
        );
        let sim = opener(&CameraSpec::Sim, None).err();
        assert_eq!(sim, Some(NoCamera::SimWithoutSimulator));
        let feed = absent(&NoCamera::SimWithoutSimulator).feed.borrow().clone();
        assert!(
            feed.error
                .is_some_and(|e| e.starts_with("--camera sim needs the simulator")),
        );
    }
}
