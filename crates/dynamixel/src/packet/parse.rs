//! Reading a raw packet as an instruction (what a servo does with what it hears). The
//! instruction byte picks the parser, one per instruction with parameters (in `parse/`, in
//! the style of the `dynamixel2` crate's one file per instruction); each checks its
//! parameters for the packet's protocol.

mod bulk_read;
mod bulk_write;
mod read;
mod sync_read;
mod sync_write;
mod write;

use super::{Instruction, InstructionPacket};
use crate::Protocol;
use crate::decode::{PacketError, RawPacket};

impl InstructionPacket {
    /// Reads a raw packet as an instruction (what a servo does with what it hears).
    pub fn from_raw(raw: RawPacket) -> Result<Self, PacketError> {
        let instruction = instruction(raw.code, &Params::new(raw.protocol, &raw.params))?;
        Ok(InstructionPacket {
            protocol: raw.protocol,
            id: raw.id,
            instruction,
        })
    }
}

/// The instruction `code` names, with its parameters read from `p`.
fn instruction(code: u8, p: &Params<'_>) -> Result<Instruction, PacketError> {
    Ok(match (code, p.v2) {
        (0x01, _) => Instruction::Ping,
        (0x02, _) => read::parse(p)?,
        (0x03 | 0x04, _) => write::parse(p, code == 0x04)?,
        (0x05, _) => Instruction::Action,
        // Protocol 1.0's reset has no option; a stray byte there is not one.
        (0x06, _) => Instruction::FactoryReset {
            option: p.bytes.first().copied().filter(|_| p.v2),
        },
        (0x08, true) => Instruction::Reboot,
        (0x10, true) => Instruction::Clear {
            params: p.bytes.to_vec(),
        },
        (0x82, true) => sync_read::parse(p)?,
        (0x83, _) => sync_write::parse(p)?,
        (0x92, false) => bulk_read::parse_v1(p)?,
        (0x92, true) => bulk_read::parse_v2(p)?,
        (0x93, true) => bulk_write::parse(p)?,
        (code, _) => {
            return Err(PacketError::UnknownInstruction {
                protocol: p.protocol,
                code,
            });
        }
    })
}

/// An instruction's parameter bytes and the protocol that lays them out.
struct Params<'a> {
    protocol: Protocol,
    /// Protocol 2.0: addresses and lengths are two bytes, little-endian.
    v2: bool,
    bytes: &'a [u8],
}

impl<'a> Params<'a> {
    fn new(protocol: Protocol, bytes: &'a [u8]) -> Self {
        Params {
            protocol,
            v2: protocol == Protocol::V2,
            bytes,
        }
    }

    fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Bytes of an address or length field: 1 in Protocol 1.0, 2 in 2.0.
    fn field_width(&self) -> usize {
        if self.v2 { 2 } else { 1 }
    }

    /// The `n`-th address or length field from the start (0: the address).
    fn field(&self, n: usize) -> u16 {
        if self.v2 {
            u16le(self.bytes, 2 * n)
        } else {
            u16::from(self.bytes[n])
        }
    }

    /// Parameters that do not fit `instruction`; the count is of all its parameter bytes,
    /// wherever the parser found the fault.
    fn bad(&self, instruction: &'static str, expected: &'static str) -> PacketError {
        PacketError::BadParams {
            instruction,
            expected,
            got: self.len(),
        }
    }
}

/// The little-endian u16 at `p[i..i + 2]`.
fn u16le(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}
