//! The simulated Kinect: an RGB camera about 0.95 m above the board looking down, and a depth
//! camera offset beside it with its own intrinsics, so RGB-depth registration is needed just
//! as on the real sensor. Both render the same scene (board with its holes, the table
//! around it, the blocks and the arm) with a small software rasterizer ([`raster`]); colour
//! gets a lamp with soft shadows, ambient light, vignetting, exposure and sensor noise
//! ([`shade`]); depth is eq. 4's raw 10-bit value with noise. Frames are plain
//! [`armlab_vision::Frame`]s; [`armlab_vision::png`] writes them in the format of the real files.

pub mod calibration;
pub mod pinhole;
pub mod raster;
pub mod raw_depth;
pub mod shade;

use super::block::BlockState;
use super::body::{ArmPart, PartKind};
use super::config::SimConfig;
use super::holes::Hole;
use super::physics::TABLE_BELOW_MM;
use super::world::SimWorld;
use armlab_vision::Frame;
use nalgebra::{Isometry3, Vector3};
use pinhole::{HEIGHT, Pinhole, WIDTH};
use raster::{Quad, Target, box_quads};
use raw_depth::RawDepthTable;
use shade::{Noise, Receiver, ShadowMap, round_to_u8};

/// What a surface is, for the shading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Surface {
    /// The white board: holes are cut into it.
    Board,
    /// Everything else.
    Solid,
}

#[derive(Debug, Clone, Copy)]
struct FaceInfo {
    albedo: [f32; 3],
    normal: Vector3<f32>,
    surface: Surface,
    /// Casts shadows.
    occluder: bool,
}

/// The things the camera sees, from the world's ground truth.
#[derive(Debug, Clone, Copy)]
pub struct SceneView<'a> {
    /// The blocks.
    pub blocks: &'a [BlockState],
    /// The arm's boxes.
    pub arm: &'a [ArmPart],
    /// Holes in the board.
    pub holes: &'a [Hole],
}

/// The floor around the table, below the board, mm.
const FLOOR_BELOW_MM: f64 = 750.0;
/// The Kinect reads nothing nearer than this, mm.
const MIN_RANGE_MM: f64 = 500.0;
/// Inside of a hole (dark), sRGB.
const HOLE_ALBEDO: [f32; 3] = [0.05, 0.045, 0.05];

/// The simulated Kinect.
#[derive(Debug, Clone)]
pub struct SimKinect {
    cfg: SimConfig,
    rgb: Pinhole,
    depth: Pinhole,
    exposure: f64,
    seed: u64,
    frame_no: u64,
    faces: Vec<FaceInfo>,
    quads: Vec<Quad>,
    colour_target: Target,
    depth_target: Target,
    shadow: ShadowMap,
}

impl SimKinect {
    /// A camera with the poses, intrinsics and lighting of `cfg`; `seed` seeds its noise.
    pub fn new(cfg: &SimConfig, seed: u64) -> Self {
        let l = cfg.render.light_dir;
        SimKinect {
            cfg: cfg.clone(),
            rgb: Pinhole::rgb(cfg),
            depth: Pinhole::depth(cfg),
            exposure: cfg.render.exposure,
            seed,
            frame_no: 0,
            faces: Vec::new(),
            quads: Vec::new(),
            colour_target: Target::new(WIDTH as usize, HEIGHT as usize),
            depth_target: Target::new(WIDTH as usize, HEIGHT as usize),
            shadow: ShadowMap::new(
                Vector3::new(l[0], l[1], l[2]),
                cfg.render.shadow_softness_mm,
            ),
        }
    }

    /// The RGB camera.
    pub fn rgb_camera(&self) -> &Pinhole {
        &self.rgb
    }

    /// The depth camera.
    pub fn depth_camera(&self) -> &Pinhole {
        &self.depth
    }

    /// Light scale (1 nominal).
    pub fn exposure(&self) -> f64 {
        self.exposure
    }

    /// Sets the light scale (clamped to 0.05-5).
    pub fn set_exposure(&mut self, exposure: f64) {
        self.exposure = exposure.clamp(0.05, 5.0);
    }

    /// A frame of the world as it is now.
    pub fn capture(&mut self, world: &SimWorld) -> Frame {
        let blocks = world.blocks();
        let scene = SceneView {
            blocks: &blocks,
            arm: world.arm_parts(),
            holes: world.holes(),
        };
        self.render(&scene, world.time_s())
    }

