//! Fuzzes the streaming packet decoder with arbitrary bytes fed in arbitrary chunks: it must
//! never panic, every packet it yields must read as an instruction or a status without
//! panicking, and every instruction it yields must encode back to bytes that decode to the
//! same instruction.
#![no_main]

use armlab_dynamixel::{Decoder, InstructionPacket, StatusPacket};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&chunk, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(chunk % 17) + 1;
    let mut d = Decoder::new();
    for piece in bytes.chunks(chunk) {
        d.push(piece);
        while let Some(r) = d.next_packet() {
            let Ok(raw) = r else { continue };
            let _ = StatusPacket::from_raw(raw.clone());
            if let Ok(ins) = InstructionPacket::from_raw(raw) {
                if let Ok(again) = ins.encode() {
                    let mut d2 = Decoder::new();
                    d2.push(&again);
                    let back = d2
                        .next_packet()
                        .and_then(|r| r.ok())
                        .and_then(|raw| InstructionPacket::from_raw(raw).ok());
                    assert_eq!(back.as_ref(), Some(&ins), "re-encoded instruction differs");
                }
            }
        }
    }
});
