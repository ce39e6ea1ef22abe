//! Transports: how bytes get to the servos and back. A real serial port (USB adapter), a
//! pseudo-terminal (the simulated bus served to other programs), or an in-memory link. All
//! blocking with deadlines; none of them knows what a packet is.

use std::time::{Duration, Instant};

/// What can go wrong moving bytes.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TransportError {
    /// The port cannot be opened.
    #[error(
        "cannot open \"{path}\": {source}. Check the cable, the path (ls /dev/ttyUSB* /dev/ttyACM*) and that you may use it (group dialout)"
    )]
    Open {
        /// Port path.
        path: String,
        /// What the OS said.
        source: serialport::Error,
    },
    /// Another program (or another armlab) has the port open: two programs on one bus
    /// garble each other's packets, so the port is opened exclusively.
    #[error(
        "\"{path}\" is in use by another program (another armlab, the ROBOTIS SDK or Dynamixel Wizard, a serial terminal): close it, then try again ({source})"
    )]
    Busy {
        /// Port path.
        path: String,
        /// What the OS said.
        source: serialport::Error,
    },
    /// Reading or writing failed: the port vanished or broke.
    #[error("\"{path}\" failed: {source}. Is the USB adapter still plugged in?")]
    Io {
        /// Port path.
        path: String,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The other end of an in-memory link is gone.
    #[error("the {what} at the other end of the link has stopped")]
    Closed {
        /// What was at the other end.
        what: &'static str,
    },
}

/// A byte pipe to the servos.
pub trait Transport: Send {
    /// Sends all bytes.
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError>;

    /// Reads whatever bytes are available into `buf`, waiting for at least one until
    /// `deadline`; `Ok(0)` means the deadline passed with nothing received.
    fn read_some(&mut self, buf: &mut [u8], deadline: Instant) -> Result<usize, TransportError>;

    /// Drops bytes received and not yet read (stale replies from a timed-out exchange).
    fn discard_input(&mut self) -> Result<(), TransportError>;

    /// Time one byte takes on the wire (10 bits at the baud rate).
    fn byte_time(&self) -> Duration;

    /// For status lines and errors ("/dev/ttyUSB0 at 1000000 baud").
    fn describe(&self) -> String;
}

/// Wire time of one byte at `baud` (8 data bits, 1 start and 1 stop bit).
pub fn byte_time_at(baud: u32) -> Duration {
    Duration::from_nanos(10_000_000_000 / u64::from(baud.max(1)))
}

/// Waits until `until`: sleeps while far away, then spins, so waits of tens of
/// microseconds (one packet at 1 Mbps) are honoured without oversleeping.
pub fn precise_wait(until: Instant) {
    loop {
        let now = Instant::now();
        if now >= until {
            return;
        }
        let left = until - now;
        if left > Duration::from_micros(300) {
            std::thread::sleep(left - Duration::from_micros(200));
        } else {
            std::hint::spin_loop();
        }
    }
}
