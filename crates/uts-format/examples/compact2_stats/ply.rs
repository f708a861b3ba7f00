//! Minimal binary little-endian PLY reader (positions and triangles) for
//! the examples `compact2_stats` and `codec_bench`.
use glam::Vec3;
use uts_mesh::Mesh;
pub fn read_ply(path: &str) -> Mesh {
    let bytes = std::fs::read(path).expect("readable PLY");
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("PLY header")
        + 11;
    let head = std::str::from_utf8(&bytes[..end]).expect("ASCII header");
    assert!(
        head.contains("binary_little_endian"),
        "binary little-endian PLY only"
    );
    let count = |el: &str| -> usize {
        head.lines()
            .find_map(|l| l.strip_prefix(&format!("element {el} ")))
            .and_then(|n| n.trim().parse().ok())
            .expect("element count")
    };
    let (nv, nf) = (count("vertex"), count("face"));
    let mut at = end;
    let f = |b: &[u8], o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let positions: Vec<Vec3> = (0..nv)
        .map(|i| {
            let o = at + 12 * i;
            Vec3::new(f(&bytes, o), f(&bytes, o + 4), f(&bytes, o + 8))
        })
        .collect();
    at += 12 * nv;
    let mut triangles = Vec::with_capacity(nf);
    for _ in 0..nf {
        assert_eq!(bytes[at], 3, "triangles only");
        let u = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        triangles.push([u(at + 1), u(at + 5), u(at + 9)]);
        at += 13;
    }
    Mesh::new(positions, triangles)
}
