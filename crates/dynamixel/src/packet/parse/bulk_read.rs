//! 0x92 Bulk Read: different ranges from several servos, laid out differently by the two
//! protocols.

use super::{Params, u16le};
use crate::decode::PacketError;
use crate::packet::Instruction;

/// Protocol 1.0 (MX series): a 0x00, then (length, ID, address) triples, at least one.
pub(super) fn parse_v1(p: &Params<'_>) -> Result<Instruction, PacketError> {
    let b = p.bytes;
    if b.len() < 4 || b[0] != 0 || (b.len() - 1) % 3 != 0 {
        return Err(p.bad("bulk read", "0x00 then (length, ID, address) triples"));
    }
    Ok(Instruction::BulkRead {
        entries: b[1..]
            .chunks(3)
            .map(|c| (c[1], u16::from(c[2]), u16::from(c[0])))
            .collect(),
    })
}

/// Protocol 2.0: (ID, address, length) entries of 5 bytes, at least one.
pub(super) fn parse_v2(p: &Params<'_>) -> Result<Instruction, PacketError> {
    let b = p.bytes;
    if b.is_empty() || b.len() % 5 != 0 {
        return Err(p.bad("bulk read", "(ID, address, length) entries of 5 bytes"));
    }
    Ok(Instruction::BulkRead {
        entries: b
            .chunks(5)
            .map(|c| (c[0], u16le(c, 1), u16le(c, 3)))
            .collect(),
    })
}
