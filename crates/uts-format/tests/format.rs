//! Integration tests of the packed format: roundtrip exactness, the error
//! bound, crack-free shared vertices, the escape path, random access,
//! determinism, zstd transport, and robustness on corrupt input.

#![allow(clippy::needless_range_loop)]

use std::io::Cursor;

use glam::Vec3;
use proptest::prelude::*;
use uts_format::pack::{measure_decoded_error, pack_mesh, PackOptions};
use uts_format::{BlockReader, FormatError, IndexedReader, LatticeTriangle, Profile};
use uts_mesh::{procedural, Edges, Mesh};

fn pack(mesh: &Mesh, opts: &PackOptions) -> Vec<u8> {
    let (bytes, _, _) = pack_mesh(mesh, opts, Vec::new()).expect("packs");
    bytes
}

fn decode_all(bytes: &[u8]) -> Result<Vec<LatticeTriangle>, FormatError> {
    BlockReader::open(Cursor::new(bytes))?.read_all_triangles()
}

fn meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("icosphere4", procedural::icosphere(4)),
        ("torus", procedural::torus(1.0, 0.3, 64, 24)),
        ("grid", procedural::grid(40, 30, 0.01)),
        ("cube_split", procedural::cube_split_normals()),
    ]
}

fn all_options(lmax: f64) -> Vec<PackOptions> {
    let mut v = Vec::new();
    for p in [Profile::Paper, Profile::Compact, Profile::Compact2] {
        v.push(PackOptions::new(lmax).with_profile(p));
        v.push(PackOptions::new(lmax).with_profile(p).with_zstd(3));
        v.push(
            PackOptions::new(lmax)
                .with_profile(p)
                .with_block_triangles(7)
                .with_m(8.0),
        );
    }
    v
}

#[test]
fn roundtrip_is_the_snapped_mesh_within_half_an_lsb() {
    for (name, m) in meshes() {
        let lmax = uts_format::pack::longest_edge_m(&m);
        for opts in all_options(lmax) {
            let bytes = pack(&m, &opts);
            let reader = BlockReader::open(Cursor::new(&bytes)).unwrap();
            let lattice = reader.header().lattice;
            let tris = reader.read_all_triangles().unwrap();
            let rep = measure_decoded_error(&m, &lattice, &tris)
                .unwrap_or_else(|e| panic!("{name} {opts:?}: {e}"));
            // f32 input: the snapping bound dl/2 plus f32 rounding of the input.
            assert!(
                rep.max_error_lsb <= 0.5 + 1e-3,
                "{name}: {} LSB",
                rep.max_error_lsb
            );
            assert!(
                rep.max_edge_component_lsb as f64 <= opts.m.ceil(),
                "{name}: edge {}",
                rep.max_edge_component_lsb
            );
        }
    }
}

#[test]
fn shared_vertices_decode_bit_identically_so_closed_meshes_stay_closed() {
    for (name, m) in [
        ("icosphere4", procedural::icosphere(4)),
        ("torus", procedural::torus(1.0, 0.3, 64, 24)),
    ] {
        for opts in all_options(uts_format::pack::longest_edge_m(&m)) {
            let tris = decode_all(&pack(&m, &opts)).unwrap();
            // Weld the decoded triangles by exact lattice point: a crack
            // would leave boundary edges.
            let mut pts: Vec<[i32; 3]> = tris.iter().flatten().copied().collect();
            pts.sort_unstable();
            pts.dedup();
            let id = |p: &[i32; 3]| pts.binary_search(p).unwrap() as u32;
            let dm = Mesh::new(
                pts.iter()
                    .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
                    .collect(),
                tris.iter()
                    .map(|t| [id(&t[0]), id(&t[1]), id(&t[2])])
                    .collect(),
            );
            let s = Edges::build(&dm).summary(&dm);
            assert!(s.closed, "{name} {:?}: {s:?}", opts.profile);
            assert_eq!(s.inconsistent_winding_edges, 0, "{name}");
            assert_eq!(s.used_vertices, m.positions.len(), "{name}");
        }
    }
}

