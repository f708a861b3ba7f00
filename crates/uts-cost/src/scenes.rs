//! The scenes of the article's Fig. 2, with the parameters its text gives
//! (reconstructed from the garbled print; `docs/cost.md` shows the reading):
//!
//! | scene | `T` (UTS triangles) | `R` | `T_R` proposed | `T_R` SaarCOR |
//! |---|---|---|---|---|
//! | ideal (Fig. 2a) | `R` = 786 432 (one triangle per ray) | 786 432 | 1 | 1 |
//! | "cruiser" (Fig. 2b) | 2.4e8 | 786 432 | 10 | 15 |
//! | "office" (Fig. 2c) | 4.0e8 | 786 432 | 10 | 7 |
//!
//! `R = 786 432` is a 1024 x 768 screen. "office" and "cruiser" are the
//! SaarCOR test scenes of the article's ref. \[14\]; `T` is the triangle count
//! the article assumes for their ultimate (sub-pixel) versions, and the
//! SaarCOR `T_R` are triangles tested per ray in SaarCOR's own statistics.

use serde::Serialize;

use crate::error::CostError;
use crate::proposed::ProposedParams;
use crate::saarcor::{SaarcorParams, DEFAULT_TRAVERSAL_PER_TRIANGLE};
use crate::supersample::Levels;

/// Rays of the article's Fig. 2: a 1024 x 768 screen.
pub const ARTICLE_RAYS: f64 = 786_432.0;

/// The parameters of one comparison.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Scene {
    /// Name used in reports.
    pub name: &'static str,
    /// `T`: scene triangles for the proposed approach.
    pub triangles: f64,
    /// `R`: rays without supersampling.
    pub rays: f64,
    /// `T_R` of the proposed approach (hits per sample ray).
    pub tri_per_ray: f64,
    /// `T_R` of SaarCOR (triangles tested per ray).
    pub saarcor_tri_per_ray: f64,
    /// SaarCOR traversal steps per tested triangle (`n_trav`, default 4).
    pub traversal_per_triangle: f64,
}

/// The article's scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ArticleScene {
    /// Fig. 2a: one triangle per ray.
    Ideal,
    /// Fig. 2b: SaarCOR's "cruiser".
    Cruiser,
    /// Fig. 2c: SaarCOR's "office".
    Office,
}

impl ArticleScene {
    /// All three, in the order of Fig. 2.
    pub const ALL: [ArticleScene; 3] = [
        ArticleScene::Ideal,
        ArticleScene::Cruiser,
        ArticleScene::Office,
    ];

    /// The scene's parameters.
    pub fn scene(self) -> Scene {
        let (name, triangles, tri_per_ray, saarcor_tri_per_ray) = match self {
            ArticleScene::Ideal => ("ideal", ARTICLE_RAYS, 1.0, 1.0),
            ArticleScene::Cruiser => ("cruiser", 2.4e8, 10.0, 15.0),
            ArticleScene::Office => ("office", 4.0e8, 10.0, 7.0),
        };
        Scene {
            name,
            triangles,
            rays: ARTICLE_RAYS,
            tri_per_ray,
            saarcor_tri_per_ray,
            traversal_per_triangle: DEFAULT_TRAVERSAL_PER_TRIANGLE,
        }
    }

    /// Parses a name (`ideal`, `cruiser`, `office`).
    pub fn from_name(s: &str) -> Option<ArticleScene> {
        ArticleScene::ALL.into_iter().find(|a| a.scene().name == s)
    }
}

impl Scene {
    /// (21a)'s inputs at `levels`.
    pub fn proposed(&self, levels: Levels) -> ProposedParams {
        ProposedParams {
            triangles: self.triangles,
            rays: self.rays,
            tri_per_ray: self.tri_per_ray,
            levels,
        }
    }

    /// (21b)'s inputs at `levels`.
    pub fn saarcor(&self, levels: Levels) -> SaarcorParams {
        SaarcorParams {
            rays: self.rays,
            tri_per_ray: self.saarcor_tri_per_ray,
            levels,
            traversal_per_triangle: self.traversal_per_triangle,
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), CostError> {
        self.proposed(Levels::NONE).validate()?;
        self.saarcor(Levels::NONE).validate()
    }
}