    /// A frame of `scene`, stamped `time_s`.
    pub fn render(&mut self, scene: &SceneView<'_>, time_s: f64) -> Frame {
        self.build(scene);
        self.shadow.draw(
            &self
                .quads
                .iter()
                .filter(|q| self.faces[q.face as usize].occluder)
                .copied()
                .collect::<Vec<_>>(),
        );
        rasterize(&self.quads, &self.rgb, &mut self.colour_target);
        rasterize(&self.quads, &self.depth, &mut self.depth_target);
        let mut frame = Frame::blank(WIDTH, HEIGHT);
        frame.time_s = time_s;
        let mut noise = Noise::new(self.seed, self.frame_no);
        self.frame_no += 1;
        self.shade_colour(scene.holes, &mut frame.rgb, &mut noise);
        self.shade_depth(scene.holes, &mut frame.depth_raw, &mut noise);
        frame
    }

    fn face(&mut self, albedo: [f32; 3], surface: Surface, occluder: bool) -> u16 {
        self.faces.push(FaceInfo {
            albedo,
            normal: Vector3::zeros(),
            surface,
            occluder,
        });
        (self.faces.len() - 1) as u16
    }

    /// The scene as quads, and one face-table entry per quad (its normal and colour).
    fn build(&mut self, scene: &SceneView<'_>) {
        self.faces.clear();
        self.quads.clear();
        // Entry 0 is "nothing".
        self.face([0.0; 3], Surface::Solid, false);
        let add_box =
            |k: &mut SimKinect, pose: &Isometry3<f64>, half: Vector3<f64>, albedo, surface, occ| {
                let start = k.quads.len();
                box_quads(pose, &half, 0, &mut k.quads);
                for i in start..k.quads.len() {
                    let id = k.face(albedo, surface, occ);
                    k.faces[id as usize].normal = k.quads[i].normal.cast::<f32>();
                    k.quads[i].face = id;
                }
            };
        let b = &self.cfg.board;
        let (bw, bd) = (b.width_mm / 2.0, b.depth_mm / 2.0);
        add_box(
            self,
            &Isometry3::translation(0.0, 0.0, -FLOOR_BELOW_MM - 5.0),
            Vector3::new(2500.0, 2500.0, 5.0),
            [0.97, 0.96, 0.95],
            Surface::Solid,
            false,
        );
        add_box(
            self,
            &Isometry3::translation(0.0, 40.0, -TABLE_BELOW_MM - 10.0),
            Vector3::new(1200.0, 370.0, 10.0),
            [0.075, 0.07, 0.075],
            Surface::Solid,
            false,
        );
        add_box(
            self,
            &Isometry3::translation(0.0, 0.0, -TABLE_BELOW_MM / 2.0),
            Vector3::new(bw, bd, TABLE_BELOW_MM / 2.0),
            [0.86, 0.83, 0.84],
            Surface::Board,
            false,
        );
        let h = self.cfg.block.size_mm / 2.0;
        for blk in scene.blocks {
            add_box(
                self,
                &blk.pose,
                Vector3::new(h, h, h),
                blk.colour.albedo(),
                Surface::Solid,
                true,
            );
        }
        for part in scene.arm {
            let albedo = match part.kind {
                PartKind::Palm | PartKind::FingerA | PartKind::FingerB => [0.55, 0.56, 0.58],
                PartKind::Base => [0.16, 0.16, 0.17],
                _ => [0.11, 0.11, 0.12],
            };
            add_box(self, &part.pose, part.half_mm, albedo, Surface::Solid, true);
        }
    }

