//! Eq. 4's raw depth of a distance by table: [`m_to_raw_depth`] takes an `atan` and a
//! `round`, and the simulated depth camera needs one a pixel. The table gives the very same
//! value: the distances where the raw value steps are found with `m_to_raw_depth` itself, and
//! a distance too near one of them to be sure of is left to it.

use armlab_vision::m_to_raw_depth;
use std::sync::OnceLock;

/// The table starts here (the Kinect reads nothing nearer), mm.
const FROM_MM: f64 = 500.0;
/// Bin width, mm: below the smallest step of the raw value there (0.75 mm at 500 mm), so
/// that a bin's first raw value is at most one off.
const BIN_MM: f64 = 0.5;
/// Bins: up to 8 m (the floor is under 2 m away); beyond, the exact function answers.
const BINS: usize = 15_000;
/// Largest raw value.
const RAW_MAX: u16 = 1023;
/// A distance within this fraction of a step is left to [`m_to_raw_depth`]: its `atan` is
/// off by an ulp or so, which moves a step by about 1e-15 of the distance, not 1e-9.
const NEAR_STEP: f64 = 1e-9;

/// Raw depth of distances in mm.
#[derive(Debug)]
pub struct RawDepthTable {
    /// `step_mm[k]`: the least distance that reads `k` or more, mm (k = 1..=1023; k = 0 is
    /// -inf and k = 1024 +inf, so a reading `r` is always between `step_mm[r]` and
    /// `step_mm[r + 1]`).
    step_mm: Vec<f64>,
    /// The reading at the start of each bin.
    bin_raw: Vec<u16>,
}

/// The reading the simulated Kinect gives at `z_mm`: eq. 4 of z in metres.
fn exact(z_mm: f64) -> u16 {
    m_to_raw_depth(z_mm / 1000.0)
}

impl RawDepthTable {
    /// The table (built on first use, about a millisecond).
    pub fn get() -> &'static RawDepthTable {
        static TABLE: OnceLock<RawDepthTable> = OnceLock::new();
        TABLE.get_or_init(RawDepthTable::build)
    }

    fn build() -> RawDepthTable {
        let mut step_mm = vec![f64::NEG_INFINITY; usize::from(RAW_MAX) + 2];
        step_mm[usize::from(RAW_MAX) + 1] = f64::INFINITY;
        for (k, step) in step_mm
            .iter_mut()
            .enumerate()
            .take(usize::from(RAW_MAX) + 1)
        {
            if k > 0 {
                *step = least_reading(k as u16);
            }
        }
        let bin_raw = (0..BINS)
            .map(|b| exact(FROM_MM + b as f64 * BIN_MM))
            .collect();
        RawDepthTable { step_mm, bin_raw }
    }

    /// `m_to_raw_depth(z_mm / 1000.0)`, bit for bit.
    pub fn of_mm(&self, z_mm: f64) -> u16 {
        let bin = (z_mm - FROM_MM) / BIN_MM;
        if bin.is_nan() || bin < 0.0 || bin >= BINS as f64 {
            return exact(z_mm);
        }
        let first = self.bin_raw[bin as usize];
        let raw = first + u16::from(z_mm >= self.step_mm[usize::from(first) + 1]);
        let (below, above) = (
            self.step_mm[usize::from(raw)],
            self.step_mm[usize::from(raw) + 1],
        );
        // Otherwise the guess is off (a bin's edge rounded, or past the last step) or the
        // distance too near a step to be sure of.
        if z_mm - below > below * NEAR_STEP && above - z_mm > above * NEAR_STEP {
            raw
        } else {
            exact(z_mm)
        }
    }
}

/// The least distance, mm, that reads `k` or more: bisection over the floats (positive ones
/// are ordered as their bits), with [`exact`] deciding.
fn least_reading(k: u16) -> f64 {
    // 0 mm reads 0; 1e7 mm reads RAW_MAX.
    let (mut below, mut at) = (0.0f64.to_bits(), 1e7f64.to_bits());
    while at - below > 1 {
        let mid = below + (at - below) / 2;
        if exact(f64::from_bits(mid)) >= k {
            at = mid;
        } else {
            below = mid;
        }
    }
    f64::from_bits(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_reads_what_eq_4_reads() {
        let t = RawDepthTable::get();
        let check = |z: f64| assert_eq!(t.of_mm(z), exact(z), "{z} mm");
        for z in [f64::NAN, f64::INFINITY, 499.999, 500.0, 7999.9, 8000.0, 1e9] {
            check(z);
        }
        // At and around every step, and on a fine sweep between.
        for &step in &t.step_mm[1..=usize::from(RAW_MAX)] {
            let (mut up, mut down) = (step, step);
            for _ in 0..200 {
                check(up);
                check(down);
                up = up.next_up();
                down = down.next_down();
            }
            for k in 1..20 {
                check(step * (1.0 + k as f64 * 1e-10));
                check(step * (1.0 - k as f64 * 1e-10));
            }
        }
        for i in 0..2_000_000 {
            check(500.0 + i as f64 * 0.003_7);
        }
    }
}
