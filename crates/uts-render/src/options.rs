//! Typed render options with documented defaults.

use serde::Serialize;

/// How the triangle stream is turned into hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The article's stages 1-4 (paper.rs), with Sierpinski subdivision on
    /// the fly for triangles larger than a sample (sierpinski.rs). Default.
    #[default]
    Paper,
    /// Exact integer edge functions with a top-left rule (exact.rs).
    Exact,
    /// Möller-Trumbore over a BVH in `f32` on the decoded mesh
    /// (reference.rs); not streaming: it keeps every triangle.
    Reference,
}

impl Method {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Paper => "paper",
            Method::Exact => "exact",
            Method::Reference => "reference",
        }
    }
}

/// Samples per pixel: 1, 4 (2 x 2) or 16 (4 x 4), on a regular grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
pub enum Supersample {
    /// One ray per pixel. Default.
    #[default]
    X1,
    /// 2 x 2 rays per pixel.
    X4,
    /// 4 x 4 rays per pixel.
    X16,
}

impl Supersample {
    /// Rays per pixel axis `k`.
    pub fn per_axis(self) -> u32 {
        match self {
            Supersample::X1 => 1,
            Supersample::X4 => 2,
            Supersample::X16 => 4,
        }
    }

    /// From a sample count (1, 4 or 16).
    pub fn from_count(n: u32) -> Option<Supersample> {
        match n {
            1 => Some(Supersample::X1),
            4 => Some(Supersample::X4),
            16 => Some(Supersample::X16),
            _ => None,
        }
    }

    /// Samples per pixel.
    pub fn count(self) -> u32 {
        self.per_axis() * self.per_axis()
    }
}

/// Which triangles are skipped by orientation (all methods alike).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
pub enum FaceCulling {
    /// Skip triangles whose counter-clockwise normal faces away from the
    /// eye (and edge-on ones), and blocks whose normal cone faces away.
    /// Default: packed UTS are closed surfaces seen from outside.
    #[default]
    Back,
    /// Draw both sides (for open meshes and a camera inside the object).
    None,
}

/// Sierpinski subdivision on the fly (method.md §7) for the `paper` method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Subdivision {
    /// Largest number of levels (each level makes 4 children). A triangle
    /// still crossing two or more ray lines at this depth is drawn at one ray
    /// and counted as capped. Default 10 (a triangle up to about 1000 samples
    /// across is fully covered); 0 turns subdivision off (the article's
    /// stages 1-4 alone).
    pub max_depth: u8,
}

impl Default for Subdivision {
    fn default() -> Self {
        Subdivision { max_depth: 10 }
    }
}

/// All render options.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[non_exhaustive]
pub struct RenderOptions {
    /// Method (default `paper`).
    pub method: Method,
    /// Supersampling (default 1 sample per pixel).
    pub supersample: Supersample,
    /// Face culling (default back faces).
    pub culling: FaceCulling,
    /// On-the-fly subdivision for `paper` (default depth cap 10).
    pub subdivision: Subdivision,
}

impl RenderOptions {
    /// Options with this method and the other defaults.
    pub fn with_method(mut self, m: Method) -> Self {
        self.method = m;
        self
    }
    /// Options with this supersampling.
    pub fn with_supersample(mut self, s: Supersample) -> Self {
        self.supersample = s;
        self
    }
    /// Options with this face culling.
    pub fn with_culling(mut self, c: FaceCulling) -> Self {
        self.culling = c;
        self
    }
    /// Options with this subdivision depth cap.
    pub fn with_max_depth(mut self, d: u8) -> Self {
        self.subdivision.max_depth = d;
        self
    }
}