#[test]
fn one_long_strip_decodes_exactly_to_its_end() {
    // A 60000-triangle zig-zag strip along x with wobbling y/z: offsets are
    // exact integer differences, so the last vertex is as exact as the first.
    use uts_format::header::{Header, Transport};
    use uts_format::{Encoder, Lattice, LatticeStrip, StripEdge, StripStep};
    for profile in [Profile::Paper, Profile::Compact, Profile::Compact2] {
        let header = Header {
            version: uts_format::header::version_of(profile, Transport::Raw),
            profile,
            transport: Transport::Raw,
            lattice: Lattice {
                origin_m: [0.0; 3],
                dl_m: 1e-3,
            },
            n_vertex: 21,
            paper_offset_bits: if profile == Profile::Paper { 6 } else { 0 },
            max_block_triangles: 65535,
            lmax_m: 0.025,
            m: 25.0,
            l_ts_m: 1000.0,
            view: None,
        };
        let p = |i: i32| {
            [
                10 * (i / 2) + 5 * (i % 2),
                20 * (i % 2) + (i * 7) % 3,
                100 + (i * 13) % 5,
            ]
        };
        let strip = LatticeStrip {
            base: [p(0), p(1), p(2)],
            steps: (3..60002)
                .map(|i| StripStep {
                    edge: if i % 2 == 1 {
                        StripEdge::BC
                    } else {
                        StripEdge::CA
                    },
                    vertex: p(i),
                })
                .collect(),
        };
        let want = strip.triangles();
        let mut enc = Encoder::new(Vec::new(), header, 0).unwrap();
        enc.write_strip(&strip).unwrap();
        let (bytes, summary) = enc.finish().unwrap();
        assert_eq!(summary.totals.escapes, 0);
        let blocks: Vec<_> = BlockReader::open(Cursor::new(&bytes))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(blocks.len(), 1);
        assert_eq!(blocks[0].stats.strips, 1);
        assert_eq!(blocks[0].triangles, want, "{profile:?}");
    }
}

#[test]
fn offsets_that_do_not_fit_take_the_escape_and_stay_exact() {
    // A flat grid with one spike far above it: the spike's offsets and
    // residuals overflow any width that suits the rest of the grid.
    let mut m = procedural::grid(40, 30, 0.01);
    m.positions[500].z = 3.0;
    for p in [Profile::Paper, Profile::Compact, Profile::Compact2] {
        let opts = PackOptions::new(0.0142).with_profile(p);
        let (bytes, header, summary) = pack_mesh(&m, &opts, Vec::new()).unwrap();
        assert!(summary.totals.escapes > 0, "{p:?}: no escape taken");
        let tris = decode_all(&bytes).unwrap();
        let rep = measure_decoded_error(&m, &header.lattice, &tris).unwrap();
        assert!(rep.max_error_lsb <= 0.5 + 1e-3);
    }
}

#[test]
fn packing_is_deterministic() {
    let m = procedural::torus(1.0, 0.25, 50, 20);
    for opts in all_options(0.2) {
        assert_eq!(pack(&m, &opts), pack(&m, &opts));
    }
}

#[test]
fn random_access_gives_the_same_blocks_as_streaming() {
    let m = procedural::icosphere(4);
    let opts = PackOptions::new(uts_format::pack::longest_edge_m(&m)).with_block_triangles(300);
    let bytes = pack(&m, &opts);
    let streamed: Vec<_> = BlockReader::open(Cursor::new(&bytes))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let mut ir = IndexedReader::open(Cursor::new(&bytes)).unwrap();
    assert_eq!(ir.totals().blocks as usize, streamed.len());
    assert_eq!(ir.totals().triangles, m.triangles.len() as u64);
    for i in (0..streamed.len() as u32).rev() {
        assert_eq!(ir.block(i).unwrap(), streamed[i as usize]);
    }
    let z = pack(&m, &opts.clone().with_zstd(3));
    assert!(matches!(
        IndexedReader::open(Cursor::new(&z)),
        Err(FormatError::NoRandomAccess(_))
    ));
}