    fn shade_colour(&self, holes: &[Hole], rgb: &mut [u8], noise: &mut Noise) {
        let r = &self.cfg.render;
        let light = self.shadow.light();
        let l32 = light.cast::<f32>();
        let ambient = r.ambient as f32;
        let exposure = self.exposure as f32;
        let sigma = r.noise as f32;
        let vignette = r.vignette as f32;
        let (w, h) = (WIDTH as usize, HEIGHT as usize);
        let r_max2 = ((w * w + h * h) / 4) as f32;
        let lamp = light * r.lamp_distance_mm;
        let d0_2 = lamp.norm_squared();
        let t = &self.colour_target;
        let shading: Vec<FaceShading> = self
            .faces
            .iter()
            .map(|f| FaceShading {
                receiver: self.shadow.receiver(&f.normal.cast::<f64>()),
                direct: (1.0 - ambient) * f.normal.dot(&l32).max(0.0),
                may_have_holes: f.surface == Surface::Board && f.normal.z > 0.5,
            })
            .collect();
        // What depends on the column alone, computed as it would be per pixel.
        let ray_x: Vec<f64> = (0..w).map(|x| self.rgb.ray_x(x as f64)).collect();
        let dx2: Vec<f32> = (0..w)
            .map(|x| {
                let dx = x as f32 - w as f32 / 2.0;
                dx * dx
            })
            .collect();
        let rows = rgb
            .chunks_exact_mut(3 * w)
            .zip(t.id.chunks_exact(w).zip(t.key.chunks_exact(w)));
        for (y, (out, (ids, keys))) in rows.enumerate() {
            let ray_y = self.rgb.ray_y(y as f64);
            let dy = y as f32 - h as f32 / 2.0;
            let dy2 = dy * dy;
            for (x, pixel) in out.chunks_exact_mut(3).enumerate() {
                let id = ids[x] as usize;
                let mut colour = [0.0f32; 3];
                if id != 0 {
                    let (f, fs) = (&self.faces[id], &shading[id]);
                    let z = f64::from(1.0 / keys[x]);
                    let p = self.rgb.unproject_ray(ray_x[x], ray_y, z);
                    let (albedo, lit) =
                        if fs.may_have_holes && holes.iter().any(|hl| hl.contains(p.x, p.y)) {
                            (HOLE_ALBEDO, 0.0)
                        } else {
                            (f.albedo, self.shadow.lit_on(&p, &fs.receiver))
                        };
                    let light = ambient + fs.direct * lit;
                    let vig = 1.0 - vignette * (dx2[x] + dy2) / r_max2;
                    // The lamp lights the room unevenly; measured on the board's plane so that
                    // the arm's top, nearer the lamp, is not blown out.
                    let on_plane = Vector3::new(p.x, p.y, 0.0);
                    let falloff = (d0_2 / (lamp - on_plane).norm_squared()) as f32;
                    let k = light * falloff * exposure * vig * 255.0;
                    colour = albedo.map(|a| a * k);
                }
                for (out, v) in pixel.iter_mut().zip(colour) {
                    *out = round_to_u8(v + sigma * noise.gauss());
                }
            }
        }
    }

    fn shade_depth(&self, holes: &[Hole], depth: &mut [u16], noise: &mut Noise) {
        let sigma = self.cfg.depth_camera.noise_mm;
        let t = &self.depth_target;
        let w = WIDTH as usize;
        let raw = RawDepthTable::get();
        let rows = depth
            .chunks_exact_mut(w)
            .zip(t.id.chunks_exact(w).zip(t.key.chunks_exact(w)));
        for (y, (out, (ids, keys))) in rows.enumerate() {
            for (x, d) in out.iter_mut().enumerate() {
                let id = ids[x] as usize;
                if id == 0 {
                    *d = 0;
                    continue;
                }
                let mut z = f64::from(1.0 / keys[x]);
                let f = &self.faces[id];
                if f.surface == Surface::Board && f.normal.z > 0.5 && !holes.is_empty() {
                    let p = self.depth.unproject(x as f64, y as f64, z);
                    if let Some(hl) = holes.iter().find(|hl| hl.contains(p.x, p.y)) {
                        z += hl.depth_mm;
                    }
                }
                z += sigma * f64::from(noise.gauss());
                *d = if z < MIN_RANGE_MM { 0 } else { raw.of_mm(z) };
            }
        }
    }
}

/// A face's shading terms that are the same at all its pixels.
struct FaceShading {
    receiver: Receiver,
    /// The lamp's share of the light where the face is fully lit: (1 - ambient) n.l.
    direct: f32,
    /// The board's top, where the holes are.
    may_have_holes: bool,
}

/// Draws every quad facing `cam` into `target`, keyed by 1/z.
fn rasterize(quads: &[Quad], cam: &Pinhole, target: &mut Target) {
    target.clear();
    let eye = cam.pose.translation.vector;
    for q in quads {
        if q.normal.dot(&(q.corners[0] - eye)) >= 0.0 {
            continue;
        }
        let mut v = [[0.0f32; 3]; 4];
        let mut ok = true;
        for (k, c) in q.corners.iter().enumerate() {
            let (u, vv, z) = cam.project(c);
            if z < 1.0 {
                ok = false;
                break;
            }
            // Pixel centres sit at whole (u, v); the rasterizer samples at half-integers.
            v[k] = [(u + 0.5) as f32, (vv + 0.5) as f32, (1.0 / z) as f32];
        }
        if ok {
            target.fill_quad(v, q.face);
        }
    }
}
