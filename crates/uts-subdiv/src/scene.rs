//! Scene files: give every object of a scene its own Lmax from the nearest
//! distance it is ever seen from, by condition (1)
//! `Lmax = 2 Dmin tan(alpha / 2)`, so nothing is modelled finer than the
//! scene needs. An object that already satisfies (1) is copied, not
//! subdivided.
//!
//! Format (TOML), paths relative to the scene file:
//!
//! ```toml
//! [view]
//! # Either the pixel angle directly ...
//! alpha_rad = 0.0009765625
//! # ... or a screen: vertical field of view and rows (alpha = the angle of
//! # the centre pixel, 2 atan(tan(fov/2) / rows)).
//! # fov_y_deg = 60.0
//! # height_px = 1080
//! # Closest the camera may come to any object (metres); default 0.01.
//! near_m = 0.05
//!
//! [[object]]
//! name = "bunny"
//! mesh = "bunny.obj"
//! output = "out/bunny.ply"
//! position = [0.0, 0.0, 0.0]  # where the mesh's origin is placed; default 0
//! nearest_m = 2.0             # nearest viewing distance Dmin ...
//!
//! [[object]]
//! name = "spot"
//! mesh = "spot.obj"
//! output = "out/spot.ply"
//! position = [3.0, 0.0, 0.0]
//! camera_path = [[0.0, 0.0, 10.0], [3.0, 0.0, 4.0]]  # ... or a camera path
//! scheme = "arc"              # optional; default the default scheme
//! ```
//!
//! With a camera path, `Dmin` is the smallest distance between the path (a
//! polyline of camera positions) and the object's bounding box, found per
//! segment by ternary search (the distance to a convex box along a line is
//! convex); it is clamped to `near_m`.

use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::Deserialize;
use uts_mesh::{Aabb, Mesh};

use crate::Scheme;

/// Problems with a scene file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// Not valid TOML or not the schema.
    #[error("scene file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// A semantic problem with one object.
    #[error("scene file {path}, object `{object}`: {message}")]
    Object {
        /// The file.
        path: PathBuf,
        /// Object name.
        object: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

/// The `[view]` table.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneView {
    /// Allowed angular error, radians.
    pub alpha_rad: Option<f64>,
    /// Vertical field of view, degrees.
    pub fov_y_deg: Option<f64>,
    /// Screen rows.
    pub height_px: Option<u32>,
    /// Nearest allowed camera distance, metres (default 0.01).
    pub near_m: Option<f64>,
}

/// One `[[object]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    /// Name, for reports.
    pub name: String,
    /// Input mesh, relative to the scene file.
    pub mesh: PathBuf,
    /// Output mesh, relative to the scene file.
    pub output: PathBuf,
    /// Placement of the mesh origin, metres.
    #[serde(default)]
    pub position: [f64; 3],
    /// Nearest viewing distance, metres.
    pub nearest_m: Option<f64>,
    /// Camera positions, metres.
    pub camera_path: Option<Vec<[f64; 3]>>,
    /// Scheme name.
    pub scheme: Option<String>,
}

/// A parsed scene.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The view profile.
    pub view: SceneView,
    /// The objects.
    #[serde(rename = "object", default)]
    pub objects: Vec<SceneObject>,
}

impl Scene {
    /// Parses scene TOML; `path` is used in messages only.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// The pixel angle alpha, radians.
    pub fn alpha_rad(&self, path: &Path) -> Result<f64, SceneError> {
        let v = &self.view;
        let a = match (v.alpha_rad, v.fov_y_deg, v.height_px) {
            (Some(a), None, None) => a,
            (None, Some(f), Some(h)) if h > 0 => {
                2.0 * ((0.5 * f.to_radians()).tan() / h as f64).atan()
            }
            _ => {
                return Err(SceneError::Parse {
                    path: path.to_path_buf(),
                    message: "[view] needs either alpha_rad, or fov_y_deg and height_px".into(),
                })
            }
        };
        if !(a.is_finite() && a > 0.0 && a < std::f64::consts::PI) {
            return Err(SceneError::Parse {
                path: path.to_path_buf(),
                message: format!("the pixel angle must be in (0, pi) radians, got {a}"),
            });
        }
        Ok(a)
    }
}

/// Condition (1): the longest edge invisible from `dmin_m` at `alpha_rad`.
pub fn lmax_for(dmin_m: f64, alpha_rad: f64) -> f64 {
    uts_view::lmax_m(dmin_m, alpha_rad)
}

/// Distance from point `p` to box `b`, metres.
pub fn point_box_distance(p: DVec3, b: &Aabb) -> f64 {
    let (lo, hi) = (DVec3::from(b.min), DVec3::from(b.max));
    (p.clamp(lo, hi) - p).length()
}

