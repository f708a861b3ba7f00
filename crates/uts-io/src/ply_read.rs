//! Stanford PLY reading: ASCII, binary little-endian and big-endian bodies;
//! `vertex` (x y z, optional nx ny nz and s t / u v / texture_u texture_v),
//! `face` lists (any count and index types, polygons triangulated by
//! [`crate::polygon`]) and `tristrips` lists with `-1` restarts (as in
//! Cyberware's `igea.ply`). Other elements and properties are skipped by
//! their declared types.
//!
//! Why hand-written rather than a PLY crate: the errors must name the byte
//! offset (binary) or line (ASCII) of the bad record, allocation must be
//! bounded by what the file can back (every element count in the header is
//! checked against the bytes that follow it before anything is reserved:
//! [`ReadErrorKind::CountExceedsFile`]), and `tristrips` must be decoded; the
//! available crates offer neither the error context nor the bound. The
//! format is small (a text header and fixed-type records), so a reader of a
//! few hundred lines covers all of it.
//!
//! Triangle strips: strip `s0 s1 s2 s3 ...` gives triangles `(s0 s1 s2)`,
//! `(s2 s1 s3)`, `(s2 s3 s4)`, ... (every odd triangle flipped so that all
//! keep the strip's orientation); `-1` ends a strip. Triangles with a
//! repeated index are the strips' stitching, not surface, and are dropped.

use glam::{Vec2, Vec3};
use uts_mesh::Mesh;

use crate::error::{excerpt, Location, ReadErrorKind};
use crate::ply_header::{self, Element, Encoding, Header, PropertyType, Scalar};
use crate::polygon::triangulate_polygon;

/// What a property of the vertex element is used for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum VertexSlot {
    Position(usize),
    Normal(usize),
    Uv(usize),
    Skip,
}

/// What an element is used for.
enum Role {
    Vertex(Vec<VertexSlot>),
    /// Faces; the index of the index-list property.
    Face(usize),
    /// Strips; the index of the index-list property.
    Strips(usize),
    Skip,
}

/// A source of body values: binary or ASCII.
trait Source {
    /// Where the next value starts.
    fn location(&self) -> Location;
    /// Reads a scalar of type `t` as `f64` (exact for every integer type).
    fn scalar(&mut self, t: Scalar, what: &dyn Fn() -> String) -> Result<f64, ReadErrorKind>;
    /// Skips `n` scalars of type `t` that are not used.
    fn skip(&mut self, t: Scalar, n: u64, what: &dyn Fn() -> String) -> Result<(), ReadErrorKind> {
        for _ in 0..n {
            self.scalar(t, what)?;
        }
        Ok(())
    }
}

struct Binary<'a> {
    bytes: &'a [u8],
    /// Position in `bytes` (the whole file).
    pos: usize,
    big_endian: bool,
}

impl Binary<'_> {
    fn take(&mut self, n: u64, what: &dyn Fn() -> String) -> Result<&[u8], ReadErrorKind> {
        let available = (self.bytes.len() - self.pos) as u64;
        if n > available {
            return Err(ReadErrorKind::Truncated {
                at: Location::Byte(self.pos as u64),
                what: what(),
                needed: n,
                available,
            });
        }
        let s = &self.bytes[self.pos..self.pos + n as usize];
        self.pos += n as usize;
        Ok(s)
    }
}

impl Source for Binary<'_> {
    fn location(&self) -> Location {
        Location::Byte(self.pos as u64)
    }

    fn scalar(&mut self, t: Scalar, what: &dyn Fn() -> String) -> Result<f64, ReadErrorKind> {
        let be = self.big_endian;
        let s = self.take(t.size(), what)?;
        macro_rules! num {
            ($ty:ty, $n:literal) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(s);
                if be {
                    <$ty>::from_be_bytes(a) as f64
                } else {
                    <$ty>::from_le_bytes(a) as f64
                }
            }};
        }
        Ok(match t {
            Scalar::I8 => s[0] as i8 as f64,
            Scalar::U8 => s[0] as f64,
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        })
    }

    fn skip(&mut self, t: Scalar, n: u64, what: &dyn Fn() -> String) -> Result<(), ReadErrorKind> {
        let bytes = n.saturating_mul(t.size());
        self.take(bytes, what).map(|_| ())
    }
}

