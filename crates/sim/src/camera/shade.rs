//! Light: a distant lamp with soft shadows from a shadow map (an orthographic view along the
//! light, filtered over a penumbra), ambient light, vignetting, exposure and sensor noise.

use super::raster::{Quad, Target};
use nalgebra::Vector3;

/// Shadow-map texel, mm.
const TEXEL_MM: f64 = 2.0;
/// Half extent of the shadowed area around the base, mm (covers the board and the arm).
const EXTENT_MM: f64 = 560.0;
/// Depth bias against self-shadowing, mm.
const BIAS_MM: f32 = 3.0;
/// Receivers are looked up this far out along their normal, mm (against shadow acne on
/// surfaces tilted to the map).
const NORMAL_OFFSET_MM: f64 = 2.5;

/// Shadow-map texels per side of a tile of [`ShadowMap`]'s per-tile maxima.
const TILE_TEXELS: usize = 8;

/// The filter's taps, in units of the softness radius.
const TAPS: [[f32; 2]; 9] = [
    [0.0, 0.0],
    [1.0, 0.0],
    [-1.0, 0.0],
    [0.0, 1.0],
    [0.0, -1.0],
    [0.7, 0.7],
    [-0.7, 0.7],
    [0.7, -0.7],
    [-0.7, -0.7],
];

/// The depth of the scene's occluders as seen from the lamp.
#[derive(Debug, Clone)]
pub struct ShadowMap {
    l: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    target: Target,
    softness_texels: f64,
    /// The taps' offsets, texels.
    tap_offsets: [[f32; 2]; 9],
    /// The smallest and largest tap offset, texels.
    tap_range: [f32; 2],
    /// Tiles per side of `tile_max`.
    tiles: usize,
    /// The largest key in each tile of `TILE_TEXELS` squared texels, row-major: a point
    /// above every occluder of the tiles its taps fall in is lit without reading them...
    tile_max: Vec<f32>,
    /// ...and one below every texel of them (all occluders) is in shadow.
    tile_min: Vec<f32>,
}

/// What [`ShadowMap::lit`] needs of a surface that does not change over it.
#[derive(Debug, Clone, Copy)]
pub struct Receiver {
    /// Where the lookup goes from the point: out along the normal, mm.
    offset: Vector3<f64>,
    /// Depth bias, mm.
    bias: f32,
}

impl ShadowMap {
    /// An empty map for a lamp in direction `light_dir` (towards the lamp).
    pub fn new(light_dir: Vector3<f64>, softness_mm: f64) -> Self {
        let l = light_dir.normalize();
        let e1 = l.cross(&Vector3::y()).normalize();
        let e2 = l.cross(&e1);
        let n = (2.0 * EXTENT_MM / TEXEL_MM) as usize;
        let softness_texels = softness_mm / TEXEL_MM;
        let r = softness_texels as f32;
        let tap_offsets = TAPS.map(|[a, b]| [a * r, b * r]);
        let [lo, hi] = tap_offsets
            .iter()
            .flatten()
            .fold([f32::INFINITY, f32::NEG_INFINITY], |[lo, hi], &o| {
                [lo.min(o), hi.max(o)]
            });
        // A softness that is not a number spans the whole map (never read past its edges).
        let tap_range = if lo <= hi {
            [lo, hi]
        } else {
            [f32::NEG_INFINITY, f32::INFINITY]
        };
        let tiles = n.div_ceil(TILE_TEXELS);
        ShadowMap {
            l,
            e1,
            e2,
            target: Target::new(n, n),
            softness_texels,
            tap_offsets,
            tap_range,
            tiles,
            tile_max: vec![f32::NEG_INFINITY; tiles * tiles],
            tile_min: vec![f32::INFINITY; tiles * tiles],
        }
    }

    /// Direction towards the lamp, unit.
    pub fn light(&self) -> Vector3<f64> {
        self.l
    }

    fn to_map(&self, p: &Vector3<f64>) -> [f32; 3] {
        [
            ((p.dot(&self.e1) + EXTENT_MM) / TEXEL_MM) as f32,
            ((p.dot(&self.e2) + EXTENT_MM) / TEXEL_MM) as f32,
            p.dot(&self.l) as f32,
        ]
    }

    /// Draws the occluders: every quad facing the lamp.
    pub fn draw(&mut self, quads: &[Quad]) {
        self.target.clear();
        for q in quads {
            if q.normal.dot(&self.l) <= 0.0 {
                continue;
            }
            let v = q.corners.map(|c| self.to_map(&c));
            self.target.fill_quad(v, 1);
        }
        let (n, tiles) = (self.target.width, self.tiles);
        self.tile_max.fill(f32::NEG_INFINITY);
        self.tile_min.fill(f32::INFINITY);
        for (y, row) in self.target.key.chunks_exact(n).enumerate() {
            let first = y / TILE_TEXELS * tiles;
            let maxima = self.tile_max[first..][..tiles].iter_mut();
            let minima = self.tile_min[first..][..tiles].iter_mut();
            for ((max, min), keys) in maxima.zip(minima).zip(row.chunks(TILE_TEXELS)) {
                for &k in keys {
                    *max = if k > *max { k } else { *max };
                    *min = if k < *min { k } else { *min };
                }
            }
        }
    }

