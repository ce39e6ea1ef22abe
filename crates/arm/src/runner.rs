//! Runs a [`Controller`] on its own thread at a fixed rate on the wall clock (the console's
//! arrangement). Commands arrive on a bounded channel, telemetry leaves on a watch channel
//! (only the latest matters), events on an unbounded channel (every one matters). The
//! E-stop handle bypasses the queue. Shutting down halts the arm before the thread ends.

use super::command::{ArmCommand, ArmEvent, ArmTelemetry};
use super::controller::Controller;
use super::estop::EstopHandle;
use super::hardware::ArmHardware;
use armlab_core::clock::SharedClock;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, watch};

/// The console's side of a running control loop.
#[derive(Debug)]
pub struct ControlHandle {
    /// Queue of commands (bounded: a stuck loop pushes back instead of growing memory).
    pub commands: mpsc::Sender<ArmCommand>,
    /// Latest telemetry.
    pub telemetry: watch::Receiver<ArmTelemetry>,
    /// Every event, in order.
    pub events: mpsc::UnboundedReceiver<ArmEvent>,
    /// The E-stop, acted on at the start of the next tick.
    pub estop: EstopHandle,
    shutdown: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ControlHandle {
    /// Stops the loop: the arm is halted (holds its present position) before the thread
    /// ends. Waits for it.
    pub fn shutdown(&mut self) {
        self.shutdown.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for ControlHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Something that drives the arm from inside the control loop (the task runner): every tick,
/// before the controller, it sees the last telemetry and adds its commands, so its stops and
/// aborts reach the arm within that same tick.
pub trait TickHook: Send {
    /// Commands for this tick, given the clock time and the last tick's telemetry.
    fn before_tick(&mut self, now_s: f64, last: &ArmTelemetry) -> Vec<ArmCommand>;
}

/// Starts `controller` ticking every `period` on `clock`.
pub fn spawn_control_loop<H>(
    controller: Controller<H>,
    clock: SharedClock,
    period: Duration,
) -> ControlHandle
where
    H: ArmHardware + 'static,
{
    spawn_control_loop_with(controller, clock, period, None)
}

/// Starts `controller` ticking every `period` on `clock`, with `hook` (if any) adding its
/// commands before each tick.
pub fn spawn_control_loop_with<H>(
    mut controller: Controller<H>,
    clock: SharedClock,
    period: Duration,
    mut hook: Option<Box<dyn TickHook>>,
) -> ControlHandle
where
    H: ArmHardware + 'static,
{
    let (cmd_tx, mut cmd_rx) = mpsc::channel::<ArmCommand>(256);
    let (event_tx, event_rx) = mpsc::unbounded_channel();
    let first = controller.tick(clock.now_s(), []);
    let first_copy = first.clone();
    let (telem_tx, telem_rx) = watch::channel(first);
    let shutdown = Arc::new(AtomicBool::new(false));
    let estop = controller.estop().clone();
    let stop = shutdown.clone();
    let thread = std::thread::Builder::new()
        .name("armlab-control".into())
        .spawn(move || {
            let mut next = Instant::now();
            let mut rate = RateMeter::default();
            let mut last = first_copy;
            while !stop.load(Ordering::SeqCst) {
                let mut commands = Vec::new();
                while let Ok(c) = cmd_rx.try_recv() {
                    commands.push(c);
                }
                let now = clock.now_s();
                if let Some(h) = hook.as_mut() {
                    commands.extend(h.before_tick(now, &last));
                }
                let mut t = controller.tick(now, commands);
                t.control_hz = rate.tick(Instant::now());
                for e in controller.take_events() {
                    let _ = event_tx.send(e);
                }
                last = t.clone();
                let _ = telem_tx.send(t);
                next += period;
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                } else {
                    // Fell behind (slow bus): do not try to catch up with a burst of ticks.
                    next = now;
                }
            }
            let t = controller.halt(clock.now_s());
            for e in controller.take_events() {
                let _ = event_tx.send(e);
            }
            let _ = telem_tx.send(t);
        })
        .unwrap_or_else(|e| panic!("cannot start the control thread: {e}"));
    ControlHandle {
        commands: cmd_tx,
        telemetry: telem_rx,
        events: event_rx,
        estop,
        shutdown,
        thread: Some(thread),
    }
}

/// Ticks per second over the last second.
#[derive(Debug, Default)]
struct RateMeter {
    window_start: Option<Instant>,
    count: u32,
    rate_hz: f64,
}

impl RateMeter {
    fn tick(&mut self, now: Instant) -> f64 {
        let start = *self.window_start.get_or_insert(now);
        self.count += 1;
        let dt = now.duration_since(start).as_secs_f64();
        if dt >= 1.0 {
            self.rate_hz = f64::from(self.count) / dt;
            self.count = 0;
            self.window_start = Some(now);
        }
        self.rate_hz
    }
}
