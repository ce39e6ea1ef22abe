//! Frames from files: an RGB PNG with a 16-bit depth PNG (the raw 10-bit Kinect value
//! shifted left by 6 bits, as the ROB 550 recordings and the simulator store it), a
//! directory of such pairs played in a loop, and recording pairs.

use super::{CamContext, CameraError, FrameSource};
use crate::frame::Frame;
use armlab_core::config::atomic_write;
use opencv::core::{Mat, Vec3b, Vector};
use opencv::imgcodecs;
use opencv::imgproc;
use opencv::prelude::*;
use std::path::{Path, PathBuf};

/// Bits the raw depth is shifted by in a 16-bit PNG.
const DEPTH_SHIFT: u32 = 6;

/// Keeps OpenCV from printing warnings about unreadable files or absent devices over the
/// console: every failure comes back as an error instead.
pub(crate) fn quiet_opencv() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = opencv::core::set_log_level(opencv::core::LogLevel::LOG_LEVEL_SILENT);
    });
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, CameraError> {
    std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => CameraError::FileMissing {
            path: path.to_path_buf(),
        },
        _ => CameraError::Unreadable {
            path: path.to_path_buf(),
            reason: e.to_string(),
        },
    })
}

/// Walks a PNG's chunks and checks their CRCs, so a damaged file is refused here with a
/// clear error instead of inside libpng (which prints its complaint over the console).
fn check_png(path: &Path, bytes: &[u8]) -> Result<(), CameraError> {
    let bad = |reason: String| CameraError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    if !bytes.starts_with(SIGNATURE) {
        return Err(bad("it does not start with the PNG signature".into()));
    }
    let mut at = SIGNATURE.len();
    loop {
        let Some(head) = bytes.get(at..at + 8) else {
            return Err(bad(format!("it ends inside a chunk header at byte {at}")));
        };
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        let kind = &head[4..8];
        let Some(body) = bytes.get(at + 4..at + 8 + len) else {
            return Err(bad(format!(
                "chunk \"{}\" at byte {at} runs past the end of the file",
                String::from_utf8_lossy(kind)
            )));
        };
        let Some(crc) = bytes.get(at + 8 + len..at + 12 + len) else {
            return Err(bad("the last chunk has no checksum".into()));
        };
        if crc32(body) != u32::from_be_bytes([crc[0], crc[1], crc[2], crc[3]]) {
            return Err(bad(format!(
                "chunk \"{}\" at byte {at} has a bad checksum",
                String::from_utf8_lossy(kind)
            )));
        }
        if kind == b"IEND" {
            return Ok(());
        }
        at += 12 + len;
    }
}

/// CRC-32 (ISO 3309, as PNG uses it), a byte at a time through a table.
fn crc32(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut n = 0;
        while n < 256 {
            let mut c = n as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[n] = c;
            n += 1;
        }
        t
    };
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

fn decode(path: &Path, flags: i32) -> Result<Mat, CameraError> {
    quiet_opencv();
    let bytes = read_bytes(path)?;
    check_png(path, &bytes)?;
    let buf = Vector::<u8>::from_slice(&bytes);
    let img = imgcodecs::imdecode(&buf, flags).cam("decoding a PNG")?;
    if img.empty() {
        return Err(CameraError::Unreadable {
            path: path.to_path_buf(),
            reason: "OpenCV cannot decode it".into(),
        });
    }
    Ok(img)
}

/// Reads an 8-bit colour PNG as RGB bytes: (width, height, rgb).
pub fn read_rgb_png(path: &Path) -> Result<(u32, u32, Vec<u8>), CameraError> {
    let bgr = decode(path, imgcodecs::IMREAD_COLOR)?;
    let mut rgb = Mat::default();
    imgproc::cvt_color_def(&bgr, &mut rgb, imgproc::COLOR_BGR2RGB).cam("converting BGR to RGB")?;
    let bytes = rgb.data_bytes().cam("reading RGB pixels")?.to_vec();
    Ok((rgb.cols() as u32, rgb.rows() as u32, bytes))
}

