//! STL reading, binary and ASCII.
//!
//! Binary: an 80-byte header, a little-endian `u32` triangle count, then
//! 50 bytes a triangle (normal, three corners as `f32`, a 2-byte attribute).
//! ASCII: `solid` / `facet normal` / `outer loop` / `vertex x y z` ... /
//! `endloop` / `endfacet` / `endsolid`, several solids allowed.
//!
//! Which one: a file whose size is exactly `84 + 50 n` for its count `n`
//! is binary; otherwise a file that starts with `solid` and whose first
//! kilobyte is plain text or has the word `facet` is ASCII; anything else is read as binary
//! (binary headers often start with `solid` too, so the keyword alone
//! decides nothing). A binary file shorter than its count promises is
//! [`ReadErrorKind::Truncated`] at the first missing triangle, before any
//! allocation; extra bytes after the last triangle are ignored.
//!
//! Why hand-written: the format is tiny, and the errors must carry the byte
//! offset or line of the bad record, which the STL crates do not give.
//!
//! STL stores every corner separately; corners with bit-identical positions
//! are welded into one vertex ([`uts_mesh::weld_by_position`]), so the
//! result is an indexed mesh whose topology can be measured. The stored
//! facet normals are not kept (they are often missing or wrong, and are
//! per face, not per vertex).

use glam::Vec3;
use uts_mesh::{weld_by_position, Mesh};

use crate::error::{excerpt, Location, ReadErrorKind};

const HEADER_BYTES: usize = 84;
const TRIANGLE_BYTES: usize = 50;

/// Reads an STL file from its bytes.
pub(crate) fn read(bytes: &[u8]) -> Result<Mesh, ReadErrorKind> {
    if bytes.len() >= HEADER_BYTES {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if HEADER_BYTES as u64 + TRIANGLE_BYTES as u64 * n == bytes.len() as u64 {
            return read_binary(bytes);
        }
    }
    if looks_ascii(bytes) {
        read_ascii(bytes)
    } else {
        read_binary(bytes)
    }
}

fn looks_ascii(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(1024)];
    let start = head
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(head.len());
    let textual = head
        .iter()
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace());
    head[start..].starts_with(b"solid") && (textual || head.windows(5).any(|w| w == b"facet"))
}