/// Smallest distance between a camera polyline and a box, metres.
pub fn path_box_distance(path: &[DVec3], b: &Aabb) -> f64 {
    let f = |a: DVec3, c: DVec3, t: f64| point_box_distance(a + (c - a) * t, b);
    let mut best = path
        .iter()
        .map(|&p| point_box_distance(p, b))
        .fold(f64::INFINITY, f64::min);
    for w in path.windows(2) {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..100 {
            let m1 = lo + (hi - lo) / 3.0;
            let m2 = hi - (hi - lo) / 3.0;
            if f(w[0], w[1], m1) <= f(w[0], w[1], m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        best = best.min(f(w[0], w[1], 0.5 * (lo + hi)));
    }
    best
}

/// What to do with one object.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectPlan {
    /// Name.
    pub name: String,
    /// Input path (resolved).
    pub mesh: PathBuf,
    /// Output path (resolved).
    pub output: PathBuf,
    /// Nearest viewing distance used, metres.
    pub dmin_m: f64,
    /// Lmax from (1), metres.
    pub lmax_m: f64,
    /// Scheme.
    pub scheme: Scheme,
}

/// Resolves one object against its mesh (already read), giving its Lmax.
pub fn plan_object(
    scene: &Scene,
    path: &Path,
    obj: &SceneObject,
    mesh: &Mesh,
) -> Result<ObjectPlan, SceneError> {
    let err = |message: String| SceneError::Object {
        path: path.to_path_buf(),
        object: obj.name.clone(),
        message,
    };
    let alpha = scene.alpha_rad(path)?;
    let near = scene.view.near_m.unwrap_or(0.01);
    let mut b = mesh.bounds();
    for a in 0..3 {
        b.min[a] += obj.position[a];
        b.max[a] += obj.position[a];
    }
    let dmin = match (obj.nearest_m, &obj.camera_path) {
        (Some(d), None) => d,
        (None, Some(p)) if !p.is_empty() => {
            let pts: Vec<DVec3> = p.iter().map(|&q| DVec3::from(q)).collect();
            path_box_distance(&pts, &b)
        }
        _ => {
            return Err(err(
                "give exactly one of nearest_m or a non-empty camera_path".into(),
            ))
        }
    };
    if !dmin.is_finite() || dmin < 0.0 {
        return Err(err(format!("nearest distance must be >= 0 m, got {dmin}")));
    }
    let dmin = dmin.max(near);
    let scheme = match &obj.scheme {
        None => Scheme::default(),
        Some(s) => s
            .parse()
            .map_err(|e: crate::UnknownScheme| err(e.to_string()))?,
    };
    let base = path.parent().unwrap_or(Path::new("."));
    Ok(ObjectPlan {
        name: obj.name.clone(),
        mesh: base.join(&obj.mesh),
        output: base.join(&obj.output),
        dmin_m: dmin,
        lmax_m: lmax_for(dmin, alpha),
        scheme,
    })
}

/// True when some edge of `mesh` is longer than `lmax_m` (then the object
/// must be subdivided; otherwise it already satisfies (1) and is copied).
pub fn needs_subdivision(mesh: &Mesh, lmax_m: f64) -> bool {
    mesh.triangles.iter().any(|t| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
        a.distance(b) > lmax_m || b.distance(c) > lmax_m || c.distance(a) > lmax_m
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use uts_mesh::procedural;

    const TEXT: &str = r#"
[view]
alpha_rad = 0.001
near_m = 0.5
[[object]]
name = "a"
mesh = "a.obj"
output = "a.ply"
nearest_m = 2.0
[[object]]
name = "b"
mesh = "b.obj"
output = "b.ply"
position = [10.0, 0.0, 0.0]
camera_path = [[0.0, 0.0, 5.0], [10.0, 0.0, 5.0]]
"#;

    #[test]
    fn lmax_follows_condition_one_and_the_camera_path() {
        let p = Path::new("/s/scene.toml");
        let s = Scene::parse(TEXT, p).unwrap();
        let m = procedural::icosahedron();
        let a = plan_object(&s, p, &s.objects[0], &m).unwrap();
        assert!((a.lmax_m - 2.0 * 2.0 * 0.0005f64.tan()).abs() < 1e-15);
        assert_eq!(a.output, PathBuf::from("/s/a.ply"));
        let b = plan_object(&s, p, &s.objects[1], &m).unwrap();
        // The path passes 5 m above the centre, so above the top of the box.
        assert!(
            (b.dmin_m - (5.0 - m.bounds().max[2])).abs() < 1e-9,
            "{}",
            b.dmin_m
        );
    }

    #[test]
    fn bad_scenes_are_reported() {
        let p = Path::new("s.toml");
        assert!(Scene::parse("[view]\nalpha = 1", p).is_err());
        let s = Scene::parse(
            "[view]\nalpha_rad = 0.001\n[[object]]\nname='x'\nmesh='x'\noutput='y'\n",
            p,
        )
        .unwrap();
        let e = plan_object(&s, p, &s.objects[0], &procedural::cube()).unwrap_err();
        assert!(e.to_string().contains("nearest_m"));
    }

    #[test]
    fn copy_when_already_fine_enough() {
        let m = procedural::cube();
        assert!(needs_subdivision(&m, 2.0));
        assert!(!needs_subdivision(&m, 3.0));
    }
}