    /// How much of the lamp a point on a surface with normal `n` sees, 0 (in shadow) to 1
    /// (lit), averaged over a small disc of the map so shadow edges are soft.
    pub fn lit(&self, p: &Vector3<f64>, n: &Vector3<f64>) -> f32 {
        self.lit_on(p, &self.receiver(n))
    }

    /// What [`Self::lit_on`] needs of a surface with normal `n` (worked out once a surface,
    /// not once a pixel).
    pub fn receiver(&self, n: &Vector3<f64>) -> Receiver {
        let r = self.softness_texels as f32;
        // Slope-scaled bias: a surface steep to the light changes its height along the light
        // fast across the filter's footprint, and must not shadow itself.
        let c = n.dot(&self.l).clamp(0.05, 1.0);
        let tan = ((1.0 - c * c).sqrt() / c).min(10.0) as f32;
        Receiver {
            offset: n * NORMAL_OFFSET_MM,
            bias: BIAS_MM + (1.0 + r) * TEXEL_MM as f32 * tan,
        }
    }

    /// [`Self::lit`] for a point `p` of the surface `rcv`.
    pub fn lit_on(&self, p: &Vector3<f64>, rcv: &Receiver) -> f32 {
        let [s, t, d] = self.to_map(&(p + rcv.offset));
        let top = d + rcv.bias;
        let n = self.target.width as isize;
        // Most points see no occluder near them: if the point is above the highest occluder
        // of every tile its taps can fall in (the casts below are monotonic, so the extreme
        // offsets give the extreme texels), every tap is lit.
        let [lo, hi] = self.tap_range;
        let texel = |c: f32, o: f32| ((c + o) as isize).clamp(0, n - 1) as usize / TILE_TEXELS;
        let (x0, x1, y0, y1) = (texel(s, lo), texel(s, hi), texel(t, lo), texel(t, hi));
        let (mut highest, mut lowest) = (f32::NEG_INFINITY, f32::INFINITY);
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                let tile = ty * self.tiles + tx;
                let (max, min) = (self.tile_max[tile], self.tile_min[tile]);
                highest = if max > highest { max } else { highest };
                lowest = if min < lowest { min } else { lowest };
            }
        }
        if highest <= top {
            return 1.0;
        }
        // Likewise in the middle of a shadow, if no tap can be off the map (lit there).
        let on_map = |c: f32| c + lo >= 0.0 && ((c + hi) as isize) < n;
        if lowest > top && on_map(s) && on_map(t) {
            return 0.0;
        }
        let mut lit = 0.0;
        for [a, b] in self.tap_offsets {
            let x = (s + a) as isize;
            let y = (t + b) as isize;
            if x < 0 || y < 0 || x >= n || y >= n {
                lit += 1.0;
                continue;
            }
            let occ = self.target.key[(y * n + x) as usize];
            if occ <= top {
                lit += 1.0;
            }
        }
        lit / TAPS.len() as f32
    }
}

/// `v.round().clamp(0.0, 255.0) as u8`, bit for bit, without the call to `roundf` that the
/// baseline x86-64 target makes for `round` (three a pixel add up).
pub fn round_to_u8(v: f32) -> u8 {
    if v.is_nan() || v < 0.5 {
        // Rounds to 0 or below (or is not a number): 0 either way.
        0
    } else if v >= 254.5 {
        255
    } else {
        let whole = v as u8;
        // Exact: v and its whole part are within a factor of two (or the part is 0).
        let fraction = v - f32::from(whole);
        whole + u8::from(fraction >= 0.5)
    }
}

/// A fast deterministic noise source (xorshift64*), one per frame.
#[derive(Debug, Clone)]
pub struct Noise {
    state: u64,
}

impl Noise {
    /// A source seeded from a frame's seed and number.
    pub fn new(seed: u64, frame: u64) -> Self {
        let mut state = seed ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
        if state == 0 {
            state = 1;
        }
        Noise { state }
    }

