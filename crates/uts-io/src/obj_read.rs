//! Wavefront OBJ reading: a line-numbered validation pass, then `tobj`.
//!
//! `tobj` parses the geometry (objects, groups, `v/vt/vn` index triples
//! merged into one index per distinct triple), but its errors carry no line
//! number and it accepts NaN and infinite coordinates. So a first pass over
//! the text checks every `v`, `vt`, `vn` and `f` statement and reports the
//! first problem with its 1-based line: a token that is not a number, a
//! non-finite coordinate, a face index that is zero or out of range.
//! Only then does `tobj` run (under the caller's `catch_unwind`).
//!
//! Materials are never loaded: uts has no use for them, and `tobj` panics
//! on some malformed MTL statements (`Kd 1 0`), so an `mtllib` line is
//! ignored and a broken material file cannot affect reading the geometry.
//!
//! Faces with more than three corners are triangulated by
//! [`crate::polygon`]; points (`p`) and lines (`l`, and faces with fewer
//! than three corners) are ignored. All objects and groups are merged into
//! one mesh; normals and texture coordinates are kept when every vertex of
//! the file has them.

use std::io::Cursor;

use glam::{Vec2, Vec3};
use uts_mesh::Mesh;

use crate::error::{excerpt, Location, ReadErrorKind};
use crate::polygon::triangulate_polygon;

/// Reads an OBJ file from its bytes.
pub(crate) fn read(bytes: &[u8]) -> Result<Mesh, ReadErrorKind> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        ReadErrorKind::Syntax {
            at: Location::Line(line as u64),
            message: "the text is not valid UTF-8".into(),
        }
    })?;
    validate_lines(text)?;
    // `..Default::default()` covers the fields that tobj's optional
    // features (`merging`, `reordering`) add when another crate enables them.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, _materials) = tobj::load_obj_buf(&mut Cursor::new(text), &options, |_| {
        // Materials are deliberately not loaded (see the module docs).
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| ReadErrorKind::Syntax {
        at: Location::Whole,
        message: format!("OBJ parser: {e}"),
    })?;
    assemble(&models)
}

fn assemble(models: &[tobj::Model]) -> Result<Mesh, ReadErrorKind> {
    let mut mesh = Mesh::default();
    let mut normals: Option<Vec<Vec3>> = Some(Vec::new());
    let mut uvs: Option<Vec<Vec2>> = Some(Vec::new());
    for model in models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let n = m.positions.len() / 3;
        let local: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        mesh.positions.extend_from_slice(&local);
        if let Some(nv) = normals.as_mut() {
            if m.normals.len() == 3 * n {
                nv.extend(
                    m.normals
                        .chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2])),
                );
            } else {
                normals = None;
            }
        }
        if let Some(uv) = uvs.as_mut() {
            if m.texcoords.len() == 2 * n {
                uv.extend(m.texcoords.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])));
            } else {
                uvs = None;
            }
        }
        let mut local_tris = Vec::new();
        if m.face_arities.is_empty() {
            for c in m.indices.chunks_exact(3) {
                local_tris.push([c[0], c[1], c[2]]);
            }
        } else {
            let mut start = 0usize;
            for &a in &m.face_arities {
                let end = start + a as usize;
                let Some(face) = m.indices.get(start..end) else {
                    return Err(ReadErrorKind::Syntax {
                        at: Location::Whole,
                        message: "OBJ parser returned inconsistent face sizes".into(),
                    });
                };
                if face.iter().any(|&i| i as usize >= n) {
                    return Err(ReadErrorKind::Syntax {
                        at: Location::Whole,
                        message: "OBJ parser returned an index out of range".into(),
                    });
                }
                triangulate_polygon(&local, face, &mut local_tris);
                start = end;
            }
        }
        mesh.triangles
            .extend(local_tris.into_iter().map(|t| t.map(|i| i + base)));
    }
    let nv = mesh.positions.len();
    mesh.normals = normals.filter(|v| v.len() == nv && nv > 0);
    mesh.uvs = uvs.filter(|v| v.len() == nv && nv > 0);
    if mesh.triangles.is_empty() {
        return Err(ReadErrorKind::Empty);
    }
    Ok(mesh)
}

fn number(tok: &str, line: u64, expected: &'static str) -> Result<f64, ReadErrorKind> {
    tok.parse::<f64>().map_err(|_| ReadErrorKind::NotANumber {
        at: Location::Line(line),
        token: excerpt(tok),
        expected,
    })
}

