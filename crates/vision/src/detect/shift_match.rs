//! How well a top face moved by a whole-pixel shift matches its colour: the number of
//! pixels, over a chosen part of the window (the face's outer half), where the moved face
//! and the colour disagree.
//!
//! Aligning a face tries every shift within the registration slack (up to 49 of them per
//! face), so the count is the detector's inner loop. Windows up to 128 pixels wide (every
//! single block, and rows of a few touching ones) hold each row as a 128-bit set: a shift is
//! a bit shift and a count a popcount. Wider windows (a long row of touching blocks on one
//! level) are counted pixel by pixel, with the same result.

/// The widest window counted on bit sets.
const MAX_BITS: usize = 128;

/// A face, its colour and the part of the window that counts, ready to score shifts.
pub(crate) enum ShiftMatch<'a> {
    /// Rows as bit sets (bit u: column u).
    Bits {
        /// The face's rows.
        face: Vec<u128>,
        /// The colour's rows.
        color: Vec<u128>,
        /// The counted columns of each row.
        counted: Vec<u128>,
        /// The window's columns.
        width_mask: u128,
    },
    /// Pixel by pixel, for windows wider than [`MAX_BITS`].
    Pixels {
        /// The face, one byte per pixel.
        face: &'a [u8],
        /// The colour, one byte per pixel.
        color: &'a [u8],
        /// The counted pixels' indices.
        counted: Vec<usize>,
        /// Window width, pixels.
        width: usize,
        /// Window height, pixels.
        height: usize,
    },
}

impl<'a> ShiftMatch<'a> {
    /// `face` and `color` are `width` x `height` masks (non-zero: set); `counts(u, v)` says
    /// whether pixel (u, v) is counted.
    pub(crate) fn new(
        face: &'a [u8],
        color: &'a [u8],
        width: usize,
        height: usize,
        counts: impl Fn(usize, usize) -> bool,
    ) -> Self {
        if width <= MAX_BITS {
            let counted = (0..height)
                .map(|v| {
                    (0..width)
                        .filter(|&u| counts(u, v))
                        .fold(0u128, |row, u| row | 1u128 << u)
                })
                .collect();
            ShiftMatch::Bits {
                face: face.chunks_exact(width).map(pack_row).collect(),
                color: color.chunks_exact(width).map(pack_row).collect(),
                counted,
                width_mask: ones(width),
            }
        } else {
            let counted = (0..width * height)
                .filter(|&i| counts(i % width, i / width))
                .collect();
            ShiftMatch::Pixels {
                face,
                color,
                counted,
                width,
                height,
            }
        }
    }

    /// The counted pixels where the face moved by (`dx`, `dy`) and the colour disagree. A
    /// pixel the move brings in from outside the window is not the face.
    pub(crate) fn misses(&self, dx: i32, dy: i32) -> usize {
        match self {
            ShiftMatch::Bits {
                face,
                color,
                counted,
                width_mask,
            } => {
                let eh = face.len() as i32;
                let mut misses = 0u32;
                for (v, (c, k)) in color.iter().zip(counted).enumerate() {
                    let src = v as i32 - dy;
                    let moved = if src < 0 || src >= eh || dx.unsigned_abs() as usize >= MAX_BITS {
                        0
                    } else {
                        let row = face[src as usize];
                        let shifted = if dx >= 0 {
                            row << dx as u32
                        } else {
                            row >> dx.unsigned_abs()
                        };
                        shifted & width_mask
                    };
                    misses += ((moved ^ c) & k).count_ones();
                }
                misses as usize
            }
            ShiftMatch::Pixels {
                face,
                color,
                counted,
                width,
                height,
            } => {
                let (w, h) = (*width as i32, *height as i32);
                counted
                    .iter()
                    .filter(|&&i| {
                        let (u, v) = ((i % *width) as i32 - dx, (i / *width) as i32 - dy);
                        let moved = u >= 0 && v >= 0 && u < w && v < h && {
                            face[v as usize * *width + u as usize] != 0
                        };
                        moved != (color[i] != 0)
                    })
                    .count()
            }
        }
    }
}

/// The lowest `n` bits set (n at most 128).
fn ones(n: usize) -> u128 {
    if n >= MAX_BITS {
        u128::MAX
    } else {
        (1u128 << n) - 1
    }
}

/// A mask row (at most 128 pixels) as a bit set, eight pixels at a time.
fn pack_row(row: &[u8]) -> u128 {
    let mut out = 0u128;
    for (k, chunk) in row.chunks(8).enumerate() {
        let mut b = [0u8; 8];
        for (d, s) in b.iter_mut().zip(chunk) {
            *d = u8::from(*s != 0);
        }
        // Each byte is 0 or 1: the multiply gathers the eight low bits into the top byte
        // (every partial product lands on its own bit, so nothing carries into it).
        let x = u64::from_le_bytes(b).wrapping_mul(0x0102_0408_1020_4080) >> 56;
        out |= u128::from(x as u8) << (8 * k);
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_mask(rng: &mut ChaCha8Rng, n: usize) -> Vec<u8> {
        (0..n)
            .map(|_| u8::from(rng.random_bool(0.4)) * 255)
            .collect()
    }

    #[test]
    fn packed_rows_hold_each_pixel_on_its_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for width in [1, 7, 8, 9, 63, 64, 65, 127, 128] {
            let row = random_mask(&mut rng, width);
            let packed = pack_row(&row);
            for (u, &p) in row.iter().enumerate() {
                assert_eq!(packed >> u & 1 == 1, p != 0, "width {width}, column {u}");
            }
            assert_eq!(packed & !ones(width), 0, "width {width}: bits past the row");
        }
    }

    #[test]
    fn bit_sets_and_pixels_count_the_same_misses() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (w, h) in [(20, 17), (64, 30), (127, 9), (128, 12)] {
            let face = random_mask(&mut rng, w * h);
            let color = random_mask(&mut rng, w * h);
            let counts = |u: usize, v: usize| 3 * u + 2 * v >= w;
            let bits = ShiftMatch::new(&face, &color, w, h, counts);
            assert!(matches!(bits, ShiftMatch::Bits { .. }));
            let counted = (0..w * h).filter(|&i| counts(i % w, i / w)).collect();
            let pixels = ShiftMatch::Pixels {
                face: &face,
                color: &color,
                counted,
                width: w,
                height: h,
            };
            for dy in -3..=3 {
                for dx in -3..=3 {
                    assert_eq!(
                        bits.misses(dx, dy),
                        pixels.misses(dx, dy),
                        "{w}x{h} window, shift ({dx}, {dy})"
                    );
                }
            }
        }
    }

    #[test]
    fn a_face_matches_its_colour_at_the_shift_that_moved_it() {
        // Wide windows take the pixel path; both paths find the move.
        for w in [40, 200] {
            let h = 30;
            let square = |x0: usize, y0: usize| -> Vec<u8> {
                (0..w * h)
                    .map(|i| {
                        u8::from(
                            (x0..x0 + 10).contains(&(i % w)) && (y0..y0 + 10).contains(&(i / w)),
                        )
                    })
                    .collect()
            };
            let face = square(10, 10);
            let color = square(12, 9);
            let m = ShiftMatch::new(&face, &color, w, h, |_, _| true);
            assert_eq!(m.misses(2, -1), 0, "width {w}");
            assert_eq!(m.misses(0, 0), 2 * (100 - 8 * 9), "width {w}");
        }
    }
}
