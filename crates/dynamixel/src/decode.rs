//! Finding packets in a byte stream. The line is shared by both protocols, so the decoder
//! recognises either header, skips garbage, waits for the rest of a partial packet, and after
//! a corrupt one resynchronises at the next header. A raw packet is then read as an
//! instruction (by a servo) or a status (by the driver).

use super::Protocol;
use super::checksum::{checksum_v1, crc16};
use super::packet::{
    BROADCAST_ID, Instruction, InstructionPacket, MAX_BODY_LEN, STATUS_V2, StatusPacket, unstuff,
};

/// A packet found on the line: header and integrity checked, stuffing removed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawPacket {
    /// Which protocol's frame it was.
    pub protocol: Protocol,
    /// ID field.
    pub id: u8,
    /// Instruction byte (1.0 status packets: the error byte; 2.0 status: 0x55).
    pub code: u8,
    /// Parameters, unstuffed.
    pub params: Vec<u8>,
    /// Bytes the frame took on the wire.
    pub wire_len: usize,
}

/// Something wrong on the line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// A frame whose checksum or CRC does not match (the decoder has moved past its header).
    #[error(
        "Protocol {protocol} packet from ID {id}: integrity check {got:#06x}, expected {expected:#06x}"
    )]
    Integrity {
        /// Protocol of the frame.
        protocol: Protocol,
        /// ID field of the frame.
        id: u8,
        /// Check value computed over the bytes.
        expected: u16,
        /// Check value the frame carries.
        got: u16,
    },
}

/// Streaming decoder: push bytes as they arrive, pull packets out.
#[derive(Debug, Default, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    /// Bytes skipped as garbage so far.
    pub garbage_bytes: u64,
}

impl Decoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Forgets everything buffered (a new transaction starts).
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Bytes buffered and not yet part of a packet.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    fn skip(&mut self, n: usize) {
        let n = n.min(self.buf.len());
        self.garbage_bytes += n as u64;
        self.buf.drain(..n);
    }

    /// The next packet, an integrity error, or `None` when more bytes are needed.
    pub fn next_packet(&mut self) -> Option<Result<RawPacket, DecodeError>> {
        loop {
            // Drop everything before the next `FF FF`.
            let start = self
                .buf
                .windows(2)
                .position(|w| w == [0xFF, 0xFF])
                .unwrap_or(self.buf.len().saturating_sub(1));
            if start > 0 {
                self.skip(start);
            }
            if self.buf.len() < 4 {
                return None;
            }
            let b = &self.buf;
            if b[2] == 0xFF {
                // `FF FF FF`: the first FF is noise; the header may start one later.
                self.skip(1);
                continue;
            }
            if b[2] == 0xFD && b[3] == 0x00 {
                match self.try_v2() {
                    Step::NeedMore => return None,
                    Step::Resync => continue,
                    Step::Done(r) => return Some(r),
                }
            }
            match self.try_v1() {
                Step::NeedMore => return None,
                Step::Resync => continue,
                Step::Done(r) => return Some(r),
            }
        }
    }

    fn try_v1(&mut self) -> Step {
        let b = &self.buf;
        let (id, len) = (b[2], usize::from(b[3]));
        if len < 2 || id == 0xFF {
            self.skip(1);
            return Step::Resync;
        }
        let total = 4 + len;
        if b.len() < total {
            return Step::NeedMore;
        }
        let expected = checksum_v1(&b[2..total - 1]);
        let got = b[total - 1];
        if expected != got {
            // Not a packet after all, or a damaged one: look for a header inside it.
            self.skip(1);
            return Step::Done(Err(DecodeError::Integrity {
                protocol: Protocol::V1,
                id,
                expected: u16::from(expected),
                got: u16::from(got),
            }));
        }
        let pkt = RawPacket {
            protocol: Protocol::V1,
            id,
            code: b[4],
            params: b[5..total - 1].to_vec(),
            wire_len: total,
        };
        self.buf.drain(..total);
        Step::Done(Ok(pkt))
    }

    fn try_v2(&mut self) -> Step {
        let b = &self.buf;
        if b.len() < 7 {
            return Step::NeedMore;
        }
        let id = b[4];
        let len = usize::from(u16::from_le_bytes([b[5], b[6]]));
        if !(3..=MAX_BODY_LEN + 2).contains(&len) || id == 0xFF || id == 0xFD {
            self.skip(1);
            return Step::Resync;
        }
        let total = 7 + len;
        if b.len() < total {
            return Step::NeedMore;
        }
        let expected = crc16(&b[..total - 2]);
        let got = u16::from_le_bytes([b[total - 2], b[total - 1]]);
        if expected != got {
            self.skip(1);
            return Step::Done(Err(DecodeError::Integrity {
                protocol: Protocol::V2,
                id,
                expected,
                got,
            }));
        }
        let body = unstuff(&b[7..total - 2]);
        let pkt = RawPacket {
            protocol: Protocol::V2,
            id,
            code: body[0],
            params: body[1..].to_vec(),
            wire_len: total,
        };
        self.buf.drain(..total);
        Step::Done(Ok(pkt))
    }
}