#[test]
fn reused_blocks_equal_fresh_ones_in_any_order() {
    // `block_into` into one reused block (buffers grown by a larger block,
    // then refilled by smaller ones), through a swapped reader, must give
    // the streamed blocks for every profile.
    let m = procedural::icosphere(4);
    for opts in all_options(0.2) {
        if opts.transport != uts_format::Transport::Raw {
            continue;
        }
        let per_block = opts.max_block_triangles.min(257);
        let bytes = pack(&m, &opts.clone().with_block_triangles(per_block));
        let streamed: Vec<_> = BlockReader::open(Cursor::new(&bytes))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let ir = IndexedReader::open(std::io::BufReader::new(Cursor::new(&bytes))).unwrap();
        let mut ir = ir.map_reader(std::io::BufReader::into_inner);
        let n = streamed.len();
        assert!(n > 3, "{n} blocks");
        let mut b = uts_format::DecodedBlock::empty();
        for k in 0..2 * n {
            let i = (k * 5 + 3) % n;
            ir.block_into(i as u32, &mut b).unwrap();
            assert_eq!(b, streamed[i], "block {i}");
        }
        assert!(ir.block_into(n as u32, &mut b).is_err());
    }
}

#[test]
fn skipped_blocks_are_checked_but_not_decoded() {
    // `block_into_unless`: a kept block equals `block_into`'s; a skipped
    // one gets the decoded block's box and cone and no triangles, after
    // the same checksum test (a flipped payload bit is an error either way).
    let m = procedural::icosphere(4);
    for opts in all_options(0.2) {
        if opts.transport != uts_format::Transport::Raw {
            continue;
        }
        let bytes = pack(&m, &opts.clone().with_block_triangles(257));
        let streamed: Vec<_> = BlockReader::open(Cursor::new(&bytes))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let mut ir = IndexedReader::open(Cursor::new(&bytes)).unwrap();
        let mut b = uts_format::DecodedBlock::empty();
        for (i, want) in streamed.iter().enumerate() {
            let i = i as u32;
            let mut seen = None;
            let kept = ir
                .block_into_unless(i, &mut b, |bb, cone| {
                    seen = Some((*bb, *cone));
                    i % 2 == 0
                })
                .unwrap();
            assert_eq!(seen, Some((want.bbox_lsb, want.normal_cone)));
            assert_eq!(kept, i % 2 == 1);
            assert_eq!(ir.block_triangles(i), Some(want.triangles.len() as u64));
            if kept {
                assert_eq!(&b, want);
            } else {
                assert!(b.triangles.is_empty());
                assert_eq!(
                    (b.index, b.bbox_lsb, b.normal_cone),
                    (i, want.bbox_lsb, want.normal_cone)
                );
            }
        }
        assert_eq!(ir.block_triangles(streamed.len() as u32), None);
        // A flipped bit in the last payload byte of block 1.
        let end = ir
            .index()
            .get(2)
            .map_or(bytes.len() - 64, |e| e.offset as usize);
        let mut bad = bytes.clone();
        bad[end - 1] ^= 0x10;
        let mut ir = IndexedReader::open(Cursor::new(&bad)).unwrap();
        for skip in [true, false] {
            assert!(matches!(
                ir.block_into_unless(1, &mut b, |_, _| skip),
                Err(FormatError::Checksum { .. })
            ));
        }
    }
}

#[test]
fn block_bounds_and_normal_cones_are_conservative() {
    let m = procedural::icosphere(4);
    let bytes = pack(
        &m,
        &PackOptions::new(uts_format::pack::longest_edge_m(&m)).with_block_triangles(64),
    );
    for b in BlockReader::open(Cursor::new(&bytes)).unwrap() {
        let b = b.unwrap();
        assert!(
            !b.normal_cone.is_all(),
            "a 64-triangle patch of a sphere has a cone"
        );
        for t in &b.triangles {
            for v in t {
                for k in 0..3 {
                    assert!(b.bbox_lsb[0][k] <= v[k] && v[k] <= b.bbox_lsb[1][k]);
                }
            }
            if let Some(n) = uts_format::normal_cone::triangle_normal(t) {
                let a = b.normal_cone.axis;
                let d = n[0] * a[0] as f64 + n[1] * a[1] as f64 + n[2] * a[2] as f64;
                assert!(d >= b.normal_cone.cos_half_angle as f64);
            }
        }
    }
}

