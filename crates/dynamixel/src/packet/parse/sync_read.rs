//! 0x82 Sync Read (Protocol 2.0): one range from several servos.

use super::Params;
use crate::decode::PacketError;
use crate::packet::Instruction;

/// A sync read: an address, a length and the IDs that answer, in reply order.
pub(super) fn parse(p: &Params<'_>) -> Result<Instruction, PacketError> {
    if p.len() < 5 {
        return Err(p.bad("sync read", "address, length and at least one ID"));
    }
    Ok(Instruction::SyncRead {
        address: p.field(0),
        len: p.field(1),
        ids: p.bytes[4..].to_vec(),
    })
}
