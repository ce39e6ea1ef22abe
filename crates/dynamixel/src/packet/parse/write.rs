//! 0x03 Write and 0x04 Reg Write: an address and the data to write there.

use super::Params;
use crate::decode::PacketError;
use crate::packet::Instruction;

/// A write (a registered one, for Action, when `registered`): an address field and at least
/// one data byte. Both are named "write" in the error.
pub(super) fn parse(p: &Params<'_>, registered: bool) -> Result<Instruction, PacketError> {
    let data_at = p.field_width();
    if p.len() <= data_at {
        return Err(p.bad("write", "an address and at least one data byte"));
    }
    let address = p.field(0);
    let data = p.bytes[data_at..].to_vec();
    Ok(if registered {
        Instruction::RegWrite { address, data }
    } else {
        Instruction::Write { address, data }
    })
}
