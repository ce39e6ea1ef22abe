//! The driver: one request and its replies at a time over a [`Transport`], for both
//! protocols. Timeouts, retries, echo skipping, and counters for the bus panel. Status error
//! flags come back with the data so each servo's alarms can be shown.

use super::transport::{Transport, TransportError};
use crate::{
    BROADCAST_ID, DecodeError, Decoder, EncodeError, Instruction, InstructionPacket, PacketError,
    Protocol, ServoModel, StatusPacket,
};
use serde::Serialize;
use std::time::{Duration, Instant};

/// How the driver talks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusConfig {
    /// How long to wait for a reply before giving up on it.
    pub timeout: Duration,
    /// How many times a failed read is tried again.
    pub retries: u32,
    /// The adapter echoes what is sent (some home-made half-duplex adapters): read the echo
    /// back and drop it before looking for the reply.
    pub skip_echo: bool,
}

impl Default for BusConfig {
    fn default() -> Self {
        BusConfig {
            // USB adapters buffer up to their latency timer (16 ms on FTDI by default).
            timeout: Duration::from_millis(25),
            retries: 2,
            skip_echo: false,
        }
    }
}

/// Counters for the bus panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct BusStats {
    /// Instruction packets sent.
    pub packets_sent: u64,
    /// Status packets received intact.
    pub packets_received: u64,
    /// Replies that never came.
    pub timeouts: u64,
    /// Frames whose checksum or CRC was wrong.
    pub integrity_errors: u64,
    /// Replies that were intact but made no sense (wrong ID, wrong length).
    pub malformed: u64,
    /// Requests tried again.
    pub retries: u64,
    /// Bytes skipped while looking for a header.
    pub garbage_bytes: u64,
    /// Bytes on the wire, both directions.
    pub wire_bytes: u64,
}

/// What a servo answered to a read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reply {
    /// The data read.
    pub data: Vec<u8>,
    /// The status error byte (1.0 flags; 2.0 bit 7 = hardware alert).
    pub error: u8,
}

/// One result per servo of a multi-servo read, in request order.
pub type PerServo = Vec<(u8, Result<Reply, BusError>)>;

/// Ping result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PingInfo {
    /// Model number register.
    pub model_number: u16,
    /// Firmware version.
    pub firmware: u8,
}

/// A servo found by a scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Found {
    /// Its ID.
    pub id: u8,
    /// Protocol it answered in.
    pub protocol: Protocol,
    /// Model number.
    pub model_number: u16,
    /// Known model, if the number is one armlab knows.
    #[serde(skip)]
    pub model: Option<ServoModel>,
    /// Firmware version.
    pub firmware: u8,
}

/// Why a request failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BusError {
    /// The transport failed (port gone).
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// No reply in time.
    #[error(
        "servo {id} (Protocol {protocol}) did not answer within {timeout_ms} ms: check its power, cable and ID"
    )]
    Timeout {
        /// Servo asked.
        id: u8,
        /// Protocol used.
        protocol: Protocol,
        /// How long was waited.
        timeout_ms: u64,
    },
    /// The reply arrived with a wrong checksum or CRC.
    #[error("servo {id} (Protocol {protocol}) answered, but the reply was damaged on the wire")]
    Corrupt {
        /// Servo asked.
        id: u8,
        /// Protocol used.
        protocol: Protocol,
    },
    /// The servo rejected the request (1.0: instruction, checksum or range flag; 2.0: an
    /// error number).
    #[error("servo {id} rejected the request: {}", describe_error(*protocol, *error))]
    Rejected {
        /// Servo.
        id: u8,
        /// Protocol.
        protocol: Protocol,
        /// Its error byte.
        error: u8,
    },
    /// An intact reply that does not fit the request.
    #[error("servo {id} answered with {got} data bytes where {expected} were asked for")]
    WrongLength {
        /// Servo.
        id: u8,
        /// Bytes asked for.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
    /// The echo of the request did not match what was sent.
    #[error(
        "the adapter's echo did not match what was sent; is --skip-echo right for this adapter?"
    )]
    EchoMismatch,
    /// The request cannot be encoded.
    #[error(transparent)]
    Encode(#[from] EncodeError),
}