struct Ascii<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: u64,
}

impl<'a> Ascii<'a> {
    fn token(&mut self, what: &dyn Fn() -> String) -> Result<&'a str, ReadErrorKind> {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            if self.bytes[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(ReadErrorKind::Syntax {
                at: Location::Line(self.line),
                message: format!("the file ends before {}", what()),
            });
        }
        let bytes: &'a [u8] = self.bytes;
        std::str::from_utf8(&bytes[start..self.pos]).map_err(|_| ReadErrorKind::Syntax {
            at: Location::Line(self.line),
            message: format!("non-text bytes where {} should be", what()),
        })
    }
}

impl Source for Ascii<'_> {
    fn location(&self) -> Location {
        // The next token's line: skip to it without consuming.
        let mut line = self.line;
        for &b in &self.bytes[self.pos..] {
            if b == b'\n' {
                line += 1;
            } else if !b.is_ascii_whitespace() {
                break;
            }
        }
        Location::Line(line)
    }

    fn scalar(&mut self, t: Scalar, what: &dyn Fn() -> String) -> Result<f64, ReadErrorKind> {
        let tok = self.token(what)?;
        // `float` parses straight to f32 (no double rounding through f64).
        let parsed = if t == Scalar::F32 {
            tok.parse::<f32>().ok().map(f64::from)
        } else if t.is_float() {
            tok.parse::<f64>().ok()
        } else {
            tok.parse::<i64>().ok().map(|v| v as f64)
        };
        let expected = if t.is_float() {
            "a floating-point value"
        } else {
            "an integer value"
        };
        let line = self.line;
        let v = parsed.ok_or_else(|| ReadErrorKind::NotANumber {
            at: Location::Line(line),
            token: excerpt(tok),
            expected,
        })?;
        if !t.is_float() && !in_range(t, v) {
            return Err(ReadErrorKind::Syntax {
                at: Location::Line(line),
                message: format!("{v} does not fit the declared type {t:?} of {}", what()),
            });
        }
        Ok(v)
    }
}

fn in_range(t: Scalar, v: f64) -> bool {
    let (lo, hi) = match t {
        Scalar::I8 => (i8::MIN as f64, i8::MAX as f64),
        Scalar::U8 => (0.0, u8::MAX as f64),
        Scalar::I16 => (i16::MIN as f64, i16::MAX as f64),
        Scalar::U16 => (0.0, u16::MAX as f64),
        Scalar::I32 => (i32::MIN as f64, i32::MAX as f64),
        Scalar::U32 => (0.0, u32::MAX as f64),
        Scalar::F32 | Scalar::F64 => return true,
    };
    (lo..=hi).contains(&v)
}

/// Reads a PLY file from its bytes.
pub(crate) fn read(bytes: &[u8]) -> Result<Mesh, ReadErrorKind> {
    let header = ply_header::parse(bytes)?;
    check_counts(&header, bytes.len() as u64)?;
    let start = header.body_offset as usize;
    match header.encoding {
        Encoding::Ascii => read_body(
            &header,
            Ascii {
                bytes,
                pos: start,
                line: header.lines + 1,
            },
        ),
        e => read_body(
            &header,
            Binary {
                bytes,
                pos: start,
                big_endian: e == Encoding::BinaryBigEndian,
            },
        ),
    }
}

/// Refuses headers whose counts the body cannot hold, before allocating.
fn check_counts(h: &Header, file_len: u64) -> Result<(), ReadErrorKind> {
    let available = file_len - h.body_offset;
    let mut need = 0u64;
    for e in &h.elements {
        let item = e.min_item_bytes(h.encoding);
        let bytes = e.count.checked_mul(item).and_then(|b| need.checked_add(b));
        // An ASCII body may omit the final separator.
        let slack = u64::from(h.encoding == Encoding::Ascii);
        match bytes {
            Some(b) if b <= available + slack => need = b,
            _ => {
                return Err(ReadErrorKind::CountExceedsFile {
                    at: Location::Line(e.line),
                    what: format!("`{}` elements", excerpt(&e.name)),
                    count: e.count,
                    min_bytes: e.count.saturating_mul(item),
                    available,
                })
            }
        }
    }
    Ok(())
}

