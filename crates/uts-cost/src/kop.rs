//! Formula (22): `K_op = N_prop / N_SaarCOR`, the ratio of (21a) to (21b),
//! for every operation and for the two classes Fig. 2 plots separately
//! (arithmetic-logic: add, cmp, shift; multiplicative: mul, div). `K_op < 1`
//! means the proposed renderer needs fewer operations than SaarCOR.

use serde::Serialize;

use crate::error::CostError;
use crate::ops::{OpClass, OpCounts};
use crate::proposed::{proposed, ProposedCost};
use crate::saarcor::{saarcor, SaarcorCost};
use crate::scenes::Scene;
use crate::supersample::Levels;

/// `K_op` per class.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Kop {
    /// Every operation.
    pub all: f64,
    /// add + cmp + shift.
    pub alu: f64,
    /// mul + div.
    pub multiplicative: f64,
}

impl Kop {
    /// The ratio of two operation counts, per class (`inf` over zero).
    pub fn ratio(num: &OpCounts, den: &OpCounts) -> Kop {
        let r = |c| num.class(c) / den.class(c);
        Kop {
            all: r(OpClass::All),
            alu: r(OpClass::Alu),
            multiplicative: r(OpClass::Multiplicative),
        }
    }

    /// The value of one class.
    pub fn class(&self, c: OpClass) -> f64 {
        match c {
            OpClass::All => self.all,
            OpClass::Alu => self.alu,
            OpClass::Multiplicative => self.multiplicative,
        }
    }
}

/// One point of Fig. 2: both totals and their ratio at one supersampling.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KopPoint {
    /// Supersampling levels `S`.
    pub levels: u32,
    /// Samples per pixel `4^S`.
    pub samples_per_pixel: u64,
    /// (21a) by block.
    pub proposed: ProposedCost,
    /// (21a) summed.
    pub proposed_total: OpCounts,
    /// (21b) by block.
    pub saarcor: SaarcorCost,
    /// (21b) summed.
    pub saarcor_total: OpCounts,
    /// (22).
    pub k_op: Kop,
}

/// (22) for one scene at one supersampling.
pub fn k_op(scene: &Scene, levels: Levels) -> Result<KopPoint, CostError> {
    let p = proposed(&scene.proposed(levels))?;
    let s = saarcor(&scene.saarcor(levels))?;
    let (pt, st) = (p.total(), s.total());
    Ok(KopPoint {
        levels: levels.get(),
        samples_per_pixel: levels.samples(),
        proposed: p,
        proposed_total: pt,
        saarcor: s,
        saarcor_total: st,
        k_op: Kop::ratio(&pt, &st),
    })
}

/// (22) for `S = 0 ..= max_levels` (the abscissa of Fig. 2).
pub fn sweep(scene: &Scene, max_levels: Levels) -> Result<Vec<KopPoint>, CostError> {
    (0..=max_levels.get())
        .map(|s| k_op(scene, Levels::new(s)?))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenes::ArticleScene;

    #[test]
    fn ideal_case_at_s0_is_81_ops_against_108_per_ray() {
        let p = k_op(&ArticleScene::Ideal.scene(), Levels::NONE).unwrap();
        assert_eq!(p.proposed_total.total(), 81.0 * 786_432.0);
        assert_eq!(p.saarcor_total.total(), 108.0 * 786_432.0);
        assert_eq!(p.k_op.all, 0.75);
    }

    fn curve(a: ArticleScene) -> Vec<f64> {
        sweep(&a.scene(), Levels::new(6).unwrap())
            .unwrap()
            .iter()
            .map(|p| p.k_op.all)
            .collect()
    }

    #[test]
    fn fig2a_ideal_case_is_cheaper_and_more_so_with_supersampling() {
        let k = curve(ArticleScene::Ideal);
        assert!(k.iter().all(|&x| x < 1.0), "{k:?}");
        assert!(k.windows(2).all(|w| w[1] < w[0]), "{k:?}");
    }

    #[test]
    fn fig2bc_real_scenes_are_dearer_by_a_shrinking_margin() {
        for a in [ArticleScene::Cruiser, ArticleScene::Office] {
            let k = curve(a);
            assert!(k.iter().all(|&x| x > 1.0), "{a:?} {k:?}");
            assert!(k.windows(2).all(|w| w[1] < w[0]), "{a:?} {k:?}");
        }
    }

    proptest::proptest! {
        /// For any scene, K_op falls with supersampling as long as a
        /// proposed triangle costs more per ray-sized area than a SaarCOR ray
        /// (then the fixed stage-1 cost is spread over more samples).
        #[test]
        fn proposed_grows_slower_than_saarcor(
            t in 1.0f64..1e9, r in 1.0f64..1e7, tr in 0.0f64..20.0, trs in 0.5f64..20.0, s in 0u32..8,
        ) {
            let scene = Scene {
                name: "p",
                triangles: t,
                rays: r,
                tri_per_ray: tr,
                saarcor_tri_per_ray: trs,
                traversal_per_triangle: 4.0,
            };
            let a = k_op(&scene, Levels::new(s).unwrap()).unwrap();
            let b = k_op(&scene, Levels::new(s + 1).unwrap()).unwrap();
            // SaarCOR scales by exactly 4 per level, the proposed by at most 4.
            proptest::prop_assert!((b.saarcor_total.total() / a.saarcor_total.total() - 4.0).abs() < 1e-9);
            proptest::prop_assert!(b.proposed_total.total() <= 4.0 * a.proposed_total.total() * (1.0 + 1e-12));
            proptest::prop_assert!(b.k_op.all <= a.k_op.all * (1.0 + 1e-12));
        }
    }
}