/// The line-numbered validation pass (see the module docs).
fn validate_lines(text: &str) -> Result<(), ReadErrorKind> {
    // Final counts first: `tobj` checks absolute indices against the whole
    // file's vertices and relative ones against those defined so far.
    let mut total = [0u64; 3];
    for l in text.lines() {
        match l.split_whitespace().next() {
            Some("v") => total[0] += 1,
            Some("vt") => total[1] += 1,
            Some("vn") => total[2] += 1,
            _ => {}
        }
    }
    let mut so_far = [0u64; 3];
    for (k, l) in text.lines().enumerate() {
        let line = k as u64 + 1;
        let at = Location::Line(line);
        let mut words = l.split_whitespace();
        match words.next() {
            Some("v") => {
                let toks: Vec<&str> = words.collect();
                if !matches!(toks.len(), 3 | 4 | 6) {
                    return Err(ReadErrorKind::Syntax {
                        at,
                        message: format!(
                            "a vertex needs 3 coordinates (optionally w, or r g b), found {} values",
                            toks.len()
                        ),
                    });
                }
                let mut xyz = [0f64; 3];
                for (c, t) in xyz.iter_mut().zip(&toks) {
                    *c = number(t, line, "a vertex coordinate")?;
                }
                for t in &toks[3..] {
                    number(t, line, "a vertex weight or colour")?;
                }
                if toks.len() == 4 {
                    let w = number(toks[3], line, "a vertex weight")?;
                    if w == 0.0 {
                        return Err(ReadErrorKind::Syntax {
                            at,
                            message: "vertex weight w is 0".into(),
                        });
                    }
                    xyz = xyz.map(|c| c / w);
                }
                if let Some(&bad) = xyz.iter().find(|c| !(**c as f32).is_finite()) {
                    return Err(ReadErrorKind::NonFinite {
                        at,
                        vertex: so_far[0],
                        value: bad,
                    });
                }
                so_far[0] += 1;
            }
            Some(kw @ ("vt" | "vn")) => {
                let (need, what, slot) = if kw == "vt" {
                    (2, "a texture coordinate", 1)
                } else {
                    (3, "a normal component", 2)
                };
                let toks: Vec<&str> = words.collect();
                if toks.len() < need {
                    return Err(ReadErrorKind::Syntax {
                        at,
                        message: format!("`{kw}` needs {need} numbers, found {}", toks.len()),
                    });
                }
                for t in &toks {
                    let x = number(t, line, what)?;
                    if !(x as f32).is_finite() {
                        return Err(ReadErrorKind::Syntax {
                            at,
                            message: format!("`{kw}` has a non-finite value ({x})"),
                        });
                    }
                }
                so_far[slot] += 1;
            }
            Some(kw @ ("f" | "l")) => {
                for corner in words {
                    for (slot, part) in corner.split('/').enumerate() {
                        if part.is_empty() && slot > 0 {
                            continue;
                        }
                        if slot > 2 {
                            return Err(ReadErrorKind::Syntax {
                                at,
                                message: format!(
                                    "face corner `{}` has more than v/vt/vn",
                                    excerpt(corner)
                                ),
                            });
                        }
                        let i: i64 = part.parse().map_err(|_| ReadErrorKind::NotANumber {
                            at,
                            token: excerpt(part),
                            expected: "a face index",
                        })?;
                        let ok = if i < 0 {
                            i.unsigned_abs() <= so_far[slot]
                        } else {
                            i >= 1 && (i as u64) <= total[slot]
                        };
                        if !ok {
                            let count = if i < 0 { so_far[slot] } else { total[slot] };
                            if slot == 0 {
                                return Err(ReadErrorKind::IndexOutOfRange {
                                    at,
                                    index: i,
                                    vertex_count: count,
                                });
                            }
                            let what = if slot == 1 {
                                "texture coordinate"
                            } else {
                                "normal"
                            };
                            return Err(ReadErrorKind::Syntax {
                                at,
                                message: format!(
                                    "`{kw}` refers to {what} {i}, but there are {count}"
                                ),
                            });
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> ReadErrorKind {
        read(text.as_bytes()).unwrap_err()
    }

    #[test]
    fn quad_and_triangle_with_uvs() {
        let m = read(
            b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
              f 1/1 2/2 3/3 4/4\nf 1/1 3/3 2/2\n",
        )
        .unwrap();
        assert_eq!(m.triangles.len(), 3);
        assert_eq!(m.positions.len(), 4);
        assert!(m.uvs.is_some() && m.normals.is_none());
    }

    #[test]
    fn non_convex_face_is_triangulated_inside_the_polygon() {
        // An L-shaped hexagon: a fan from corner 1 would cover the notch
        // (area 4 instead of 3).
        let m =
            read(b"v 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\nf 1 2 3 4 5 6\n").unwrap();
        assert_eq!(m.triangles.len(), 4);
        assert!((m.area_m2() - 3.0).abs() < 1e-9, "{}", m.area_m2());
    }

    #[test]
    fn relative_indices_resolve() {
        let m = read(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn errors_name_the_line() {
        assert!(matches!(
            err("v 0 0 0\nv 1 x 0\n"),
            ReadErrorKind::NotANumber {
                at: Location::Line(2),
                ..
            }
        ));
        assert!(matches!(
            err("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n"),
            ReadErrorKind::NonFinite {
                at: Location::Line(3),
                vertex: 2,
                ..
            }
        ));
        assert!(matches!(
            err("v 0 0 0\nv 1 0 1e39\n"),
            ReadErrorKind::NonFinite {
                at: Location::Line(2),
                ..
            }
        ));
        assert!(matches!(
            err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
            ReadErrorKind::IndexOutOfRange {
                at: Location::Line(4),
                index: 4,
                vertex_count: 3
            }
        ));
        assert!(matches!(
            err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"),
            ReadErrorKind::IndexOutOfRange {
                at: Location::Line(4),
                index: 0,
                ..
            }
        ));
        assert!(matches!(err("v 0 0 0\n"), ReadErrorKind::Empty));
        assert!(matches!(err(""), ReadErrorKind::Empty));
    }

    #[test]
    fn broken_mtl_reference_does_not_matter() {
        let m = read(b"mtllib broken.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(m.triangles.len(), 1);
    }
}
