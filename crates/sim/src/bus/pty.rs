//! Serving the simulated servos on a pseudo-terminal, so that any program that opens a serial
//! port (ROBOTIS's `dynamixel-sdk`, Dynamixel Wizard, `dynamixel2`, armlab itself with
//! `--port`) can talk to the simulated arm. A symlink at a path of the user's choice points at
//! the pseudo-terminal. Replies keep the wire timing of the configured baud rate.

use super::line::ServoLine;
use armlab_dynamixel::bus::transport::{byte_time_at, precise_wait};
use serialport::{SerialPort, TTYPort};
use std::io::{ErrorKind, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Why the pseudo-terminal server could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PtyError {
    /// No pseudo-terminal could be made.
    #[error("cannot create a pseudo-terminal: {0}")]
    Create(#[from] serialport::Error),
    /// The link path is taken by something that is not a symlink.
    #[error("\"{path}\" exists and is not a symlink; choose another --link path or remove it")]
    PathTaken {
        /// The path.
        path: PathBuf,
    },
    /// The symlink could not be made.
    #[error("cannot create the symlink \"{path}\": {source}")]
    Link {
        /// The path.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
}

/// A running server; stops (and removes its symlink) when dropped.
#[derive(Debug)]
pub struct PtyServer {
    /// The pseudo-terminal's device path (`/dev/pts/N`).
    pub device: String,
    /// The symlink pointing at it.
    pub link: PathBuf,
    stop: Arc<AtomicBool>,
    /// Instruction packets answered so far.
    pub served: Arc<AtomicU64>,
    thread: Option<JoinHandle<ServoLine>>,
}

impl PtyServer {
    /// Stops serving; returns the servo line (for its counters).
    pub fn stop(mut self) -> Option<ServoLine> {
        self.stop.store(true, Ordering::SeqCst);
        let line = self.thread.take().and_then(|t| t.join().ok());
        let _ = std::fs::remove_file(&self.link);
        line
    }
}

impl Drop for PtyServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        let _ = std::fs::remove_file(&self.link);
    }
}

fn make_link(target: &str, link: &Path) -> Result<(), PtyError> {
    if let Ok(meta) = std::fs::symlink_metadata(link) {
        if !meta.file_type().is_symlink() {
            return Err(PtyError::PathTaken {
                path: link.to_path_buf(),
            });
        }
        let _ = std::fs::remove_file(link);
    }
    std::os::unix::fs::symlink(target, link).map_err(|source| PtyError::Link {
        path: link.to_path_buf(),
        source,
    })
}

/// Starts serving `line` on a new pseudo-terminal linked at `link`, with wire timing at `baud`.
pub fn serve_pty(line: ServoLine, link: &Path, baud: u32) -> Result<PtyServer, PtyError> {
    let (mut master, slave) = TTYPort::pair()?;
    let device = slave.name().unwrap_or_default();
    make_link(&device, link)?;
    master.set_timeout(Duration::from_millis(20))?;
    let stop = Arc::new(AtomicBool::new(false));
    let served = Arc::new(AtomicU64::new(0));
    let (stop2, served2) = (stop.clone(), served.clone());
    let thread = std::thread::Builder::new()
        .name("armlab-sim-bus".into())
        .spawn(move || {
            // Keeping the slave open means a client closing it does not hang up the master.
            let _slave = slave;
            let mut line = line;
            let byte_time = byte_time_at(baud);
            let mut buf = [0u8; 1024];
            let mut line_free = Instant::now();
            while !stop2.load(Ordering::SeqCst) {
                let n = match master.read(&mut buf) {
                    Ok(n) => n,
                    Err(e)
                        if matches!(
                            e.kind(),
                            ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                        ) =>
                    {
                        continue;
                    }
                    Err(_) => {
                        std::thread::sleep(Duration::from_millis(20));
                        continue;
                    }
                };
                let heard = Instant::now();
                let before = line.stats().instructions;
                let replies = line.hear(&buf[..n]);
                served2.fetch_add(line.stats().instructions - before, Ordering::Relaxed);
                // A pseudo-terminal delivers at once: wait out the request's own wire time,
                // then each reply follows its servo's return delay and takes its wire time.
                let mut t = heard.max(line_free) + byte_time * n as u32;
                for r in replies {
                    t += Duration::from_secs_f64(r.delay_s) + byte_time * r.bytes.len() as u32;
                    precise_wait(t);
                    if master.write_all(&r.bytes).is_err() {
                        break;
                    }
                }
                // The line stays busy until the last byte (request or reply) is through.
                line_free = t;
            }
            line
        })
        .map_err(|e| PtyError::Link {
            path: link.to_path_buf(),
            source: e,
        })?;
    Ok(PtyServer {
        device,
        link: link.to_path_buf(),
        stop,
        served,
        thread: Some(thread),
    })
}