impl BusError {
    /// Whether the link itself is gone (as opposed to one servo not answering).
    pub fn is_link_down(&self) -> bool {
        matches!(self, BusError::Transport(_))
    }
}

/// The error byte in words.
pub fn describe_error(protocol: Protocol, error: u8) -> String {
    match protocol {
        Protocol::V1 => {
            let names = [
                "input voltage",
                "angle limit",
                "overheating",
                "range",
                "checksum",
                "overload",
                "instruction",
            ];
            let set: Vec<&str> = (0..7)
                .filter(|b| error & (1 << b) != 0)
                .map(|b| names[b])
                .collect();
            if set.is_empty() {
                "no error".into()
            } else {
                format!("{} error", set.join(", "))
            }
        }
        Protocol::V2 => {
            let number = match error & 0x7F {
                0 => "no error",
                1 => "result fail",
                2 => "instruction error",
                3 => "CRC error",
                4 => "data range error",
                5 => "data length error",
                6 => "data limit error",
                7 => "access error",
                _ => "unknown error",
            };
            if error & 0x80 != 0 {
                format!("{number} (hardware alert)")
            } else {
                number.into()
            }
        }
    }
}

/// Whether the error byte means the request was not carried out (as opposed to alarm flags
/// that ride along with valid data).
fn rejects(protocol: Protocol, error: u8) -> bool {
    match protocol {
        // Instruction, checksum and range errors mean the packet was refused.
        Protocol::V1 => error & (0x40 | 0x10 | 0x08) != 0,
        Protocol::V2 => error & 0x7F != 0,
    }
}

/// The driver.
#[derive(Debug)]
pub struct Bus<T: Transport> {
    transport: T,
    decoder: Decoder,
    config: BusConfig,
    stats: BusStats,
}

