//! One RGB-D frame as plain data, so producers (the simulated Kinect, files, live cameras)
//! need not depend on OpenCV and consumers convert once at the edge.

/// A registered-or-not pair of colour and depth images from one camera instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels of both images.
    pub width: u32,
    /// Height in pixels of both images.
    pub height: u32,
    /// Colour, 8-bit RGB, row-major, `width * height * 3` bytes.
    pub rgb: Vec<u8>,
    /// Raw 10-bit Kinect depth per pixel (paper eq. 4), row-major, `width * height` values;
    /// 0 means no reading. (Files store it shifted left by 6 bits in a 16-bit PNG.)
    pub depth_raw: Vec<u16>,
    /// Clock time the frame was taken, seconds.
    pub time_s: f64,
}

impl Frame {
    /// An all-black frame with no depth readings.
    pub fn blank(width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Frame {
            width,
            height,
            rgb: vec![0; n * 3],
            depth_raw: vec![0; n],
            time_s: 0.0,
        }
    }

    /// The RGB of pixel (u, v).
    pub fn rgb_at(&self, u: u32, v: u32) -> [u8; 3] {
        let i = ((v * self.width + u) * 3) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The raw depth of pixel (u, v).
    pub fn depth_at(&self, u: u32, v: u32) -> u16 {
        self.depth_raw[(v * self.width + u) as usize]
    }
}

/// Raw 10-bit Kinect depth to metres (paper eq. 4: z = 0.1236 tan(d / 2842.5 + 1.1863)).
pub fn raw_depth_to_m(raw: u16) -> f64 {
    0.1236 * (f64::from(raw) / 2842.5 + 1.1863).tan()
}

/// Metres to the raw 10-bit value eq. 4 maps nearest to it (inverse of [`raw_depth_to_m`]),
/// saturated to 0..=1023.
pub fn m_to_raw_depth(z_m: f64) -> u16 {
    let d = ((z_m / 0.1236).atan() - 1.1863) * 2842.5;
    d.round().clamp(0.0, 1023.0) as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn board_depth_matches_arm_md() {
        // ARM.md: the board at about 0.95 m reads about 724 raw (0.947 m).
        assert!((raw_depth_to_m(724) - 0.947).abs() < 0.002);
        assert_eq!(m_to_raw_depth(raw_depth_to_m(724)), 724);
        for raw in [300u16, 600, 800, 1000] {
            assert_eq!(m_to_raw_depth(raw_depth_to_m(raw)), raw);
        }
    }
}