fn index_list(e: &Element) -> Result<usize, ReadErrorKind> {
    let (k, p) = e
        .property("vertex_indices")
        .or_else(|| e.property("vertex_index"))
        .ok_or_else(|| ReadErrorKind::UnsupportedPly {
            at: Location::Line(e.line),
            message: format!(
                "element `{}` has no `vertex_indices` list property",
                excerpt(&e.name)
            ),
        })?;
    match p.ty {
        PropertyType::List { item, .. } if !item.is_float() => Ok(k),
        _ => Err(ReadErrorKind::UnsupportedPly {
            at: Location::Line(p.line),
            message: format!("`{}` must be a list of integers", p.name),
        }),
    }
}

fn roles(h: &Header) -> Result<(Vec<Role>, u64), ReadErrorKind> {
    let mut vertex_count = None;
    let mut roles = Vec::with_capacity(h.elements.len());
    for e in &h.elements {
        let role = match e.name.as_str() {
            "vertex" if vertex_count.is_none() => {
                vertex_count = Some(e.count);
                let mut slots = Vec::with_capacity(e.properties.len());
                let mut seen = [false; 3];
                for p in &e.properties {
                    let slot = match p.name.as_str() {
                        "x" => VertexSlot::Position(0),
                        "y" => VertexSlot::Position(1),
                        "z" => VertexSlot::Position(2),
                        "nx" => VertexSlot::Normal(0),
                        "ny" => VertexSlot::Normal(1),
                        "nz" => VertexSlot::Normal(2),
                        "s" | "u" | "texture_u" | "texture_s" => VertexSlot::Uv(0),
                        "t" | "v" | "texture_v" | "texture_t" => VertexSlot::Uv(1),
                        _ => VertexSlot::Skip,
                    };
                    if slot != VertexSlot::Skip {
                        if let PropertyType::List { .. } = p.ty {
                            return Err(ReadErrorKind::UnsupportedPly {
                                at: Location::Line(p.line),
                                message: format!("vertex property `{}` must be a scalar", p.name),
                            });
                        }
                    }
                    if let VertexSlot::Position(a) = slot {
                        seen[a] = true;
                    }
                    slots.push(slot);
                }
                if seen != [true; 3] {
                    return Err(ReadErrorKind::UnsupportedPly {
                        at: Location::Line(e.line),
                        message: "the `vertex` element needs properties x, y and z".into(),
                    });
                }
                Role::Vertex(slots)
            }
            "face" => Role::Face(index_list(e)?),
            "tristrips" => Role::Strips(index_list(e)?),
            _ => Role::Skip,
        };
        roles.push(role);
    }
    let n = vertex_count.ok_or_else(|| ReadErrorKind::UnsupportedPly {
        at: Location::Whole,
        message: "the header declares no `vertex` element".into(),
    })?;
    Ok((roles, n))
}