fn small_file(profile: Profile) -> Vec<u8> {
    let m = procedural::icosphere(1);
    pack(
        &m,
        &PackOptions::new(uts_format::pack::longest_edge_m(&m))
            .with_profile(profile)
            .with_block_triangles(16),
    )
}

#[test]
fn every_truncated_prefix_is_a_typed_error() {
    for p in [Profile::Paper, Profile::Compact, Profile::Compact2] {
        let bytes = small_file(p);
        assert!(decode_all(&bytes).is_ok());
        for n in 0..bytes.len() {
            let e = decode_all(&bytes[..n]).expect_err("a prefix must not decode");
            assert!(
                matches!(e, FormatError::Truncated { .. }),
                "prefix {n}: {e}"
            );
        }
    }
}

#[test]
fn every_single_bit_flip_is_caught() {
    for p in [Profile::Paper, Profile::Compact, Profile::Compact2] {
        let bytes = small_file(p);
        for bit in 0..bytes.len() * 8 {
            let mut c = bytes.clone();
            c[bit / 8] ^= 1 << (bit % 8);
            assert!(
                decode_all(&c).is_err(),
                "{p:?}: flip of bit {bit} (byte {}) decoded",
                bit / 8
            );
        }
    }
}

#[test]
fn errors_name_the_block_and_byte() {
    let bytes = small_file(Profile::Compact);
    let mut c = bytes.clone();
    // Corrupt a payload byte of block 1.
    let ir = IndexedReader::open(Cursor::new(&bytes)).unwrap();
    let at = ir.index()[1].offset as usize + 50;
    c[at] ^= 0x10;
    let e = decode_all(&c).unwrap_err();
    assert_eq!(e.block(), Some(1), "{e}");
    assert_eq!(e.offset(), Some(ir.index()[1].offset), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode_all(&data);
        let _ = IndexedReader::open(Cursor::new(&data)).map(|mut r| { let _ = r.block(0); });
    }

    #[test]
    fn random_edits_of_a_valid_file_never_panic(edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8), cut in any::<usize>()) {
        for p in [Profile::Compact, Profile::Compact2] {
            let original = small_file(p);
            let mut bytes = original.clone();
            for &(i, v) in &edits {
                let n = bytes.len();
                bytes[i % n] = v;
            }
            let n = bytes.len();
            bytes.truncate(n - cut % 16);
            if bytes != original {
                prop_assert!(decode_all(&bytes).is_err());
            }
        }
    }

    #[test]
    fn random_meshes_roundtrip(pts in proptest::collection::vec((-100.0f32..100.0, -100.0f32..100.0, -1.0f32..1.0), 3..40), seed in any::<u64>()) {
        let n = pts.len() as u32;
        let positions: Vec<Vec3> = pts.iter().map(|&(x, y, z)| Vec3::new(x, y, z)).collect();
        let mut s = seed;
        let mut next = || { s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); (s >> 33) as u32 % n };
        let triangles: Vec<[u32; 3]> = (0..n).map(|_| [next(), next(), next()]).collect();
        let m = Mesh::new(positions, triangles);
        for p in [Profile::Paper, Profile::Compact, Profile::Compact2] {
            let opts = PackOptions::new(7.0).with_profile(p).with_block_triangles(5);
            let (bytes, header, _) = pack_mesh(&m, &opts, Vec::new()).unwrap();
            let tris = decode_all(&bytes).unwrap();
            let rep = measure_decoded_error(&m, &header.lattice, &tris).unwrap();
            prop_assert!(rep.max_error_lsb <= 0.5 + 1e-3);
        }
    }
}
