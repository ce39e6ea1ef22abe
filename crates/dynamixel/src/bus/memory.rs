//! An in-memory byte link: two connected ends, each a [`Transport`]. Bytes written at one end
//! can be read at the other, no earlier than the wire would deliver them at the configured
//! baud rate (or at once, with timing off).

use super::transport::{Transport, TransportError, byte_time_at, precise_wait};
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

#[derive(Debug, Default)]
struct Pipe {
    /// Bytes with the instant each becomes readable.
    bytes: VecDeque<(Instant, u8)>,
    /// When the line is free for the next byte.
    line_free: Option<Instant>,
    closed: bool,
}

type Shared = Arc<(Mutex<Pipe>, Condvar)>;

/// One end of an in-memory link.
#[derive(Debug)]
pub struct MemoryEnd {
    rx: Shared,
    tx: Shared,
    byte_time: Duration,
    timing: bool,
    name: &'static str,
}

/// Two connected ends at `baud`; with `timing` false bytes arrive at once.
pub fn memory_link(baud: u32, timing: bool) -> (MemoryEnd, MemoryEnd) {
    let a: Shared = Arc::default();
    let b: Shared = Arc::default();
    let byte_time = byte_time_at(baud);
    (
        MemoryEnd {
            rx: a.clone(),
            tx: b.clone(),
            byte_time,
            timing,
            name: "controller end",
        },
        MemoryEnd {
            rx: b,
            tx: a,
            byte_time,
            timing,
            name: "servo end",
        },
    )
}

impl Drop for MemoryEnd {
    fn drop(&mut self) {
        for side in [&self.tx, &self.rx] {
            if let Ok(mut p) = side.0.lock() {
                p.closed = true;
            }
            side.1.notify_all();
        }
    }
}

fn closed() -> TransportError {
    TransportError::Closed { what: "peer" }
}

impl Transport for MemoryEnd {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let (lock, cv) = &*self.tx;
        let mut p = lock.lock().map_err(|_| closed())?;
        if p.closed {
            return Err(closed());
        }
        let now = Instant::now();
        let mut t = p.line_free.map_or(now, |f| f.max(now));
        for &b in bytes {
            if self.timing {
                t += self.byte_time;
            }
            p.bytes.push_back((t, b));
        }
        p.line_free = Some(t);
        cv.notify_all();
        Ok(())
    }

    fn read_some(&mut self, buf: &mut [u8], deadline: Instant) -> Result<usize, TransportError> {
        let (lock, cv) = &*self.rx;
        let mut p = lock.lock().map_err(|_| closed())?;
        loop {
            let now = Instant::now();
            if let Some(&(due, _)) = p.bytes.front() {
                if due <= now {
                    let mut n = 0;
                    while n < buf.len() {
                        match p.bytes.front() {
                            Some(&(due, b)) if due <= now => {
                                buf[n] = b;
                                n += 1;
                                p.bytes.pop_front();
                            }
                            _ => break,
                        }
                    }
                    return Ok(n);
                }
                if due > deadline {
                    drop(p);
                    precise_wait(deadline);
                    return Ok(0);
                }
                drop(p);
                precise_wait(due);
                p = lock.lock().map_err(|_| closed())?;
                continue;
            }
            if p.closed {
                return Err(closed());
            }
            if now >= deadline {
                return Ok(0);
            }
            let (guard, _) = cv.wait_timeout(p, deadline - now).map_err(|_| closed())?;
            p = guard;
        }
    }

    fn discard_input(&mut self) -> Result<(), TransportError> {
        let mut p = self.rx.0.lock().map_err(|_| closed())?;
        p.bytes.clear();
        Ok(())
    }

    fn byte_time(&self) -> Duration {
        self.byte_time
    }

    fn describe(&self) -> String {
        format!("in-memory link ({})", self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_arrive_no_earlier_than_the_wire_allows() {
        let (mut a, mut b) = memory_link(1_000_000, true);
        let start = Instant::now();
        a.write_all(&[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]).unwrap();
        let mut got = Vec::new();
        let mut buf = [0u8; 16];
        while got.len() < 10 {
            let n = b
                .read_some(&mut buf, start + Duration::from_millis(50))
                .unwrap();
            got.extend_from_slice(&buf[..n]);
        }
        assert_eq!(got, (1..=10).collect::<Vec<u8>>());
        // Ten bytes at 1 Mbps take 100 us.
        assert!(start.elapsed() >= Duration::from_micros(100));
        let n = b
            .read_some(&mut buf, Instant::now() + Duration::from_millis(2))
            .unwrap();
        assert_eq!(n, 0, "nothing more: the deadline passes");
        drop(a);
        assert!(
            b.read_some(&mut buf, Instant::now() + Duration::from_millis(2))
                .is_err()
        );
    }
}
