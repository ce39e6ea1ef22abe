//! What [`InstructionPacket::from_raw`] makes of packets the encoder never produces: the
//! round trips in `tests/codec.rs` cover every well-formed instruction, these the rest (the
//! instructions a protocol lacks, parameters of the wrong length, the bytes one protocol
//! ignores).

use super::{Instruction, InstructionPacket};
use crate::Protocol;
use crate::decode::{PacketError, RawPacket};

fn parse(protocol: Protocol, code: u8, params: &[u8]) -> Result<Instruction, PacketError> {
    let raw = RawPacket {
        protocol,
        id: 3,
        code,
        params: params.to_vec(),
        wire_len: 0,
    };
    InstructionPacket::from_raw(raw).map(|p| {
        assert_eq!((p.protocol, p.id), (protocol, 3));
        p.instruction
    })
}

/// The `BadParams` error `from_raw` gives for `instruction`.
fn bad(instruction: &'static str, expected: &'static str, got: usize) -> PacketError {
    PacketError::BadParams {
        instruction,
        expected,
        got,
    }
}

#[test]
fn instructions_protocol_1_lacks_are_unknown_there() {
    for code in [0x08, 0x10, 0x82, 0x93, 0x07] {
        assert_eq!(
            parse(Protocol::V1, code, &[1, 2, 3, 4, 5]),
            Err(PacketError::UnknownInstruction {
                protocol: Protocol::V1,
                code
            }),
            "{code:#04x}"
        );
    }
    assert_eq!(
        parse(Protocol::V2, 0x07, &[]),
        Err(PacketError::UnknownInstruction {
            protocol: Protocol::V2,
            code: 0x07
        })
    );
}

#[test]
fn parameterless_instructions_ignore_stray_bytes() {
    assert_eq!(parse(Protocol::V1, 0x01, &[9, 9]), Ok(Instruction::Ping));
    assert_eq!(parse(Protocol::V2, 0x05, &[9]), Ok(Instruction::Action));
    assert_eq!(parse(Protocol::V2, 0x08, &[9]), Ok(Instruction::Reboot));
    assert_eq!(
        parse(Protocol::V2, 0x10, &[0x01, 0x44]),
        Ok(Instruction::Clear {
            params: vec![0x01, 0x44]
        })
    );
}

#[test]
fn factory_reset_takes_its_option_in_protocol_2_only() {
    let reset = |option| Ok(Instruction::FactoryReset { option });
    assert_eq!(parse(Protocol::V1, 0x06, &[0x02]), reset(None));
    assert_eq!(parse(Protocol::V2, 0x06, &[0x02]), reset(Some(0x02)));
    assert_eq!(parse(Protocol::V2, 0x06, &[]), reset(None));
}

#[test]
fn reads_take_exactly_an_address_and_a_length() {
    let expected = "address and length, 2 bytes";
    assert_eq!(
        parse(Protocol::V1, 0x02, &[36]),
        Err(bad("read", expected, 1))
    );
    assert_eq!(
        parse(Protocol::V1, 0x02, &[36, 2, 0]),
        Err(bad("read", expected, 3))
    );
    let expected = "address and length, 4 bytes";
    assert_eq!(
        parse(Protocol::V2, 0x02, &[36, 0, 2]),
        Err(bad("read", expected, 3))
    );
    assert_eq!(
        parse(Protocol::V2, 0x02, &[0x84, 0x00, 0x04, 0x00]),
        Ok(Instruction::Read {
            address: 0x84,
            len: 4
        })
    );
}

#[test]
fn writes_and_registered_writes_need_a_data_byte() {
    let expected = "an address and at least one data byte";
    // Both are named "write" in the error.
    assert_eq!(
        parse(Protocol::V1, 0x03, &[30]),
        Err(bad("write", expected, 1))
    );
    assert_eq!(
        parse(Protocol::V1, 0x04, &[30]),
        Err(bad("write", expected, 1))
    );
    assert_eq!(
        parse(Protocol::V2, 0x04, &[30, 0]),
        Err(bad("write", expected, 2))
    );
    assert_eq!(
        parse(Protocol::V2, 0x04, &[30, 1, 7]),
        Ok(Instruction::RegWrite {
            address: 0x011E,
            data: vec![7]
        })
    );
}

