//! 0x02 Read: an address and a length.

use super::Params;
use crate::decode::PacketError;
use crate::packet::Instruction;

/// A read: exactly an address and a length field.
pub(super) fn parse(p: &Params<'_>) -> Result<Instruction, PacketError> {
    if p.len() != 2 * p.field_width() {
        let expected = if p.v2 {
            "address and length, 4 bytes"
        } else {
            "address and length, 2 bytes"
        };
        return Err(p.bad("read", expected));
    }
    Ok(Instruction::Read {
        address: p.field(0),
        len: p.field(1),
    })
}
