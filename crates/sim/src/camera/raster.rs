//! A small software rasterizer: convex quads split into triangles, filled with a "keep the
//! largest key" test. The key is interpolated linearly in screen space, so for a perspective
//! camera it is 1/z (nearest wins, perspective-correct depth) and for the light's orthographic
//! shadow map it is the height along the light (highest wins).

use nalgebra::Vector3;

/// A quad in the world (corners in order around it) with its outward normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quad {
    /// Corners, mm.
    pub corners: [Vector3<f64>; 4],
    /// Outward unit normal.
    pub normal: Vector3<f64>,
    /// Index into the face table (the G-buffer's id; 0 means nothing).
    pub face: u16,
}

/// The six faces of a box with centre pose `pose` and half extents `half`, outward normals.
pub fn box_quads(
    pose: &nalgebra::Isometry3<f64>,
    half: &Vector3<f64>,
    face: u16,
    out: &mut Vec<Quad>,
) {
    let r = pose.rotation.to_rotation_matrix();
    let c = pose.translation.vector;
    let ax = [
        r.matrix().column(0).into_owned(),
        r.matrix().column(1).into_owned(),
        r.matrix().column(2).into_owned(),
    ];
    for k in 0..3 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        for sign in [1.0, -1.0] {
            let n = ax[k] * sign;
            let centre = c + n * half[k];
            let ea = ax[a] * half[a];
            let eb = ax[b] * half[b] * sign;
            out.push(Quad {
                corners: [
                    centre + ea + eb,
                    centre - ea + eb,
                    centre - ea - eb,
                    centre + ea - eb,
                ],
                normal: n,
                face,
            });
        }
    }
}

/// A render target: keys and ids, row-major.
#[derive(Debug, Clone)]
pub struct Target {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Largest key drawn at each pixel.
    pub key: Vec<f32>,
    /// Face id drawn at each pixel (0: nothing).
    pub id: Vec<u16>,
}

impl Target {
    /// An empty target.
    pub fn new(width: usize, height: usize) -> Self {
        Target {
            width,
            height,
            key: vec![f32::NEG_INFINITY; width * height],
            id: vec![0; width * height],
        }
    }

    /// Empties the target for the next frame.
    pub fn clear(&mut self) {
        self.key.fill(f32::NEG_INFINITY);
        self.id.fill(0);
    }

    /// Fills a quad given in screen space as (x, y, key) per corner.
    pub fn fill_quad(&mut self, v: [[f32; 3]; 4], id: u16) {
        self.fill_triangle([v[0], v[1], v[2]], id);
        self.fill_triangle([v[0], v[2], v[3]], id);
    }

    /// Fills a triangle given in screen space as (x, y, key) per vertex; pixel centres are
    /// at half-integer coordinates.
    pub fn fill_triangle(&mut self, v: [[f32; 3]; 3], id: u16) {
        let [a, b, c] = v;
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-6 {
            return;
        }
        let (w, h) = (self.width as f32, self.height as f32);
        let min_x = a[0].min(b[0]).min(c[0]).floor().max(0.0);
        let max_x = a[0].max(b[0]).max(c[0]).ceil().min(w);
        let min_y = a[1].min(b[1]).min(c[1]).floor().max(0.0);
        let max_y = a[1].max(b[1]).max(c[1]).ceil().min(h);
        if min_x >= max_x || min_y >= max_y {
            return;
        }
        let inv = 1.0 / area;
        // Edge functions, stepped incrementally along x.
        let edge = |p: [f32; 3], q: [f32; 3], x: f32, y: f32| {
            (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
        };
        let (x0, x1) = (min_x as usize, max_x as usize);
        let d0 = -(c[1] - b[1]) * inv;
        let d1 = -(a[1] - c[1]) * inv;
        let d2 = -(b[1] - a[1]) * inv;
        for y in (min_y as usize)..(max_y as usize) {
            let py = y as f32 + 0.5;
            let px = x0 as f32 + 0.5;
            let mut w0 = edge(b, c, px, py) * inv;
            let mut w1 = edge(c, a, px, py) * inv;
            let mut w2 = edge(a, b, px, py) * inv;
            let row = y * self.width;
            let keys = &mut self.key[row + x0..row + x1];
            let ids = &mut self.id[row + x0..row + x1];
            let mut entered = false;
            for (key, pixel_id) in keys.iter_mut().zip(ids.iter_mut()) {
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    entered = true;
                    let k = w0 * a[2] + w1 * b[2] + w2 * c[2];
                    if k > *key {
                        *key = k;
                        *pixel_id = id;
                    }
                } else if entered {
                    // Adding a fixed step to a float never turns back (rounding is
                    // monotonic), so each weight is >= 0 on one run of the row: so are all
                    // three, and the triangle has no pixels left in the row.
                    break;
                }
                w0 += d0;
                w1 += d1;
                w2 += d2;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_covers_its_pixels_and_the_nearer_one_wins() {
        let mut t = Target::new(20, 10);
        t.fill_quad(
            [
                [2.0, 2.0, 1.0],
                [12.0, 2.0, 1.0],
                [12.0, 8.0, 1.0],
                [2.0, 8.0, 1.0],
            ],
            1,
        );
        assert_eq!(t.id.iter().filter(|&&i| i == 1).count(), 10 * 6);
        // A triangle with a larger key on top, wound the other way, overwrites.
        t.fill_triangle([[0.0, 0.0, 2.0], [0.0, 10.0, 2.0], [20.0, 0.0, 2.0]], 2);
        assert_eq!(t.id[3 * 20 + 3], 2);
        assert_eq!(t.id[7 * 20 + 11], 1);
        assert_eq!(t.id[9 * 20 + 19], 0);
    }

    #[test]
    fn a_box_has_six_outward_faces() {
        let mut q = Vec::new();
        let pose = nalgebra::Isometry3::translation(1.0, 2.0, 3.0);
        box_quads(&pose, &Vector3::new(1.0, 2.0, 3.0), 5, &mut q);
        assert_eq!(q.len(), 6);
        for f in &q {
            let centre = f.corners.iter().sum::<Vector3<f64>>() / 4.0;
            assert!((centre - pose.translation.vector).dot(&f.normal) > 0.0);
            // Corners wind counter-clockwise seen from outside.
            let n = (f.corners[1] - f.corners[0]).cross(&(f.corners[2] - f.corners[0]));
            assert!(n.dot(&f.normal) > 0.0);
        }
    }
}