fn read_body(h: &Header, mut src: impl Source) -> Result<Mesh, ReadErrorKind> {
    let (roles, vertex_count) = roles(h)?;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut uvs: Vec<Vec2> = Vec::new();
    // Polygons with more than three corners, flattened, triangulated once
    // all positions are known.
    let mut polygons: Vec<u32> = Vec::new();
    let mut polygon_starts: Vec<usize> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut list: Vec<u32> = Vec::new();
    for (e, role) in h.elements.iter().zip(&roles) {
        if let Role::Vertex(slots) = role {
            let has_n = slots.iter().any(|s| matches!(s, VertexSlot::Normal(_)));
            let has_t = slots.iter().any(|s| matches!(s, VertexSlot::Uv(_)));
            // The count was checked against the file size.
            positions.reserve(e.count as usize);
            for i in 0..e.count {
                let at = src.location();
                let mut v = [0f64; 8];
                for (p, slot) in e.properties.iter().zip(slots) {
                    let what = || format!("property `{}` of vertex {i}", p.name);
                    let x = read_property(&mut src, p.ty, &what)?;
                    match (slot, x) {
                        (VertexSlot::Position(a), Some(x)) => v[*a] = x,
                        (VertexSlot::Normal(a), Some(x)) => v[3 + a] = x,
                        (VertexSlot::Uv(a), Some(x)) => v[6 + a] = x,
                        _ => {}
                    }
                }
                if let Some(bad) = v[..3].iter().find(|c| !(**c as f32).is_finite()) {
                    return Err(ReadErrorKind::NonFinite {
                        at,
                        vertex: i,
                        value: *bad,
                    });
                }
                if v[3..].iter().any(|c| !(*c as f32).is_finite()) {
                    return Err(ReadErrorKind::Syntax {
                        at,
                        message: format!(
                            "vertex {i} has a non-finite normal or texture coordinate"
                        ),
                    });
                }
                positions.push(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32));
                if has_n {
                    normals.push(Vec3::new(v[3] as f32, v[4] as f32, v[5] as f32));
                }
                if has_t {
                    uvs.push(Vec2::new(v[6] as f32, v[7] as f32));
                }
            }
            continue;
        }
        if e.properties.is_empty() {
            // Takes no bytes: nothing to read, however large the count.
            continue;
        }
        for i in 0..e.count {
            let at = src.location();
            for (k, p) in e.properties.iter().enumerate() {
                let what = || format!("property `{}` of {} {i}", p.name, e.name);
                let wanted = match role {
                    Role::Face(l) | Role::Strips(l) => *l == k,
                    _ => false,
                };
                let PropertyType::List { count, item } = p.ty else {
                    read_property(&mut src, p.ty, &what)?;
                    continue;
                };
                let n = src.scalar(count, &what)?;
                if n < 0.0 {
                    return Err(ReadErrorKind::Syntax {
                        at,
                        message: format!("{} has a negative list length {n}", what()),
                    });
                }
                let n = n as u64;
                if !wanted {
                    src.skip(item, n, &what)?;
                    continue;
                }
                list.clear();
                let strips = matches!(role, Role::Strips(_));
                for _ in 0..n {
                    let x = src.scalar(item, &what)?;
                    if strips && x == -1.0 {
                        list.push(u32::MAX);
                    } else if x < 0.0 || x >= vertex_count as f64 {
                        return Err(ReadErrorKind::IndexOutOfRange {
                            at,
                            index: x as i64,
                            vertex_count,
                        });
                    } else {
                        list.push(x as u32);
                    }
                }
                if strips {
                    decode_strips(&list, &mut triangles);
                } else if list.len() == 3 {
                    triangles.push([list[0], list[1], list[2]]);
                } else if list.len() > 3 {
                    polygon_starts.push(polygons.len());
                    polygons.extend_from_slice(&list);
                }
            }
        }
    }
    polygon_starts.push(polygons.len());
    for w in polygon_starts.windows(2) {
        triangulate_polygon(&positions, &polygons[w[0]..w[1]], &mut triangles);
    }
    if triangles.is_empty() {
        return Err(ReadErrorKind::Empty);
    }
    let n = positions.len();
    Ok(Mesh {
        positions,
        normals: (normals.len() == n).then_some(normals),
        uvs: (uvs.len() == n).then_some(uvs),
        triangles,
    })
}

/// Reads one property; scalar value, or `None` for a (skipped) list.
fn read_property(
    src: &mut impl Source,
    ty: PropertyType,
    what: &dyn Fn() -> String,
) -> Result<Option<f64>, ReadErrorKind> {
    match ty {
        PropertyType::Scalar(t) => src.scalar(t, what).map(Some),
        PropertyType::List { count, item } => {
            let n = src.scalar(count, what)?;
            src.skip(item, n.max(0.0) as u64, what)?;
            Ok(None)
        }
    }
}

