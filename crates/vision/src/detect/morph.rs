//! Binary morphology and connected regions on small masks, in plain Rust: on the 30-60 pixel
//! windows around block faces a call into OpenCV costs more than the work itself.
//! Masks are row-major, 0 outside and non-zero inside; outside the image counts as outside.

/// Dilation by a (2r+1) square: a pixel is set when any pixel within `r` (Chebyshev) is.
pub(crate) fn dilate(src: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    separable(src, w, h, r, false)
}

/// Erosion by a (2r+1) square: a pixel stays set when every pixel within `r` is (pixels
/// outside the image count as unset, so regions touching the edge shrink there too).
pub(crate) fn erode(src: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    separable(src, w, h, r, true)
}

/// Closing (dilate, then erode): fills holes and gaps narrower than the square. Regions
/// should stay `r` pixels clear of the mask's edge, where the erosion eats in.
pub(crate) fn close(src: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    erode(&dilate(src, w, h, r), w, h, r)
}

/// Opening (erode, then dilate): removes specks and bridges narrower than the square.
pub(crate) fn open(src: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    dilate(&erode(src, w, h, r), w, h, r)
}

/// A square window as a row pass then a column pass, each combining shifted copies of whole
/// rows (which the compiler turns into wide vector operations): OR for dilation, AND for
/// erosion. Values are normalised to 0 and 1.
fn separable(src: &[u8], w: usize, h: usize, r: usize, and: bool) -> Vec<u8> {
    let norm: Vec<u8> = src.iter().map(|p| u8::from(*p != 0)).collect();
    let mut rows = norm.clone();
    for v in 0..h {
        let line = &norm[v * w..(v + 1) * w];
        let out = &mut rows[v * w..(v + 1) * w];
        for k in 1..=r.min(w) {
            let (left, right) = (&line[..w - k], &line[k..]);
            if and {
                out[..w - k]
                    .iter_mut()
                    .zip(right)
                    .for_each(|(o, p)| *o &= *p);
                out[k..].iter_mut().zip(left).for_each(|(o, p)| *o &= *p);
                // Outside the image counts as unset.
                out[w - k..].iter_mut().for_each(|o| *o = 0);
                out[..k].iter_mut().for_each(|o| *o = 0);
            } else {
                out[..w - k]
                    .iter_mut()
                    .zip(right)
                    .for_each(|(o, p)| *o |= *p);
                out[k..].iter_mut().zip(left).for_each(|(o, p)| *o |= *p);
            }
        }
    }
    let mut out = rows.clone();
    for v in 0..h {
        let dst = &mut out[v * w..(v + 1) * w];
        for k in 1..=r {
            for other in [v.checked_sub(k), (v + k < h).then_some(v + k)] {
                match other {
                    Some(o) => {
                        let line = &rows[o * w..(o + 1) * w];
                        if and {
                            dst.iter_mut().zip(line).for_each(|(d, p)| *d &= *p);
                        } else {
                            dst.iter_mut().zip(line).for_each(|(d, p)| *d |= *p);
                        }
                    }
                    None if and => dst.iter_mut().for_each(|d| *d = 0),
                    None => {}
                }
            }
        }
    }
    out
}

/// One 8-connected region of a mask.
#[derive(Debug, Clone)]
pub(crate) struct Region {
    /// Bounding box: x0, y0, x1, y1 (inclusive).
    pub bbox: [usize; 4],
    /// Its pixels as indices into the mask.
    pub pixels: Vec<usize>,
}

/// The 8-connected regions of a mask with at least `min_pixels` pixels.
pub(crate) fn regions(mask: &[u8], w: usize, h: usize, min_pixels: usize) -> Vec<Region> {
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..w * h {
        if mask[start] == 0 || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut pixels = Vec::new();
        let mut bbox = [usize::MAX, usize::MAX, 0, 0];
        while let Some(i) = stack.pop() {
            pixels.push(i);
            let (u, v) = (i % w, i / w);
            bbox = [
                bbox[0].min(u),
                bbox[1].min(v),
                bbox[2].max(u),
                bbox[3].max(v),
            ];
            for y in v.saturating_sub(1)..(v + 2).min(h) {
                for x in u.saturating_sub(1)..(u + 2).min(w) {
                    let j = y * w + x;
                    if mask[j] != 0 && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        if pixels.len() >= min_pixels {
            out.push(Region { bbox, pixels });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(w: usize, h: usize, x0: usize, y0: usize, s: usize) -> Vec<u8> {
        let mut m = vec![0u8; w * h];
        for v in y0..y0 + s {
            for u in x0..x0 + s {
                m[v * w + u] = 1;
            }
        }
        m
    }

    fn count(m: &[u8]) -> usize {
        m.iter().filter(|p| **p != 0).count()
    }

    #[test]
    fn morphology_on_a_square() {
        let m = square(20, 20, 5, 5, 6);
        assert_eq!(count(&dilate(&m, 20, 20, 1)), 64);
        assert_eq!(count(&erode(&m, 20, 20, 1)), 16);
        assert_eq!(count(&open(&m, 20, 20, 1)), 36);
        // A one-pixel hole is closed; a speck is opened away.
        let mut holed = m.clone();
        holed[7 * 20 + 7] = 0;
        assert_eq!(count(&close(&holed, 20, 20, 1)), 36);
        let mut speck = m;
        speck[15 * 20 + 15] = 1;
        assert_eq!(count(&open(&speck, 20, 20, 1)), 36);
    }

    #[test]
    fn closing_does_not_grow_a_rotated_square() {
        let (w, h) = (40usize, 40usize);
        let mut m = vec![0u8; w * h];
        for v in 0..h {
            for u in 0..w {
                let (x, y) = (u as f64 - 20.0, v as f64 - 20.0);
                let (a, b) = (x * 0.93 + y * 0.367, -x * 0.367 + y * 0.93);
                if a.abs() <= 11.0 && b.abs() <= 11.0 {
                    m[v * w + u] = 1;
                }
            }
        }
        let c = close(&m, w, h, 2);
        assert!((0..w * h).all(|i| (c[i] != 0) == (m[i] != 0)));
    }

    #[test]
    fn regions_are_eight_connected() {
        let mut m = square(30, 30, 2, 2, 5);
        m[7 * 30 + 7] = 1; // touches the square diagonally
        let b = square(30, 30, 20, 20, 4);
        for (i, p) in b.iter().enumerate() {
            if *p != 0 {
                m[i] = 1;
            }
        }
        let r = regions(&m, 30, 30, 1);
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].pixels.len(), 26);
        assert_eq!(r[0].bbox, [2, 2, 7, 7]);
        assert_eq!(regions(&m, 30, 30, 20).len(), 1);
    }
}