impl<T: Transport> Bus<T> {
    /// A driver on `transport`.
    pub fn new(transport: T, config: BusConfig) -> Self {
        Bus {
            transport,
            decoder: Decoder::new(),
            config,
            stats: BusStats::default(),
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> BusStats {
        BusStats {
            garbage_bytes: self.decoder.garbage_bytes,
            ..self.stats
        }
    }

    /// The configuration.
    pub fn config(&self) -> &BusConfig {
        &self.config
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// The transport, mutably (fault injection on a simulated line).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Replaces the transport (after reconnecting), keeping the counters.
    pub fn replace_transport(&mut self, transport: T) {
        self.transport = transport;
        self.decoder.clear();
    }

    /// Sends a packet (and swallows its echo when configured to).
    pub fn send(&mut self, packet: &InstructionPacket) -> Result<(), BusError> {
        let bytes = packet.encode()?;
        // Anything still buffered belongs to an exchange that is over.
        self.transport.discard_input()?;
        self.decoder.clear();
        self.transport.write_all(&bytes)?;
        self.stats.packets_sent += 1;
        self.stats.wire_bytes += bytes.len() as u64;
        if self.config.skip_echo {
            let deadline = Instant::now() + self.config.timeout;
            let mut echo = Vec::with_capacity(bytes.len());
            let mut buf = [0u8; 256];
            while echo.len() < bytes.len() {
                let want = (bytes.len() - echo.len()).min(buf.len());
                let n = self.transport.read_some(&mut buf[..want], deadline)?;
                if n == 0 {
                    return Err(BusError::EchoMismatch);
                }
                echo.extend_from_slice(&buf[..n]);
            }
            if echo != bytes {
                return Err(BusError::EchoMismatch);
            }
        }
        Ok(())
    }

    /// Waits for the status packet of `id` in `protocol` until `deadline`. Intact packets
    /// from other IDs are counted and skipped.
    pub fn receive(
        &mut self,
        protocol: Protocol,
        id: u8,
        deadline: Instant,
    ) -> Result<StatusPacket, BusError> {
        let mut buf = [0u8; 512];
        loop {
            while let Some(r) = self.decoder.next_packet() {
                match r {
                    Ok(raw) => {
                        self.stats.wire_bytes += raw.wire_len as u64;
                        if raw.protocol != protocol || raw.id != id {
                            self.stats.malformed += 1;
                            continue;
                        }
                        match StatusPacket::from_raw(raw) {
                            Ok(s) => {
                                self.stats.packets_received += 1;
                                return Ok(s);
                            }
                            Err(PacketError::NotStatus { .. }) | Err(_) => {
                                self.stats.malformed += 1;
                            }
                        }
                    }
                    Err(DecodeError::Integrity {
                        protocol: p,
                        id: got,
                        ..
                    }) => {
                        self.stats.integrity_errors += 1;
                        // The awaited reply arrived damaged: no need to wait out the timeout.
                        if p == protocol && got == id {
                            return Err(BusError::Corrupt { id, protocol });
                        }
                    }
                }
            }
            let n = self.transport.read_some(&mut buf, deadline)?;
            if n == 0 {
                self.stats.timeouts += 1;
                return Err(BusError::Timeout {
                    id,
                    protocol,
                    timeout_ms: self.config.timeout.as_millis() as u64,
                });
            }
            self.decoder.push(&buf[..n]);
        }
    }

    /// One request and its reply, tried again on timeout or a bad reply.
    pub fn transact(&mut self, packet: &InstructionPacket) -> Result<StatusPacket, BusError> {
        let mut attempt = 0;
        loop {
            let result = self.send(packet).and_then(|()| {
                let deadline = Instant::now() + self.config.timeout;
                self.receive(packet.protocol, packet.id, deadline)
            });
            match result {
                Ok(s) => return Ok(s),
                Err(e) if e.is_link_down() || attempt >= self.config.retries => return Err(e),
                Err(_) => {
                    attempt += 1;
                    self.stats.retries += 1;
                }
            }
        }
    }

    /// Sends a packet that gets no reply (broadcast, sync write).
    pub fn send_only(&mut self, packet: &InstructionPacket) -> Result<(), BusError> {
        self.send(packet)
    }

    fn check_read(&mut self, id: u8, len: usize, s: StatusPacket) -> Result<Reply, BusError> {
        if rejects(s.protocol, s.error) {
            return Err(BusError::Rejected {
                id,
                protocol: s.protocol,
                error: s.error,
            });
        }
        if s.params.len() != len {
            self.stats.malformed += 1;
            return Err(BusError::WrongLength {
                id,
                expected: len,
                got: s.params.len(),
            });
        }
        Ok(Reply {
            data: s.params,
            error: s.error,
        })
    }

    /// Reads `len` bytes at `address` of one servo.
    pub fn read(
        &mut self,
        protocol: Protocol,
        id: u8,
        address: u16,
        len: u16,
    ) -> Result<Reply, BusError> {
        let mut attempt = 0;
        loop {
            let p = InstructionPacket::new(protocol, id, Instruction::Read { address, len });
            let r = self
                .transact(&p)
                .and_then(|s| self.check_read(id, usize::from(len), s));
            match r {
                Err(BusError::WrongLength { .. }) if attempt < self.config.retries => {
                    attempt += 1;
                    self.stats.retries += 1;
                }
                other => return other,
            }
        }
    }

    /// Writes bytes at `address` of one servo and waits for its acknowledgement; returns its
    /// error byte (alarm flags).
    pub fn write(
        &mut self,
        protocol: Protocol,
        id: u8,
        address: u16,
        data: &[u8],
    ) -> Result<u8, BusError> {
        let p = InstructionPacket::new(
            protocol,
            id,
            Instruction::Write {
                address,
                data: data.to_vec(),
            },
        );
        if id == BROADCAST_ID {
            self.send_only(&p)?;
            return Ok(0);
        }
        let s = self.transact(&p)?;
        if rejects(protocol, s.error) {
            return Err(BusError::Rejected {
                id,
                protocol,
                error: s.error,
            });
        }
        Ok(s.error)
    }

    /// The same range to several servos in one packet (no replies).
    pub fn sync_write(
        &mut self,
        protocol: Protocol,
        address: u16,
        len: u16,
        entries: Vec<(u8, Vec<u8>)>,
    ) -> Result<(), BusError> {
        let p = InstructionPacket::new(
            protocol,
            BROADCAST_ID,
            Instruction::SyncWrite {
                address,
                len,
                entries,
            },
        );
        self.send_only(&p)
    }

    /// Protocol 2.0 sync read: the same range from several servos; one result per ID, in
    /// order. Servos that fail are asked again one by one.
    pub fn sync_read(&mut self, address: u16, len: u16, ids: &[u8]) -> Result<PerServo, BusError> {
        let p = InstructionPacket::new(
            Protocol::V2,
            BROADCAST_ID,
            Instruction::SyncRead {
                address,
                len,
                ids: ids.to_vec(),
            },
        );
        self.send(&p)?;
        self.collect_replies(Protocol::V2, ids.iter().map(|&id| (id, address, len)))
    }

    /// Protocol 1.0 bulk read (MX series): different ranges from several servos in one
    /// packet; one result per entry, in order.
    pub fn bulk_read_v1(&mut self, entries: &[(u8, u16, u16)]) -> Result<PerServo, BusError> {
        let p = InstructionPacket::new(
            Protocol::V1,
            BROADCAST_ID,
            Instruction::BulkRead {
                entries: entries.to_vec(),
            },
        );
        self.send(&p)?;
        self.collect_replies(Protocol::V1, entries.iter().copied())
    }

    /// Gathers the replies of a multi-servo read, then retries the missing ones singly.
    fn collect_replies(
        &mut self,
        protocol: Protocol,
        entries: impl Iterator<Item = (u8, u16, u16)>,
    ) -> Result<PerServo, BusError> {
        let entries: Vec<_> = entries.collect();
        let mut out = Vec::with_capacity(entries.len());
        let mut deadline = Instant::now() + self.config.timeout;
        for &(id, address, len) in &entries {
            let r = match self.receive(protocol, id, deadline) {
                Ok(s) => self.check_read(id, usize::from(len), s),
                Err(e) if e.is_link_down() => return Err(e),
                Err(e) => Err(e),
            };
            let r = match r {
                Ok(reply) => Ok(reply),
                Err(_) if self.config.retries > 0 => {
                    self.stats.retries += 1;
                    match self.read(protocol, id, address, len) {
                        Err(e) if e.is_link_down() => return Err(e),
                        other => other,
                    }
                }
                Err(e) => Err(e),
            };
            out.push((id, r));
            deadline = Instant::now() + self.config.timeout;
        }
        Ok(out)
    }

    /// Pings one servo: model number and firmware (Protocol 1.0 reads them, as ROBOTIS's SDK
    /// does).
    pub fn ping(&mut self, protocol: Protocol, id: u8) -> Result<PingInfo, BusError> {
        let s = self.transact(&InstructionPacket::new(protocol, id, Instruction::Ping))?;
        match protocol {
            Protocol::V2 => {
                if s.params.len() != 3 {
                    return Err(BusError::WrongLength {
                        id,
                        expected: 3,
                        got: s.params.len(),
                    });
                }
                Ok(PingInfo {
                    model_number: u16::from_le_bytes([s.params[0], s.params[1]]),
                    firmware: s.params[2],
                })
            }
            Protocol::V1 => {
                let r = self.read(Protocol::V1, id, 0, 3)?;
                Ok(PingInfo {
                    model_number: u16::from_le_bytes([r.data[0], r.data[1]]),
                    firmware: r.data[2],
                })
            }
        }
    }

    /// Pings every ID of `ids` in `protocol`; `progress` is called with each ID tried.
    pub fn scan(
        &mut self,
        protocol: Protocol,
        ids: impl IntoIterator<Item = u8>,
        mut progress: impl FnMut(u8),
    ) -> Result<Vec<Found>, BusError> {
        let saved = self.config.retries;
        self.config.retries = 0;
        let mut found = Vec::new();
        for id in ids {
            progress(id);
            match self.ping(protocol, id) {
                Ok(info) => found.push(Found {
                    id,
                    protocol,
                    model_number: info.model_number,
                    model: ServoModel::from_model_number(info.model_number),
                    firmware: info.firmware,
                }),
                Err(e) if e.is_link_down() => {
                    self.config.retries = saved;
                    return Err(e);
                }
                Err(_) => {}
            }
        }
        self.config.retries = saved;
        Ok(found)
    }
}
