//! 0x83 Sync Write: one range to several servos.

use super::Params;
use crate::decode::PacketError;
use crate::packet::Instruction;

/// A sync write: an address and a length field, then (ID, `len` data bytes) entries, at
/// least one.
pub(super) fn parse(p: &Params<'_>) -> Result<Instruction, PacketError> {
    let entries_at = 2 * p.field_width();
    if p.len() < entries_at {
        return Err(p.bad("sync write", "address and length"));
    }
    let (address, len) = (p.field(0), p.field(1));
    let rest = &p.bytes[entries_at..];
    let stride = usize::from(len) + 1;
    if len == 0 || rest.is_empty() || rest.len() % stride != 0 {
        return Err(p.bad("sync write", "whole (ID, data) entries"));
    }
    Ok(Instruction::SyncWrite {
        address,
        len,
        entries: rest
            .chunks(stride)
            .map(|c| (c[0], c[1..].to_vec()))
            .collect(),
    })
}
