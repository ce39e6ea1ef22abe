//! The emergency stop: a flag any thread can raise without waiting for a queue. The control
//! loop checks it first on every tick, so motion stops within one tick of the key press.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Shared E-stop flag with the reason it was raised.
#[derive(Debug, Clone, Default)]
pub struct EstopHandle {
    engaged: Arc<AtomicBool>,
    reason: Arc<Mutex<Option<String>>>,
}

impl EstopHandle {
    /// A released E-stop.
    pub fn new() -> Self {
        Self::default()
    }

    /// Raises the E-stop. The first reason given is kept until it is cleared.
    pub fn engage(&self, reason: impl Into<String>) {
        if let Ok(mut r) = self.reason.lock() {
            if r.is_none() {
                *r = Some(reason.into());
            }
        }
        self.engaged.store(true, Ordering::SeqCst);
    }

    /// Whether the E-stop is raised.
    pub fn is_engaged(&self) -> bool {
        self.engaged.load(Ordering::SeqCst)
    }

    /// Why it was raised, while it is.
    pub fn reason(&self) -> Option<String> {
        if !self.is_engaged() {
            return None;
        }
        self.reason
            .lock()
            .ok()
            .and_then(|r| r.clone())
            .or_else(|| Some("E-stop".to_string()))
    }

    /// Releases the E-stop (only the control loop does this, on the operator's command).
    pub(crate) fn clear(&self) {
        if let Ok(mut r) = self.reason.lock() {
            *r = None;
        }
        self.engaged.store(false, Ordering::SeqCst);
    }
}
