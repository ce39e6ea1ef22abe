//! The preview worker: a thread of its own that takes the latest frame and the screen's spec
//! (a watch channel: only the latest job matters, older ones are skipped), detects blocks or
//! masks a colour as the spec asks, composes and encodes the pictures, and sends the set back
//! to the UI loop. Nothing here runs on the UI thread, so a slow encoding never delays a key.

use super::compose::compose;
use super::encode::{encode, pixel_size};
use super::spec::{
    Detected, MaskSummary, PaneId, PanePicture, PreviewError, PreviewSet, PreviewSpec,
};
use crate::tui::graphics::Graphics;
use crate::vision::tune::{ColorMask, color_mask};
use crate::vision::{BoardRegion, Detector, Frame};
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, watch};

/// How far back the preview rate looks.
const RATE_WINDOW: Duration = Duration::from_secs(2);

/// One frame and what to make of it.
#[derive(Debug, Clone)]
pub struct Job {
    /// The frame.
    pub frame: Arc<Frame>,
    /// Its number from the camera.
    pub frame_seq: u64,
    /// What the screen wants.
    pub spec: Arc<PreviewSpec>,
}

/// Makes preview sets; keeps the detector between frames (building one takes milliseconds).
#[derive(Debug)]
pub struct Renderer {
    graphics: Graphics,
    detector: Option<(u64, u32, u32, Result<Detector, PreviewError>)>,
    made: VecDeque<Instant>,
    started: Option<Instant>,
    kitty_base: u32,
}

impl Renderer {
    /// A renderer for this terminal's graphics.
    pub fn new(graphics: Graphics) -> Self {
        Renderer {
            graphics,
            detector: None,
            made: VecDeque::new(),
            started: None,
            kitty_base: (std::process::id() & 0x00ff_ffff) << 4,
        }
    }

    fn detector(&mut self, job: &Job) -> Option<&Result<Detector, PreviewError>> {
        let d = job.spec.detect.as_ref()?;
        let (w, h) = (job.frame.width, job.frame.height);
        let stale = !matches!(&self.detector, Some((rev, dw, dh, _)) if *rev == d.revision && *dw == w && *dh == h);
        if stale {
            let region = BoardRegion::from_params(&d.colors.board);
            let det = Detector::new(&d.calib, &d.colors, &region, w, h).map_err(|e| {
                PreviewError::Detector {
                    width: w,
                    height: h,
                    source: Arc::new(e),
                }
            });
            self.detector = Some((d.revision, w, h, det));
        }
        self.detector.as_ref().map(|(_, _, _, d)| d)
    }