/// Reads a 16-bit depth PNG into raw 10-bit values: (width, height, raw).
pub fn read_depth_png(path: &Path) -> Result<(u32, u32, Vec<u16>), CameraError> {
    let img = decode(
        path,
        imgcodecs::IMREAD_UNCHANGED | imgcodecs::IMREAD_ANYDEPTH,
    )?;
    if img.typ() != opencv::core::CV_16UC1 {
        return Err(CameraError::WrongFormat {
            path: path.to_path_buf(),
            expected: "a 16-bit single-channel PNG",
            got: format!(
                "{} channel(s) of depth code {}",
                img.channels(),
                img.depth()
            ),
        });
    }
    let data = img.data_typed::<u16>().cam("reading depth pixels")?;
    let low = (1u16 << DEPTH_SHIFT) - 1;
    if let Some(v) = data.iter().find(|v| **v & low != 0) {
        return Err(CameraError::WrongFormat {
            path: path.to_path_buf(),
            expected: "raw 10-bit depth shifted left by 6 bits (low 6 bits zero)",
            got: format!("a value \"{v}\" with low bits set"),
        });
    }
    let raw = data.iter().map(|v| v >> DEPTH_SHIFT).collect();
    Ok((img.cols() as u32, img.rows() as u32, raw))
}

/// Reads one RGB + depth pair into a frame taken at `time_s`.
pub fn read_pair(rgb_path: &Path, depth_path: &Path, time_s: f64) -> Result<Frame, CameraError> {
    let (w, h, rgb) = read_rgb_png(rgb_path)?;
    let (dw, dh, depth_raw) = read_depth_png(depth_path)?;
    if (dw, dh) != (w, h) {
        return Err(CameraError::WrongSize {
            path: depth_path.to_path_buf(),
            expected_w: w,
            expected_h: h,
            got_w: dw,
            got_h: dh,
        });
    }
    Ok(Frame {
        width: w,
        height: h,
        rgb,
        depth_raw,
        time_s,
    })
}

fn encode_png(img: &impl opencv::core::ToInputArray, path: &Path) -> Result<Vec<u8>, CameraError> {
    let mut buf = Vector::<u8>::new();
    let ok = imgcodecs::imencode(".png", img, &mut buf, &Vector::new()).cam("encoding a PNG")?;
    if !ok {
        return Err(CameraError::Write {
            path: path.to_path_buf(),
            reason: "OpenCV could not encode the PNG".into(),
        });
    }
    Ok(buf.to_vec())
}

/// Writes a frame as an RGB PNG and a 16-bit depth PNG (raw << 6), each atomically.
pub fn write_pair(frame: &Frame, rgb_path: &Path, depth_path: &Path) -> Result<(), CameraError> {
    let (w, h) = (frame.width as i32, frame.height as i32);
    let n = (frame.width * frame.height) as usize;
    if frame.rgb.len() != n * 3 || frame.depth_raw.len() != n {
        return Err(CameraError::Write {
            path: rgb_path.to_path_buf(),
            reason: format!(
                "the frame's buffers ({} RGB bytes, {} depth values) do not match {w}x{h}",
                frame.rgb.len(),
                frame.depth_raw.len()
            ),
        });
    }
    let rgb = Mat::new_rows_cols_with_bytes::<Vec3b>(h, w, &frame.rgb).cam("wrapping RGB")?;
    let mut bgr = Mat::default();
    imgproc::cvt_color_def(&rgb, &mut bgr, imgproc::COLOR_RGB2BGR).cam("converting to BGR")?;
    let shifted: Vec<u16> = frame
        .depth_raw
        .iter()
        .map(|v| (v & 0x3FF) << DEPTH_SHIFT)
        .collect();
    let depth = Mat::new_rows_cols_with_data::<u16>(h, w, &shifted).cam("wrapping depth")?;
    let rgb_png = encode_png(&bgr, rgb_path)?;
    let depth_png = encode_png(&depth, depth_path)?;
    let write = |p: &Path, b: &[u8]| {
        atomic_write(p, b).map_err(|e| CameraError::Write {
            path: p.to_path_buf(),
            reason: e.to_string(),
        })
    };
    write(rgb_path, &rgb_png)?;
    write(depth_path, &depth_png)
}

/// One pair of files, served as a still camera: the same frame on every call.
#[derive(Debug, Clone)]
pub struct FileSource {
    rgb: PathBuf,
    depth: PathBuf,
    frame: Frame,
    served: u64,
    period_s: f64,
}

impl FileSource {
    /// Reads the pair now, so a bad file is reported when the source is opened.
    pub fn open(rgb: &Path, depth: &Path) -> Result<FileSource, CameraError> {
        let frame = read_pair(rgb, depth, 0.0)?;
        Ok(FileSource {
            rgb: rgb.to_path_buf(),
            depth: depth.to_path_buf(),
            frame,
            served: 0,
            period_s: 1.0 / 30.0,
        })
    }
}

impl FrameSource for FileSource {
    fn next_frame(&mut self) -> Result<Frame, CameraError> {
        let mut f = self.frame.clone();
        f.time_s = self.served as f64 * self.period_s;
        self.served += 1;
        Ok(f)
    }