enum Step {
    NeedMore,
    Resync,
    Done(Result<RawPacket, DecodeError>),
}

/// A raw packet that is not a valid instruction or status.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PacketError {
    /// Unknown instruction byte.
    #[error("unknown instruction {code:#04x} (Protocol {protocol})")]
    UnknownInstruction {
        /// Protocol.
        protocol: Protocol,
        /// The byte.
        code: u8,
    },
    /// Parameters of the wrong length for the instruction.
    #[error("{instruction} with {got} parameter bytes: {expected}")]
    BadParams {
        /// Instruction name.
        instruction: &'static str,
        /// What was expected.
        expected: &'static str,
        /// How many arrived.
        got: usize,
    },
    /// A Protocol 2.0 frame that should be a status packet is not.
    #[error("Protocol 2.0 packet with instruction {code:#04x} where a status (0x55) was expected")]
    NotStatus {
        /// Its instruction byte.
        code: u8,
    },
}

fn u16le(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

impl StatusPacket {
    /// Reads a raw packet as a status packet.
    pub fn from_raw(raw: RawPacket) -> Result<Self, PacketError> {
        match raw.protocol {
            Protocol::V1 => Ok(StatusPacket {
                protocol: Protocol::V1,
                id: raw.id,
                error: raw.code,
                params: raw.params,
            }),
            Protocol::V2 => {
                if raw.code != STATUS_V2 {
                    return Err(PacketError::NotStatus { code: raw.code });
                }
                let Some((&error, data)) = raw.params.split_first() else {
                    return Err(PacketError::BadParams {
                        instruction: "status",
                        expected: "an error byte",
                        got: 0,
                    });
                };
                Ok(StatusPacket {
                    protocol: Protocol::V2,
                    id: raw.id,
                    error,
                    params: data.to_vec(),
                })
            }
        }
    }
}

impl InstructionPacket {
    /// Reads a raw packet as an instruction (what a servo does with what it hears).
    pub fn from_raw(raw: RawPacket) -> Result<Self, PacketError> {
        let p = &raw.params;
        let bad = |instruction, expected| PacketError::BadParams {
            instruction,
            expected,
            got: p.len(),
        };
        let v2 = raw.protocol == Protocol::V2;
        let instruction = match (raw.code, v2) {
            (0x01, _) => Instruction::Ping,
            (0x02, false) => {
                if p.len() != 2 {
                    return Err(bad("read", "address and length, 2 bytes"));
                }
                Instruction::Read {
                    address: u16::from(p[0]),
                    len: u16::from(p[1]),
                }
            }
            (0x02, true) => {
                if p.len() != 4 {
                    return Err(bad("read", "address and length, 4 bytes"));
                }
                Instruction::Read {
                    address: u16le(p, 0),
                    len: u16le(p, 2),
                }
            }
            (0x03 | 0x04, _) => {
                let a = if v2 { 2 } else { 1 };
                if p.len() <= a {
                    return Err(bad("write", "an address and at least one data byte"));
                }
                let address = if v2 { u16le(p, 0) } else { u16::from(p[0]) };
                let data = p[a..].to_vec();
                if raw.code == 0x03 {
                    Instruction::Write { address, data }
                } else {
                    Instruction::RegWrite { address, data }
                }
            }
            (0x05, _) => Instruction::Action,
            (0x06, _) => Instruction::FactoryReset {
                option: p.first().copied().filter(|_| v2),
            },
            (0x08, true) => Instruction::Reboot,
            (0x10, true) => Instruction::Clear { params: p.clone() },
            (0x82, true) => {
                if p.len() < 5 {
                    return Err(bad("sync read", "address, length and at least one ID"));
                }
                Instruction::SyncRead {
                    address: u16le(p, 0),
                    len: u16le(p, 2),
                    ids: p[4..].to_vec(),
                }
            }
            (0x83, _) => {
                let (address, len, rest) = if v2 {
                    if p.len() < 4 {
                        return Err(bad("sync write", "address and length"));
                    }
                    (u16le(p, 0), u16le(p, 2), &p[4..])
                } else {
                    if p.len() < 2 {
                        return Err(bad("sync write", "address and length"));
                    }
                    (u16::from(p[0]), u16::from(p[1]), &p[2..])
                };
                let stride = usize::from(len) + 1;
                if len == 0 || rest.is_empty() || rest.len() % stride != 0 {
                    return Err(bad("sync write", "whole (ID, data) entries"));
                }
                Instruction::SyncWrite {
                    address,
                    len,
                    entries: rest
                        .chunks(stride)
                        .map(|c| (c[0], c[1..].to_vec()))
                        .collect(),
                }
            }
            (0x92, false) => {
                if p.len() < 4 || p[0] != 0 || (p.len() - 1) % 3 != 0 {
                    return Err(bad("bulk read", "0x00 then (length, ID, address) triples"));
                }
                Instruction::BulkRead {
                    entries: p[1..]
                        .chunks(3)
                        .map(|c| (c[1], u16::from(c[2]), u16::from(c[0])))
                        .collect(),
                }
            }
            (0x92, true) => {
                if p.is_empty() || p.len() % 5 != 0 {
                    return Err(bad("bulk read", "(ID, address, length) entries of 5 bytes"));
                }
                Instruction::BulkRead {
                    entries: p
                        .chunks(5)
                        .map(|c| (c[0], u16le(c, 1), u16le(c, 3)))
                        .collect(),
                }
            }
            (0x93, true) => {
                let mut entries = Vec::new();
                let mut rest = &p[..];
                while !rest.is_empty() {
                    if rest.len() < 5 {
                        return Err(bad("bulk write", "(ID, address, length, data) entries"));
                    }
                    let n = usize::from(u16le(rest, 3));
                    if rest.len() < 5 + n {
                        return Err(bad("bulk write", "data as long as each entry says"));
                    }
                    entries.push((rest[0], u16le(rest, 1), rest[5..5 + n].to_vec()));
                    rest = &rest[5 + n..];
                }
                Instruction::BulkWrite { entries }
            }
            (code, _) => {
                return Err(PacketError::UnknownInstruction {
                    protocol: raw.protocol,
                    code,
                });
            }
        };
        Ok(InstructionPacket {
            protocol: raw.protocol,
            id: raw.id,
            instruction,
        })
    }

    /// Whether servos stay silent for this packet (broadcast, except 2.0's broadcast ping
    /// and the multi-servo reads, whose listed servos answer).
    pub fn is_broadcast(&self) -> bool {
        self.id == BROADCAST_ID
    }
}