    /// Everything the job's spec asks for.
    pub fn render(&mut self, job: &Job) -> PreviewSet {
        let start = Instant::now();
        let frame = &*job.frame;
        let n = frame.width as usize * frame.height as usize;
        if frame.rgb.len() != 3 * n || frame.depth_raw.len() != n {
            let why = PreviewError::BadFrame {
                width: frame.width,
                height: frame.height,
                rgb_bytes: frame.rgb.len(),
                depth_values: frame.depth_raw.len(),
            };
            return PreviewSet {
                spec: job.spec.clone(),
                frame_seq: job.frame_seq,
                panes: Vec::new(),
                detected: job.spec.detect.as_ref().map(|_| Err(why.clone())),
                mask: job.spec.mask.as_ref().map(|_| Err(why.clone())),
                work_ms: 0.0,
                rate_hz: 0.0,
            };
        }
        let detected = self.detector(job).map(|det| {
            let det = det.as_ref().map_err(Clone::clone)?;
            let t = Instant::now();
            det.detect(frame)
                .map(|blocks| Detected {
                    blocks,
                    ms: t.elapsed().as_secs_f64() * 1e3,
                })
                .map_err(|e| PreviewError::Detection(Arc::new(e)))
        });
        let mask: Option<Result<ColorMask, PreviewError>> = job.spec.mask.as_ref().map(|m| {
            color_mask(frame, &m.ranges, &m.params, m.min_area_px)
                .map_err(|e| PreviewError::Mask(Arc::new(e)))
        });
        let blocks = detected
            .as_ref()
            .and_then(|d| d.as_ref().ok())
            .map(|d| d.blocks.as_slice());
        let cleaned = mask.as_ref().and_then(|m| m.as_ref().ok());
        let mut panes = Vec::with_capacity(job.spec.panes.len());
        for pane in &job.spec.panes {
            if pane.cells.width == 0 || pane.cells.height == 0 {
                continue;
            }
            let (w, h) = pixel_size(pane.cells, &self.graphics);
            let img = compose(frame, pane, w, h, blocks, cleaned, &job.spec.style);
            let id = self.kitty_base
                + match pane.id {
                    PaneId::Main => 1,
                    PaneId::Side => 2,
                    PaneId::Loupe => 3,
                };
            if let Ok(picture) = encode(img, pane.cells, &self.graphics, id) {
                panes.push(PanePicture {
                    id: pane.id,
                    cells: pane.cells,
                    picture,
                });
            }
        }
        // Sets made in the last two seconds (or since the first, if sooner), so a burst
        // of two sets does not read as a high rate.
        let now = Instant::now();
        let started = *self.started.get_or_insert(now);
        self.made.push_back(now);
        while self
            .made
            .front()
            .is_some_and(|t| now.duration_since(*t) > RATE_WINDOW)
        {
            self.made.pop_front();
        }
        let window = now.duration_since(started).min(RATE_WINDOW).as_secs_f64();
        let rate_hz = if window > 0.2 {
            self.made.len() as f64 / window
        } else {
            0.0
        };
        PreviewSet {
            spec: job.spec.clone(),
            frame_seq: job.frame_seq,
            panes,
            detected,
            mask: mask.map(|m| {
                m.map(|m| MaskSummary {
                    blobs: m.blobs.len(),
                    raw_px: m.raw.iter().filter(|&&p| p > 0).count(),
                    kept_px: m.cleaned.iter().filter(|&&p| p > 0).count(),
                })
            }),
            work_ms: start.elapsed().as_secs_f64() * 1e3,
            rate_hz,
        }
    }
}

/// The running worker's ends.
#[derive(Debug)]
pub struct PreviewWorker {
    /// Jobs in: set the latest.
    pub jobs: watch::Sender<Option<Job>>,
    /// Sets out.
    pub sets: mpsc::Receiver<Arc<PreviewSet>>,
}

/// Starts the worker thread; it ends when either end is dropped.
pub fn spawn_worker(graphics: Graphics) -> std::io::Result<PreviewWorker> {
    let (jobs, mut rx) = watch::channel::<Option<Job>>(None);
    let (tx, sets) = mpsc::channel(2);
    std::thread::Builder::new()
        .name("armlab-preview".into())
        .spawn(move || {
            let mut r = Renderer::new(graphics);
            while futures::executor::block_on(rx.changed()).is_ok() {
                let job = rx.borrow_and_update().clone();
                if let Some(job) = job {
                    let set = Arc::new(r.render(&job));
                    if tx.blocking_send(set).is_err() {
                        break;
                    }
                }
            }
        })?;
    Ok(PreviewWorker { jobs, sets })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::graphics::GraphicsMode;
    use crate::tui::preview::{PaneKind, PaneSpec, PreviewStyle};
    use ratatui::layout::Rect;

    fn spec() -> Arc<PreviewSpec> {
        Arc::new(PreviewSpec {
            panes: vec![PaneSpec {
                id: PaneId::Main,
                cells: Rect::new(0, 0, 16, 6),
                kind: PaneKind::Depth { gain: 6.0 },
                marks: Vec::new(),
            }],
            detect: None,
            mask: None,
            style: PreviewStyle {
                crosshair: [255, 0, 255],
                mark: [0, 255, 0],
                no_depth: [90, 0, 0],
            },
        })
    }

    #[test]
    fn pictures_fill_their_cells_and_a_short_frame_is_refused() {
        let mut r = Renderer::new(Graphics::fixed(GraphicsMode::Ascii));
        let good = Job {
            frame: Arc::new(Frame::blank(64, 48)),
            frame_seq: 1,
            spec: spec(),
        };
        let set = r.render(&good);
        assert_eq!(set.panes.len(), 1);
        let mut short = Frame::blank(64, 48);
        short.depth_raw.truncate(10);
        let bad = Job {
            frame: Arc::new(short),
            ..good
        };
        assert!(r.render(&bad).panes.is_empty());
    }
}
