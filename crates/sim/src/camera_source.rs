//! The simulated Kinect as a [`FrameSource`]: each frame shows the shared world as it is on
//! the clock's time. The world is locked only to copy what the camera sees; rendering (tens
//! of milliseconds) happens outside the lock, so the control loop never waits for a picture.
//! A camera can also be "blacked out" (it delivers black frames with no depth), which is how
//! tests prove that the tasks see the world through the camera alone.

use super::{SharedWorld, SimConfig, SimKinect};
use crate::camera::SceneView;
use armlab_core::clock::SharedClock;
use armlab_vision::{CameraError, Frame, FrameSource};

/// The simulated camera over a shared world.
#[derive(Debug)]
pub struct SimCamera {
    world: SharedWorld,
    clock: SharedClock,
    kinect: SimKinect,
    frames: u64,
    /// Deliver black frames with no depth readings (a covered lens).
    pub blacked_out: bool,
}

impl SimCamera {
    /// A camera with the poses, intrinsics and lighting of `cfg`; `seed` seeds its noise.
    pub fn new(world: SharedWorld, clock: SharedClock, cfg: &SimConfig, seed: u64) -> Self {
        SimCamera {
            world,
            clock,
            kinect: SimKinect::new(cfg, seed),
            frames: 0,
            blacked_out: false,
        }
    }

    /// The renderer (exposure, camera poses).
    pub fn kinect_mut(&mut self) -> &mut SimKinect {
        &mut self.kinect
    }
}

impl FrameSource for SimCamera {
    fn next_frame(&mut self) -> Result<Frame, CameraError> {
        let (blocks, arm, holes, time_s) = {
            let mut w = self.world.lock().map_err(|_| CameraError::Stopped {
                device: "simulated Kinect".into(),
                frames: self.frames,
            })?;
            w.advance_to(self.clock.now_s());
            (
                w.blocks(),
                w.arm_parts().to_vec(),
                w.holes().to_vec(),
                w.time_s(),
            )
        };
        self.frames += 1;
        if self.blacked_out {
            let mut f = Frame::blank(
                crate::camera::pinhole::WIDTH,
                crate::camera::pinhole::HEIGHT,
            );
            f.time_s = time_s;
            return Ok(f);
        }
        let scene = SceneView {
            blocks: &blocks,
            arm: &arm,
            holes: &holes,
        };
        Ok(self.kinect.render(&scene, time_s))
    }

    fn describe(&self) -> String {
        if self.blacked_out {
            "simulated Kinect (blacked out)".into()
        } else {
            "simulated Kinect".into()
        }
    }
}