/// Decodes strips separated by `u32::MAX` (the file's `-1`).
fn decode_strips(list: &[u32], out: &mut Vec<[u32; 3]>) {
    for strip in list.split(|&i| i == u32::MAX) {
        for (k, w) in strip.windows(3).enumerate() {
            let t = if k % 2 == 0 {
                [w[0], w[1], w[2]]
            } else {
                [w[1], w[0], w[2]]
            };
            if t[0] != t[1] && t[1] != t[2] && t[2] != t[0] {
                out.push(t);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary_triangle(be: bool) -> Vec<u8> {
        let fmt = if be { "big" } else { "little" };
        let mut b = format!(
            "ply\nformat binary_{fmt}_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\n\
             property list uchar float texcoord\nend_header\n"
        )
        .into_bytes();
        for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in p {
                b.extend(if be { c.to_be_bytes() } else { c.to_le_bytes() });
            }
            b.push(200);
        }
        b.push(3);
        for i in [0i32, 1, 2] {
            b.extend(if be { i.to_be_bytes() } else { i.to_le_bytes() });
        }
        b.push(2);
        b.extend([0u8; 8]);
        b
    }

    #[test]
    fn binary_both_endians_with_skipped_properties() {
        for be in [false, true] {
            let m = read(&binary_triangle(be)).unwrap();
            assert_eq!(m.positions[1], Vec3::X);
            assert_eq!(m.triangles, vec![[0, 1, 2]]);
        }
    }

    #[test]
    fn every_truncation_is_an_error_with_offset() {
        let full = binary_triangle(false);
        let header_len = full.len() - (3 * 13 + 13 + 9);
        for cut in header_len..full.len() {
            match read(&full[..cut]) {
                Err(ReadErrorKind::Truncated {
                    at: Location::Byte(b),
                    ..
                }) => {
                    assert!(b as usize <= cut)
                }
                Err(ReadErrorKind::CountExceedsFile { .. }) => {}
                other => panic!("cut {cut}: {other:?}"),
            }
        }
    }

    #[test]
    fn ascii_quad_and_strips() {
        let m = read(
            b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
              element face 1\nproperty list uchar uint vertex_indices\nend_header\n\
              0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
        )
        .unwrap();
        assert_eq!(m.triangles.len(), 2);
        let mut out = Vec::new();
        decode_strips(&[0, 1, 2, 3, u32::MAX, 4, 5, 6, 6, 7], &mut out);
        assert_eq!(out, vec![[0, 1, 2], [2, 1, 3], [4, 5, 6]]);
    }

    #[test]
    fn non_convex_polygon_face_is_triangulated_inside() {
        let m = read(
            b"ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n\
              element face 1\nproperty list uchar uint vertex_indices\nend_header\n\
              2 1 0\n1 1 0\n1 2 0\n0 2 0\n0 0 0\n2 0 0\n6 0 1 2 3 4 5\n",
        )
        .unwrap();
        assert_eq!(m.triangles.len(), 4);
        assert!((m.area_m2() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn element_without_properties_is_skipped_at_once() {
        let b = b"ply\nformat binary_little_endian 1.0\nelement nothing 18446744073709551615\n\
                  element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                  element face 1\nproperty list uchar uchar vertex_indices\nend_header\n";
        let mut b = b.to_vec();
        for c in [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            b.extend(c.to_le_bytes());
        }
        b.extend([3, 0, 1, 2]);
        assert_eq!(read(&b).unwrap().triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn huge_count_is_refused_before_allocating() {
        let b = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n\
                  property float y\nproperty float z\nend_header\n0123456789";
        assert!(matches!(
            read(b),
            Err(ReadErrorKind::CountExceedsFile {
                at: Location::Line(3),
                count: 1_000_000_000_000,
                ..
            })
        ));
    }

    #[test]
    fn ascii_errors_name_lines() {
        let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let e = read(format!("{head}0 0 0\n1 zz 0\n0 1 0\n3 0 1 2\n").as_bytes()).unwrap_err();
        assert!(
            matches!(
                e,
                ReadErrorKind::NotANumber {
                    at: Location::Line(11),
                    ..
                }
            ),
            "{e:?}"
        );
        let e = read(format!("{head}0 0 0\n1 0 0\n0 inf 0\n3 0 1 2\n").as_bytes()).unwrap_err();
        assert!(
            matches!(
                e,
                ReadErrorKind::NonFinite {
                    at: Location::Line(12),
                    vertex: 2,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = read(format!("{head}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").as_bytes()).unwrap_err();
        assert!(
            matches!(
                e,
                ReadErrorKind::IndexOutOfRange {
                    at: Location::Line(13),
                    index: 3,
                    ..
                }
            ),
            "{e:?}"
        );
    }
}
