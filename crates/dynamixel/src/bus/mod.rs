//! The bus: transports (serial port, pseudo-terminal, in-memory), and the driver that turns
//! requests into packets with timeouts, retries, echo skipping and error counting. It speaks
//! both protocols on one line; it does not know what a joint is.

pub mod driver;
pub mod memory;
pub mod serial;
pub mod transport;

pub use driver::{Bus, BusConfig, BusError, BusStats, Found, PingInfo, Reply};
pub use memory::{MemoryEnd, memory_link};
pub use serial::SerialTransport;
pub use transport::{Transport, TransportError, byte_time_at, precise_wait};