    fn next_u64(&mut self) -> u64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Roughly normal noise with unit standard deviation (a sum of four uniforms).
    pub fn gauss(&mut self) -> f32 {
        let x = self.next_u64();
        let sum: u32 = (0..4).map(|k| ((x >> (16 * k)) & 0xFFFF) as u32).sum();
        // Four uniforms on [0, 1) sum to mean 2 and variance 1/3.
        (sum as f32 / 65536.0 - 2.0) * 1.732_050_8
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::raster::box_quads;

    #[test]
    fn a_block_shades_the_board_beside_it_away_from_the_lamp() {
        let light = Vector3::new(0.3, -0.45, 1.0);
        let mut map = ShadowMap::new(light, 3.0);
        let mut quads = Vec::new();
        box_quads(
            &nalgebra::Isometry3::translation(100.0, 0.0, 19.0),
            &Vector3::new(19.0, 19.0, 19.0),
            1,
            &mut quads,
        );
        map.draw(&quads);
        let l = light.normalize();
        // Walk from the block's top centre away from the lamp down to the board.
        let behind = Vector3::new(100.0, 0.0, 19.0) - l * (19.0 / l.z) * 1.0;
        let up = Vector3::z();
        let shade = map.lit(&behind, &up);
        assert!(shade < 0.2, "in the shadow: {shade}");
        assert!(map.lit(&Vector3::new(100.0 + 60.0, -60.0, 0.0), &up) > 0.99);
        // Every point of the top face is lit (no shadow acne), corners included.
        for (x, y) in [(100.0, 0.0), (82.0, 18.0), (118.0, -18.0), (82.0, -18.0)] {
            let top = map.lit(&Vector3::new(x, y, 38.0), &up);
            assert!(top > 0.99, "the top is lit at ({x}, {y}): {top}");
        }
        // The side facing the lamp too.
        let side = map.lit(&Vector3::new(119.0, 0.0, 19.0), &Vector3::x());
        assert!(side > 0.99, "lamp-side face: {side}");
    }

    /// `lit` as it was before its shortcuts: every tap read.
    fn lit_tap_by_tap(map: &ShadowMap, p: &Vector3<f64>, n: &Vector3<f64>) -> f32 {
        let [s, t, d] = map.to_map(&(p + n * NORMAL_OFFSET_MM));
        let r = map.softness_texels as f32;
        let c = n.dot(&map.l).clamp(0.05, 1.0);
        let tan = ((1.0 - c * c).sqrt() / c).min(10.0) as f32;
        let bias = BIAS_MM + (1.0 + r) * TEXEL_MM as f32 * tan;
        let size = map.target.width as isize;
        let mut lit = 0.0;
        for [a, b] in TAPS {
            let (x, y) = ((s + a * r) as isize, (t + b * r) as isize);
            let off_map = x < 0 || y < 0 || x >= size || y >= size;
            if off_map || map.target.key[(y * size + x) as usize] <= d + bias {
                lit += 1.0;
            }
        }
        lit / TAPS.len() as f32
    }

    #[test]
    fn the_shortcuts_through_the_tiles_give_what_every_tap_gives() {
        let mut map = ShadowMap::new(Vector3::new(0.3, -0.45, 1.0), 3.0);
        let mut quads = Vec::new();
        for (x, y, z) in [(100.0, 0.0, 19.0), (-200.0, 150.0, 19.0), (0.0, 0.0, 150.0)] {
            let pose = nalgebra::Isometry3::translation(x, y, z);
            box_quads(&pose, &Vector3::new(19.0, 19.0, 19.0), 1, &mut quads);
        }
        map.draw(&quads);
        let normals = [
            Vector3::z(),
            Vector3::x(),
            -Vector3::y(),
            Vector3::new(0.6, 0.0, 0.8),
        ];
        let (mut lit, mut shadowed) = (0, 0);
        for i in -300..300 {
            for j in -300..300 {
                for (k, n) in normals.iter().enumerate() {
                    let p = Vector3::new(i as f64 * 2.03, j as f64 * 2.03, (k * 13) as f64);
                    let got = map.lit(&p, n);
                    assert_eq!(got, lit_tap_by_tap(&map, &p, n), "{p:?} {n:?}");
                    lit += usize::from(got == 1.0);
                    shadowed += usize::from(got == 0.0);
                }
            }
        }
        // Both shortcuts were taken, and not everywhere.
        assert!(lit > 100_000 && shadowed > 1000 && lit + shadowed < 4 * 600 * 600);
    }

    #[test]
    fn round_to_u8_is_round_clamp_and_cast() {
        let reference = |v: f32| v.round().clamp(0.0, 255.0) as u8;
        let check = |v: f32| assert_eq!(round_to_u8(v), reference(v), "{v:e}");
        for v in [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            f32::MIN_POSITIVE,
        ] {
            check(v);
        }
        // Every float in [-2, 258] would take too long; every one near a half is what matters,
        // with a regular sweep between.
        for k in -4..=516 {
            let half = k as f32 / 2.0;
            let mut v = half;
            let mut w = half;
            for _ in 0..64 {
                check(v);
                check(w);
                v = v.next_up();
                w = w.next_down();
            }
        }
        for i in 0..1_000_000 {
            check(-2.0 + i as f32 * 260.0e-6);
        }
    }

    #[test]
    fn noise_has_unit_spread_and_repeats_per_seed() {
        let mut n = Noise::new(7, 3);
        let v: Vec<f32> = (0..20000).map(|_| n.gauss()).collect();
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / v.len() as f32;
        assert!(
            mean.abs() < 0.03 && (var.sqrt() - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
        assert_eq!(Noise::new(7, 3).gauss(), v[0]);
        assert_ne!(Noise::new(7, 4).gauss(), v[0]);
    }
}
