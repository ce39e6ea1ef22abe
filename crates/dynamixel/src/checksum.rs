//! Integrity checks of both protocols: Protocol 1.0's one-byte checksum and Protocol 2.0's
//! CRC-16 (polynomial 0x8005, initial value 0, not reflected, no final xor).

/// Protocol 1.0 checksum: the inverted low byte of the sum of ID, LEN, INST/ERR and the
/// parameters (everything after the two header bytes, before the checksum).
pub fn checksum_v1(bytes_after_header: &[u8]) -> u8 {
    !bytes_after_header
        .iter()
        .fold(0u8, |acc, &b| acc.wrapping_add(b))
}

const fn crc_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = (i as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

static CRC_TABLE: [u16; 256] = crc_table();

/// Protocol 2.0 CRC-16 over `bytes` (header to last parameter, as sent, i.e. stuffed).
pub fn crc16(bytes: &[u8]) -> u16 {
    bytes.iter().fold(0u16, |crc, &b| {
        let i = ((crc >> 8) ^ u16::from(b)) & 0xFF;
        (crc << 8) ^ CRC_TABLE[i as usize]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ping_of_id_1_has_the_manuals_crc() {
        assert_eq!(
            crc16(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01]),
            0x4E19
        );
    }

    #[test]
    fn table_matches_the_bitwise_definition() {
        fn bitwise(bytes: &[u8]) -> u16 {
            let mut crc = 0u16;
            for &b in bytes {
                crc ^= u16::from(b) << 8;
                for _ in 0..8 {
                    crc = if crc & 0x8000 != 0 {
                        (crc << 1) ^ 0x8005
                    } else {
                        crc << 1
                    };
                }
            }
            crc
        }
        let data: Vec<u8> = (0..=255u8).chain([0xFF, 0xFD, 0x00]).collect();
        assert_eq!(crc16(&data), bitwise(&data));
    }

    #[test]
    fn v1_checksum_of_the_manuals_ping() {
        assert_eq!(checksum_v1(&[0x01, 0x02, 0x01]), 0xFB);
    }
}
