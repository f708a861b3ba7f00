//! A packed UTS file as a triangle stream for the measurements and the
//! simulator: its blocks (triangles, bounds, bits on the bus), the scene box
//! and the default camera of the article's set-up.
//!
//! The file is decoded with `uts_format::BlockReader` (safe on untrusted
//! input: a damaged file is a typed error naming the byte). The blocks are
//! kept in memory because the simulator streams them several times (once
//! per supersampling and per Table 2 distance).
//!
//! Default camera (every part overridable, see [`CameraChoice`]): the file's
//! view record gives the screen (`W x H`), the pixel angle `alpha` (the
//! vertical field of view is `2 atan(H alpha / 2)`, so one pixel at the
//! centre subtends `alpha`) and `Dmin`; the eye is at `Dmin` from the centre
//! of the file's bounding box along `+z`, looking at the centre, `+y` up.
//! Without a view record: 1024 x 768, a vertical field of view of 0.75 rad
//! (the article's `beta`), and the distance of (15) that fits `l_TS`.

use std::io::Read;

use glam::DVec3;
use serde::Serialize;
use uts_format::{BlockReader, FormatError, Header, LatticeTriangle};
use uts_render::cull::{BlockBounds, NormalCone};
use uts_render::{Camera, LatticeBox};

use crate::simulate::StreamBlock;

/// One decoded block, owned.
#[derive(Clone, Debug)]
pub struct OwnedBlock {
    /// Triangles in stream order.
    pub triangles: Vec<LatticeTriangle>,
    /// Bounding box and normal cone from the file.
    pub bounds: BlockBounds,
    /// Bits of the block's record in the file.
    pub bits: f64,
}

/// A decoded file.
#[derive(Clone, Debug)]
pub struct UtsStream {
    /// The file header.
    pub header: Header,
    /// Its blocks.
    pub blocks: Vec<OwnedBlock>,
    /// The box around every block.
    pub scene: LatticeBox,
}

/// Summary of a stream for reports.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StreamSummary {
    /// Blocks.
    pub blocks: u64,
    /// Triangles.
    pub triangles: u64,
    /// Bits of all block records.
    pub bits: f64,
    /// Average bits per triangle (block headers included).
    pub bits_per_triangle: f64,
}

impl UtsStream {
    /// Decodes a whole file from a reader.
    pub fn read(r: impl Read) -> Result<UtsStream, FormatError> {
        let reader = BlockReader::open(r)?;
        let header = reader.header().clone();
        let mut blocks = Vec::new();
        let mut scene: Option<LatticeBox> = None;
        for b in reader {
            let b = b?;
            let bbox = LatticeBox {
                min: b.bbox_lsb[0],
                max: b.bbox_lsb[1],
            };
            let s = scene.get_or_insert(bbox);
            for a in 0..3 {
                s.min[a] = s.min[a].min(bbox.min[a]);
                s.max[a] = s.max[a].max(bbox.max[a]);
            }
            let cone = (!b.normal_cone.is_all()).then_some(NormalCone {
                axis: b.normal_cone.axis,
                cos_half_angle: b.normal_cone.cos_half_angle,
            });
            blocks.push(OwnedBlock {
                bits: 8.0 * b.stats.record_bytes as f64,
                triangles: b.triangles,
                bounds: BlockBounds { bbox, cone },
            });
        }
        Ok(UtsStream {
            header,
            blocks,
            scene: scene.unwrap_or(LatticeBox {
                min: [0; 3],
                max: [0; 3],
            }),
        })
    }

    /// The blocks as the simulator takes them.
    pub fn stream_blocks(&self) -> Vec<StreamBlock<'_>> {
        self.blocks
            .iter()
            .map(|b| StreamBlock {
                triangles: &b.triangles,
                bounds: Some(b.bounds),
                bits: b.bits,
            })
            .collect()
    }

    /// Counts and bits.
    pub fn summary(&self) -> StreamSummary {
        let triangles: u64 = self.blocks.iter().map(|b| b.triangles.len() as u64).sum();
        let bits: f64 = self.blocks.iter().map(|b| b.bits).sum();
        StreamSummary {
            blocks: self.blocks.len() as u64,
            triangles,
            bits,
            bits_per_triangle: if triangles == 0 {
                0.0
            } else {
                bits / triangles as f64
            },
        }
    }

    /// Centre of the scene box, metres.
    pub fn centre_m(&self) -> DVec3 {
        let l = &self.header.lattice;
        (l.dequantize(self.scene.min) + l.dequantize(self.scene.max)) * 0.5
    }
}

/// Camera choices; `None` fields take the defaults of the module doc.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct CameraChoice {
    /// Image width, pixels.
    pub width_px: Option<u32>,
    /// Image height, pixels.
    pub height_px: Option<u32>,
    /// Vertical field of view, degrees.
    pub fov_y_deg: Option<f64>,
    /// Eye distance from the look-at point, metres.
    pub distance_m: Option<f64>,
    /// Direction from the look-at point to the eye (default `+z`).
    pub direction: Option<[f64; 3]>,
    /// Eye position, metres (overrides distance and direction).
    pub eye_m: Option<[f64; 3]>,
    /// Look-at point, metres (default: the box centre).
    pub look_at_m: Option<[f64; 3]>,
    /// Up vector (default `+y`, or `+x` when looking along `y`).
    pub up: Option<[f64; 3]>,
}

/// The article's default vertical view angle `beta`, radians (used without a
/// view record).
pub const DEFAULT_BETA_RAD: f64 = 0.75;

impl CameraChoice {
    /// The default distance for a file: `Dmin` of its view record, else (15).
    pub fn default_distance_m(header: &Header, fov_y_deg: f64) -> f64 {
        match header.view {
            Some(v) => v.dmin_m,
            None => header.l_ts_m / (2.0 * (0.5 * fov_y_deg.to_radians()).tan()),
        }
    }

    /// The camera for a stream, with `scale` multiplying the distance (Table 2
    /// rows at `D / Dmin`).
    pub fn camera(&self, s: &UtsStream, scale: f64) -> Camera {
        let v = s.header.view;
        let width = self
            .width_px
            .or(v.map(|v| v.screen_width_px))
            .unwrap_or(1024);
        let height = self
            .height_px
            .or(v.map(|v| v.screen_height_px))
            .unwrap_or(768);
        let fov = self.fov_y_deg.unwrap_or_else(|| match v {
            Some(v) => {
                2.0 * (0.5 * v.screen_height_px as f64 * v.alpha_rad)
                    .atan()
                    .to_degrees()
            }
            None => DEFAULT_BETA_RAD.to_degrees(),
        });
        let look = self
            .look_at_m
            .map(DVec3::from)
            .unwrap_or_else(|| s.centre_m());
        let dist = self
            .distance_m
            .unwrap_or_else(|| Self::default_distance_m(&s.header, fov))
            * scale;
        let dir = DVec3::from(self.direction.unwrap_or([0.0, 0.0, 1.0])).normalize_or(DVec3::Z);
        let eye = self.eye_m.map(DVec3::from).unwrap_or(look + dir * dist);
        let up = self.up.map(DVec3::from).unwrap_or_else(|| {
            let f = (look - eye).normalize_or(DVec3::Z);
            if f.cross(DVec3::Y).length() < 1e-6 {
                DVec3::X
            } else {
                DVec3::Y
            }
        });
        Camera::new(eye, look, up, fov, width, height)
    }
}