fn unindexed(corners: Vec<Vec3>) -> Result<Mesh, ReadErrorKind> {
    if corners.is_empty() {
        return Err(ReadErrorKind::Empty);
    }
    let triangles = (0..corners.len() as u32 / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Ok(weld_by_position(&Mesh::new(corners, triangles)).mesh)
}

fn read_binary(bytes: &[u8]) -> Result<Mesh, ReadErrorKind> {
    if bytes.len() < HEADER_BYTES {
        return Err(ReadErrorKind::Truncated {
            at: Location::Byte(0),
            what: "the binary STL header (80 bytes and a triangle count)".into(),
            needed: HEADER_BYTES as u64,
            available: bytes.len() as u64,
        });
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let body = bytes.len() - HEADER_BYTES;
    let complete = body / TRIANGLE_BYTES;
    if complete < n {
        let at = HEADER_BYTES + complete * TRIANGLE_BYTES;
        return Err(ReadErrorKind::Truncated {
            at: Location::Byte(at as u64),
            what: format!("triangle {} of the {n} the header declares", complete + 1),
            needed: ((n - complete) * TRIANGLE_BYTES) as u64,
            available: (bytes.len() - at) as u64,
        });
    }
    let mut corners = Vec::with_capacity(3 * n);
    for t in 0..n {
        let rec = HEADER_BYTES + t * TRIANGLE_BYTES;
        for k in 0..3 {
            let off = rec + 12 + 12 * k;
            let c = |a: usize| {
                let o = off + 4 * a;
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
            };
            let p = Vec3::new(c(0), c(1), c(2));
            if let Some(bad) = p.to_array().into_iter().find(|x| !x.is_finite()) {
                return Err(ReadErrorKind::NonFinite {
                    at: Location::Byte(off as u64),
                    vertex: (3 * t + k) as u64,
                    value: bad as f64,
                });
            }
            corners.push(p);
        }
    }
    unindexed(corners)
}

fn read_ascii(bytes: &[u8]) -> Result<Mesh, ReadErrorKind> {
    let text = String::from_utf8_lossy(bytes);
    let mut corners: Vec<Vec3> = Vec::new();
    let mut face: Vec<Vec3> = Vec::new();
    let mut in_loop = false;
    for (k, l) in text.lines().enumerate() {
        let line = k as u64 + 1;
        let at = Location::Line(line);
        let mut w = l.split_whitespace();
        let syntax = |message: String| ReadErrorKind::Syntax { at, message };
        let numbers = |w: &mut std::str::SplitWhitespace, what: &'static str| {
            let mut v = [0f64; 3];
            for c in &mut v {
                let tok = w
                    .next()
                    .ok_or_else(|| syntax(format!("expected three numbers for {what}")))?;
                *c = tok.parse().map_err(|_| ReadErrorKind::NotANumber {
                    at,
                    token: excerpt(tok),
                    expected: what,
                })?;
            }
            Ok::<_, ReadErrorKind>(v)
        };
        match w.next() {
            None | Some("solid") | Some("endsolid") | Some("endfacet") => {}
            Some("facet") => {
                if w.next() != Some("normal") {
                    return Err(syntax("expected `facet normal nx ny nz`".into()));
                }
                numbers(&mut w, "a facet normal")?;
            }
            Some("outer") => {
                if in_loop {
                    return Err(syntax("`outer loop` inside a loop".into()));
                }
                in_loop = true;
                face.clear();
            }
            Some("vertex") => {
                if !in_loop {
                    return Err(syntax("`vertex` outside `outer loop`".into()));
                }
                let v = numbers(&mut w, "a vertex coordinate")?;
                if let Some(&bad) = v.iter().find(|c| !(**c as f32).is_finite()) {
                    return Err(ReadErrorKind::NonFinite {
                        at,
                        vertex: (corners.len() + face.len()) as u64,
                        value: bad,
                    });
                }
                face.push(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32));
            }
            Some("endloop") => {
                if !in_loop || face.len() < 3 {
                    return Err(syntax(format!(
                        "a facet needs at least 3 vertices, found {}",
                        face.len()
                    )));
                }
                in_loop = false;
                for i in 1..face.len() - 1 {
                    corners.extend([face[0], face[i], face[i + 1]]);
                }
            }
            Some(other) => {
                return Err(syntax(format!(
                    "unknown ASCII STL keyword `{}`",
                    excerpt(other)
                )))
            }
        }
    }
    if in_loop {
        return Err(ReadErrorKind::Syntax {
            at: Location::Line(text.lines().count() as u64),
            message: "the file ends inside a facet's `outer loop`".into(),
        });
    }
    unindexed(corners)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary(tris: &[[Vec3; 3]]) -> Vec<u8> {
        let mut b = b"solid but actually binary".to_vec();
        b.resize(80, 0);
        b.extend((tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend([0u8; 12]);
            for p in t {
                for c in p.to_array() {
                    b.extend(c.to_le_bytes());
                }
            }
            b.extend([0u8; 2]);
        }
        b
    }

    #[test]
    fn binary_with_solid_header_welds_shared_corners() {
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0));
        let m = read(&binary(&[[a, b, c], [b, d, c]])).unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    }

    #[test]
    fn every_binary_truncation_is_an_error() {
        let mut full = binary(&[[Vec3::ZERO, Vec3::X, Vec3::Y]; 2]);
        // (A prefix of only `solid...` text is an empty ASCII STL instead.)
        full[..5].copy_from_slice(b"BINAR");
        for cut in 0..full.len() {
            let e = read(&full[..cut]).unwrap_err();
            assert!(
                matches!(e, ReadErrorKind::Truncated { .. }),
                "cut {cut}: {e:?}"
            );
        }
    }

    #[test]
    fn ascii_reads_and_reports_lines() {
        let ok =
            "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
                  endloop\nendfacet\nendsolid s\n";
        assert_eq!(read(ok.as_bytes()).unwrap().triangles.len(), 1);
        let bad = ok.replace("vertex 1 0 0", "vertex 1 NaN 0");
        assert!(matches!(
            read(bad.as_bytes()),
            Err(ReadErrorKind::NonFinite {
                at: Location::Line(5),
                vertex: 1,
                ..
            })
        ));
        let bad = ok.replace("vertex 1 0 0", "vertex 1 abc 0");
        assert!(matches!(
            read(bad.as_bytes()),
            Err(ReadErrorKind::NotANumber {
                at: Location::Line(5),
                ..
            })
        ));
        assert!(matches!(
            read(b"solid empty\nendsolid empty\n"),
            Err(ReadErrorKind::Empty)
        ));
    }
}
