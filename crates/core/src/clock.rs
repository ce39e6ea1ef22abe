//! Clocks. Everything that moves asks a clock for the time, so the same code runs on the wall
//! clock in the console and on simulated time (stepped in lockstep, as fast as the CPU
//! allows) in headless runs and tests.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// A source of time in seconds since some start.
pub trait Clock: Send + Sync + std::fmt::Debug {
    /// Seconds since the clock's start.
    fn now_s(&self) -> f64;
}

/// The wall clock, counting from its creation.
#[derive(Debug, Clone)]
pub struct WallClock {
    start: Instant,
}

impl WallClock {
    /// A wall clock starting now.
    pub fn new() -> Self {
        WallClock {
            start: Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// Simulated time, advanced explicitly. Clones share the same time.
#[derive(Debug, Clone, Default)]
pub struct ManualClock {
    // f64 bits: simulated time is read far more often than written.
    bits: Arc<AtomicU64>,
}

impl ManualClock {
    /// A clock at t = 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves time forward by `dt_s` seconds.
    pub fn advance(&self, dt_s: f64) {
        let t = self.now_s() + dt_s.max(0.0);
        self.bits.store(t.to_bits(), Ordering::Release);
    }
}

impl Clock for ManualClock {
    fn now_s(&self) -> f64 {
        f64::from_bits(self.bits.load(Ordering::Acquire))
    }
}

/// A shared clock.
pub type SharedClock = Arc<dyn Clock>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manual_clock_is_shared_by_clones() {
        let c = ManualClock::new();
        let d = c.clone();
        c.advance(0.25);
        c.advance(-1.0);
        assert_eq!(d.now_s(), 0.25);
    }
}
