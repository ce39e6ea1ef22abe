//! # armlab-dynamixel
//!
//! Dynamixel servos on one bus, in both protocols at once: model data sheets
//! ([`ServoModel`]), Protocol 1.0 and 2.0 packets in both directions (checksum, CRC-16, byte
//! stuffing: [`packet`]), the streaming [`Decoder`] that finds packets in a noisy byte stream,
//! per-model control tables with their units ([`control_table`]), and the [`bus`] driver with
//! timeouts, retries, echo skipping and error counts over a [`bus::Transport`] (a serial port,
//! a pseudo-terminal, or an in-memory link for tests). Nothing here knows what a joint is, and
//! the crate pulls in no OpenCV, physics, linear algebra or UI.
//!
//! A mixed bus, an AX-12A (Protocol 1.0, ID 2) and an XL-320 (Protocol 2.0, ID 6) on the same
//! line, here with a stand-in servo thread on the far end of an in-memory link:
//!
//! ```
//! use armlab_dynamixel::bus::{Bus, BusConfig, Transport, memory_link};
//! use armlab_dynamixel::{Decoder, Instruction, InstructionPacket, Protocol, StatusPacket};
//! use std::time::{Duration, Instant};
//!
//! let (controller_end, mut servo_end) = memory_link(1_000_000, false);
//! // The far end: answers a Protocol 1.0 read of ID 2 and a Protocol 2.0 ping of ID 6.
//! let servos = std::thread::spawn(move || {
//!     let mut decoder = Decoder::new();
//!     let mut buf = [0u8; 64];
//!     for _ in 0..2 {
//!         let raw = loop {
//!             if let Some(Ok(raw)) = decoder.next_packet() {
//!                 break raw;
//!             }
//!             let deadline = Instant::now() + Duration::from_millis(100);
//!             let n = servo_end.read_some(&mut buf, deadline).unwrap();
//!             decoder.push(&buf[..n]);
//!         };
//!         let asked = InstructionPacket::from_raw(raw).unwrap();
//!         let params = match asked.instruction {
//!             // AX-12A present position (address 36): 512 ticks, the middle of its range.
//!             Instruction::Read { address: 36, len: 2 } => 512u16.to_le_bytes().to_vec(),
//!             // XL-320: model number 350, firmware 29.
//!             Instruction::Ping => vec![0x5E, 0x01, 29],
//!             other => panic!("unexpected {other:?}"),
//!         };
//!         let reply = StatusPacket { protocol: asked.protocol, id: asked.id, error: 0, params };
//!         servo_end.write_all(&reply.encode().unwrap()).unwrap();
//!     }
//! });
//!
//! let mut bus = Bus::new(controller_end, BusConfig::default());
//! let position = bus.read(Protocol::V1, 2, 36, 2).unwrap();
//! assert_eq!(u16::from_le_bytes([position.data[0], position.data[1]]), 512);
//! let gripper = bus.ping(Protocol::V2, 6).unwrap();
//! assert_eq!(gripper.model_number, 350);
//! servos.join().unwrap();
//!
//! // The same bytes the ROBOTIS manual shows for a Protocol 1.0 ping of ID 1:
//! let ping = InstructionPacket::new(Protocol::V1, 1, Instruction::Ping);
//! assert_eq!(ping.encode().unwrap(), [0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB]);
//! ```

pub mod bus;
pub mod checksum;
pub mod control_table;
pub mod decode;
pub mod model;
pub mod packet;

pub use decode::{DecodeError, Decoder, PacketError, RawPacket};
pub use model::{ModelSpec, Protocol, ServoModel};
pub use packet::{BROADCAST_ID, EncodeError, Instruction, InstructionPacket, StatusPacket};