#[test]
fn sync_read_needs_at_least_one_id() {
    let expected = "address, length and at least one ID";
    assert_eq!(
        parse(Protocol::V2, 0x82, &[0x84, 0, 4, 0]),
        Err(bad("sync read", expected, 4))
    );
}

#[test]
fn sync_write_needs_whole_entries_of_a_nonzero_length() {
    let header = "address and length";
    assert_eq!(
        parse(Protocol::V1, 0x83, &[30]),
        Err(bad("sync write", header, 1))
    );
    assert_eq!(
        parse(Protocol::V2, 0x83, &[30, 0, 2]),
        Err(bad("sync write", header, 3))
    );
    let entries = "whole (ID, data) entries";
    // No entries, a zero length, and an entry cut short.
    for p in [
        &[30u8, 2][..],
        &[30, 0, 1, 2],
        &[30, 2, 1, 0x10, 0x00, 2, 0x20],
    ] {
        assert_eq!(
            parse(Protocol::V1, 0x83, p),
            Err(bad("sync write", entries, p.len())),
            "{p:?}"
        );
    }
    assert_eq!(
        parse(Protocol::V2, 0x83, &[30, 0, 1, 0, 1, 0xAA, 2, 0xBB]),
        Ok(Instruction::SyncWrite {
            address: 30,
            len: 1,
            entries: vec![(1, vec![0xAA]), (2, vec![0xBB])]
        })
    );
}

#[test]
fn protocol_1_bulk_read_is_a_zero_then_length_id_address_triples() {
    let expected = "0x00 then (length, ID, address) triples";
    for p in [&[0u8, 2, 1][..], &[1, 2, 1, 36], &[0, 2, 1, 36, 2]] {
        assert_eq!(
            parse(Protocol::V1, 0x92, p),
            Err(bad("bulk read", expected, p.len())),
            "{p:?}"
        );
    }
    assert_eq!(
        parse(Protocol::V1, 0x92, &[0, 2, 1, 36, 4, 2, 30]),
        Ok(Instruction::BulkRead {
            entries: vec![(1, 36, 2), (2, 30, 4)]
        })
    );
}

#[test]
fn protocol_2_bulk_read_is_entries_of_five_bytes() {
    let expected = "(ID, address, length) entries of 5 bytes";
    for p in [&[][..], &[1u8, 0x84, 0, 4, 0, 2]] {
        assert_eq!(
            parse(Protocol::V2, 0x92, p),
            Err(bad("bulk read", expected, p.len())),
            "{p:?}"
        );
    }
}

#[test]
fn bulk_write_errors_count_every_parameter_byte() {
    // The second entry is cut short; the error still gives the whole packet's count.
    let first = [1u8, 0x40, 0, 1, 0, 0xAA];
    let short_header = [&first[..], &[2, 0x40, 0]].concat();
    assert_eq!(
        parse(Protocol::V2, 0x93, &short_header),
        Err(bad(
            "bulk write",
            "(ID, address, length, data) entries",
            short_header.len()
        ))
    );
    let short_data = [&first[..], &[2, 0x40, 0, 2, 0, 0xBB]].concat();
    assert_eq!(
        parse(Protocol::V2, 0x93, &short_data),
        Err(bad(
            "bulk write",
            "data as long as each entry says",
            short_data.len()
        ))
    );
    // No entries at all is a bulk write of nothing.
    assert_eq!(
        parse(Protocol::V2, 0x93, &[]),
        Ok(Instruction::BulkWrite {
            entries: Vec::new()
        })
    );
}