    fn describe(&self) -> String {
        format!("files {} + {}", self.rgb.display(), self.depth.display())
    }
}

/// A directory of recorded pairs played in a loop, read one pair per frame.
#[derive(Debug, Clone)]
pub struct DirectorySource {
    dir: PathBuf,
    pairs: Vec<(PathBuf, PathBuf)>,
    next: usize,
    served: u64,
    /// Seconds between frames (the frame times a player sees).
    pub period_s: f64,
}

impl DirectorySource {
    /// Finds the pairs: `NAME_rgb.png` + `NAME_depth16.png`, or `rgb.png` + `depth16.png`,
    /// in the directory or one level down (a directory per recorded scene), in name order.
    pub fn open(dir: &Path) -> Result<DirectorySource, CameraError> {
        let mut pairs = pairs_in(dir)?;
        let mut subdirs: Vec<PathBuf> = list(dir)?.into_iter().filter(|p| p.is_dir()).collect();
        subdirs.sort();
        for sub in subdirs {
            pairs.extend(pairs_in(&sub)?);
        }
        if pairs.is_empty() {
            return Err(CameraError::NoPairs {
                dir: dir.to_path_buf(),
            });
        }
        Ok(DirectorySource {
            dir: dir.to_path_buf(),
            pairs,
            next: 0,
            served: 0,
            period_s: 1.0 / 30.0,
        })
    }

    /// The pairs in play order.
    pub fn pairs(&self) -> &[(PathBuf, PathBuf)] {
        &self.pairs
    }
}

fn list(dir: &Path) -> Result<Vec<PathBuf>, CameraError> {
    let rd = std::fs::read_dir(dir).map_err(|source| CameraError::DirUnreadable {
        dir: dir.to_path_buf(),
        source,
    })?;
    Ok(rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
}

fn pairs_in(dir: &Path) -> Result<Vec<(PathBuf, PathBuf)>, CameraError> {
    let mut out = Vec::new();
    let mut files = list(dir)?;
    files.sort();
    for f in files {
        let Some(name) = f.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let depth_name = if name == "rgb.png" {
            "depth16.png".to_string()
        } else if let Some(stem) = name.strip_suffix("_rgb.png") {
            format!("{stem}_depth16.png")
        } else {
            continue;
        };
        let depth = dir.join(depth_name);
        if depth.is_file() {
            out.push((f.clone(), depth));
        }
    }
    Ok(out)
}

impl FrameSource for DirectorySource {
    fn next_frame(&mut self) -> Result<Frame, CameraError> {
        let (rgb, depth) = &self.pairs[self.next % self.pairs.len()];
        self.next = (self.next + 1) % self.pairs.len();
        let t = self.served as f64 * self.period_s;
        self.served += 1;
        read_pair(rgb, depth, t)
    }

    fn describe(&self) -> String {
        format!(
            "{} recorded pairs in {} (looping)",
            self.pairs.len(),
            self.dir.display()
        )
    }
}

/// Saves frames as numbered pairs `frame-NNNN_rgb.png` / `frame-NNNN_depth16.png`, which a
/// [`DirectorySource`] plays back. Numbering continues after what the directory holds, so a
/// recording never overwrites an earlier one.
#[derive(Debug, Clone)]
pub struct Recorder {
    dir: PathBuf,
    next: u32,
}

impl Recorder {
    /// Records into `dir` (created when missing).
    pub fn new(dir: &Path) -> Result<Recorder, CameraError> {
        std::fs::create_dir_all(dir).map_err(|e| CameraError::Write {
            path: dir.to_path_buf(),
            reason: e.to_string(),
        })?;
        let next = list(dir)?
            .iter()
            .filter_map(|p| {
                let name = p.file_name()?.to_str()?;
                name.strip_prefix("frame-")?
                    .strip_suffix("_rgb.png")?
                    .parse::<u32>()
                    .ok()
            })
            .max()
            .map_or(1, |n| n + 1);
        Ok(Recorder {
            dir: dir.to_path_buf(),
            next,
        })
    }

    /// Saves the frame; returns the two paths written.
    pub fn record(&mut self, frame: &Frame) -> Result<(PathBuf, PathBuf), CameraError> {
        let stem = format!("frame-{:04}", self.next);
        let rgb = self.dir.join(format!("{stem}_rgb.png"));
        let depth = self.dir.join(format!("{stem}_depth16.png"));
        write_pair(frame, &rgb, &depth)?;
        self.next += 1;
        Ok((rgb, depth))
    }
}
