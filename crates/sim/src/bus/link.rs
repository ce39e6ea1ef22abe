//! The simulated servo line as an in-process [`Transport`]: what the driver writes is heard by
//! the [`ServoLine`] at once, and the replies become readable when the wire would have
//! delivered them (bytes x 10 bits / baud, plus each servo's return delay), or immediately
//! with timing off (headless runs as fast as the CPU allows).

use super::line::ServoLine;
use armlab_dynamixel::bus::transport::{Transport, TransportError, byte_time_at, precise_wait};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The driver's end of the simulated line.
#[derive(Debug)]
pub struct SimLink {
    line: ServoLine,
    baud: u32,
    timing: bool,
    /// Echo what is written, like some half-duplex adapters.
    pub echo: bool,
    pending: VecDeque<(Instant, u8)>,
    line_free: Instant,
}

impl SimLink {
    /// A link to `line` at `baud`; `timing` false delivers replies at once.
    pub fn new(line: ServoLine, baud: u32, timing: bool) -> Self {
        SimLink {
            line,
            baud,
            timing,
            echo: false,
            pending: VecDeque::new(),
            line_free: Instant::now(),
        }
    }

    /// The servos.
    pub fn line(&self) -> &ServoLine {
        &self.line
    }

    /// The servos, mutably (fault injection).
    pub fn line_mut(&mut self) -> &mut ServoLine {
        &mut self.line
    }

    fn byte(&self) -> Duration {
        if self.timing {
            byte_time_at(self.baud)
        } else {
            Duration::ZERO
        }
    }

    fn queue(&mut self, start: Instant, bytes: &[u8]) -> Instant {
        let bt = self.byte();
        let mut t = start;
        for &b in bytes {
            t += bt;
            self.pending.push_back((t, b));
        }
        t
    }
}

impl Transport for SimLink {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let now = Instant::now();
        let start = self.line_free.max(now);
        let request_end = if self.echo {
            self.queue(start, bytes)
        } else {
            start + self.byte() * bytes.len() as u32
        };
        let mut t = request_end;
        for r in self.line.hear(bytes) {
            let delay = if self.timing {
                Duration::from_secs_f64(r.delay_s)
            } else {
                Duration::ZERO
            };
            t = self.queue(t + delay, &r.bytes);
        }
        self.line_free = t;
        Ok(())
    }

    fn read_some(&mut self, buf: &mut [u8], deadline: Instant) -> Result<usize, TransportError> {
        let Some(&(due, _)) = self.pending.front() else {
            // Nothing will ever arrive: the servos have said all they will say.
            if self.timing {
                precise_wait(deadline);
            }
            return Ok(0);
        };
        if due > deadline {
            precise_wait(deadline);
            return Ok(0);
        }
        precise_wait(due);
        let now = Instant::now();
        let mut n = 0;
        while n < buf.len() {
            match self.pending.front() {
                Some(&(due, b)) if due <= now => {
                    buf[n] = b;
                    n += 1;
                    self.pending.pop_front();
                }
                _ => break,
            }
        }
        Ok(n)
    }

    fn discard_input(&mut self) -> Result<(), TransportError> {
        let now = Instant::now();
        // Only what has already arrived can be discarded; bytes still on the wire keep coming.
        while self.pending.front().is_some_and(|&(due, _)| due <= now) {
            self.pending.pop_front();
        }
        Ok(())
    }

    fn byte_time(&self) -> Duration {
        byte_time_at(self.baud)
    }

    fn describe(&self) -> String {
        if self.timing {
            format!("simulator (byte-level bus, {} baud)", self.baud)
        } else {
            "simulator (byte-level bus)".to_string()
        }
    }
}
