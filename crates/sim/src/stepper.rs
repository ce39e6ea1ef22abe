//! Keeping a shared world moving on the wall clock. Whoever looks at the world brings it up
//! to the clock's time, but a server that only hears a packet now and then would have to
//! catch up whole seconds of physics inside one reply and miss its deadline; a stepper
//! thread keeps the world close to now so every packet finds it nearly current.

use super::SharedWorld;
use armlab_core::clock::SharedClock;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// A running stepper; stops when dropped.
#[derive(Debug)]
pub struct Stepper {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Drop for Stepper {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Advances `world` to `clock`'s time every `period`.
pub fn spawn_stepper(world: SharedWorld, clock: SharedClock, period: Duration) -> Stepper {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let thread = std::thread::Builder::new()
        .name("armlab-sim-step".into())
        .spawn(move || {
            while !flag.load(Ordering::SeqCst) {
                if let Ok(mut w) = world.lock() {
                    w.advance_to(clock.now_s());
                }
                std::thread::sleep(period);
            }
        })
        .ok();
    Stepper { stop, thread }
}
