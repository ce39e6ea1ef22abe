//! A serial port (the USB adapter of a real arm, or a pseudo-terminal) as a [`Transport`].

use super::transport::{Transport, TransportError, byte_time_at};
use serialport::{ClearBuffer, SerialPort, TTYPort};
use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

/// An open serial port.
#[derive(Debug)]
pub struct SerialTransport {
    port: TTYPort,
    path: String,
    baud: u32,
}

impl SerialTransport {
    /// Opens `path` at `baud`, 8N1, exclusively: a second program on the arm's bus would
    /// garble its packets (and move the arm behind its back), so a port another program holds
    /// this way is refused, and while armlab holds it nobody else may open it (TIOCEXCL, and
    /// an exclusive `flock` that binds root too).
    pub fn open(path: &str, baud: u32) -> Result<Self, TransportError> {
        let open_err = |source: serialport::Error| {
            // Held by another opener: the flock fails ("exclusive lock"), or for a program
            // that is not root the TIOCEXCL of the holder does (EBUSY).
            let said = source.description.to_lowercase();
            let busy = matches!(
                source.kind(),
                serialport::ErrorKind::Io(std::io::ErrorKind::ResourceBusy)
            ) || said.contains("busy")
                || said.contains("exclusive lock");
            let path = path.to_string();
            if busy {
                TransportError::Busy { path, source }
            } else {
                TransportError::Open { path, source }
            }
        };
        let mut port = serialport::new(path, baud)
            .timeout(Duration::from_millis(10))
            .open_native()
            .map_err(open_err)?;
        port.set_exclusive(true).map_err(open_err)?;
        Ok(SerialTransport {
            port,
            path: path.to_string(),
            baud,
        })
    }

    /// Wraps an already open port (one end of a pseudo-terminal pair).
    pub fn from_port(port: TTYPort, path: String, baud: u32) -> Self {
        SerialTransport { port, path, baud }
    }

    fn io(&self, source: std::io::Error) -> TransportError {
        TransportError::Io {
            path: self.path.clone(),
            source,
        }
    }
}

impl Transport for SerialTransport {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.port.write_all(bytes).map_err(|e| self.io(e))
    }

    fn read_some(&mut self, buf: &mut [u8], deadline: Instant) -> Result<usize, TransportError> {
        let now = Instant::now();
        if now >= deadline {
            return Ok(0);
        }
        let wait = (deadline - now).max(Duration::from_micros(100));
        self.port
            .set_timeout(wait)
            .map_err(|e| self.io(std::io::Error::other(e)))?;
        match self.port.read(buf) {
            Ok(0) => Err(self.io(std::io::Error::new(
                ErrorKind::UnexpectedEof,
                "the port closed",
            ))),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::WouldBlock => Ok(0),
            Err(e) if e.kind() == ErrorKind::Interrupted => Ok(0),
            Err(e) => Err(self.io(e)),
        }
    }

    fn discard_input(&mut self) -> Result<(), TransportError> {
        self.port
            .clear(ClearBuffer::Input)
            .map_err(|e| self.io(std::io::Error::other(e)))
    }

    fn byte_time(&self) -> Duration {
        byte_time_at(self.baud)
    }

    fn describe(&self) -> String {
        format!("{} at {} baud", self.path, self.baud)
    }
}
