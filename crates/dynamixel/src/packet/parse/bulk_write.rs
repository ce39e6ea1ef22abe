//! 0x93 Bulk Write (Protocol 2.0): different ranges to several servos.

use super::{Params, u16le};
use crate::decode::PacketError;
use crate::packet::Instruction;

/// A bulk write: (ID, address, length, data of that length) entries, each as long as it
/// says; no entries at all is a bulk write of nothing.
pub(super) fn parse(p: &Params<'_>) -> Result<Instruction, PacketError> {
    let mut entries = Vec::new();
    let mut rest = p.bytes;
    while !rest.is_empty() {
        if rest.len() < 5 {
            return Err(p.bad("bulk write", "(ID, address, length, data) entries"));
        }
        let n = usize::from(u16le(rest, 3));
        if rest.len() < 5 + n {
            return Err(p.bad("bulk write", "data as long as each entry says"));
        }
        entries.push((rest[0], u16le(rest, 1), rest[5..5 + n].to_vec()));
        rest = &rest[5 + n..];
    }
    Ok(Instruction::BulkWrite { entries })
}
