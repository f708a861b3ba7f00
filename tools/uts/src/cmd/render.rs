//! `uts render`: stream a packed file (or stdin) block by block through the
//! renderer of `uts-render` (method.md §6, §7) and write the shaded frame,
//! optionally depth and normal images and a JSON report. A mesh file is
//! accepted too (snapped to a fine lattice first).

use std::fs::File;
use std::io::{BufReader, BufWriter, Cursor, Read};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};
use uts_format::fast_decode_visit::ReadAt;
use uts_format::{
    BlockReader, IndexedReader, Lattice, LatticeTriangle, MappedFile, StripVisitor, Visited,
};
use uts_render::image_out::{write_depth_png, write_rgb_png};
use uts_render::quantize::quantize_mesh;
use uts_render::shade::{depth_image, normal_image, shade};
use uts_render::{
    compare, Accuracy, BlockBounds, Camera, FaceCulling, Fetched, LatticeBox, Method, NormalCone,
    RenderOptions, RenderStats, Rendered, StreamRenderer, Supersample,
};

use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts render bunny.uts -o bunny.png
  uts pack bunny.ply -o - | uts render - -o bunny.png
  uts render bunny.uts -o b.png --eye 0.3,0.25,0.6 --look-at 0,0.1,0 --fov 30 --supersample 4
  uts render bunny.uts -o b.png --method exact --depth b_depth.png --normals b_n.png --json
  uts render bunny.uts -o b.png --camera view.toml --against-reference --json
  uts render bunny.ply -o b.png                 a mesh file works too (snapped to a lattice)

Conventions: --fov is the vertical field of view in degrees; rays pass through
pixel centres (with even sizes the central rays lie half a sample either side
of the optical axis); eye, look-at and up are in the mesh's own coordinates.
The background is (0, 64, 128): no shaded surface pixel has red 0.
Default camera: looks at the centre of the object's box (for a stream: of the
lattice cube of side l_TS, as the header gives no tighter box before the
blocks) from direction (0.25, 0.2, 1), up +y, at the distance where the box's
bounding sphere fills the vertical field of view.
Camera file (TOML): eye = [x, y, z], look_at = [x, y, z], up = [x, y, z],
fov = 40.0, width = 1024, height = 768, near = 0.001 (all optional but eye and
look_at go together; flags override the file).
--depth: 16-bit PNG, 0 = background, 1..65535 = nearest..farthest sample
distance of the frame (the JSON gives the range in metres).";

/// Renderer method (`--method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// The article's stages 1-4 in integers, Sierpinski subdivision on the fly.
    Paper,
    /// Exact integer edge functions with a top-left rule.
    Exact,
    /// Möller-Trumbore over a BVH (keeps every triangle).
    Reference,
}

/// Face culling (`--culling`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CullingArg {
    /// Skip triangles and blocks facing away (closed surfaces; default).
    Back,
    /// Draw both sides (open meshes, camera inside).
    None,
}

/// Flags of `uts render`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Packed file (`.uts`), `-` for standard input, or a mesh file.
    #[arg(value_name = "IN.uts")]
    pub input: PathBuf,
    /// Output PNG (shaded frame).
    #[arg(short = 'o', long = "output", value_name = "FRAME.png")]
    pub output: PathBuf,
    /// Camera file (TOML); flags given as well override its fields.
    #[arg(long, value_name = "FILE.toml")]
    pub camera: Option<PathBuf>,
    /// Eye (centre of projection), metres, mesh coordinates.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<DVec3>,
    /// Point the optical axis passes through.
    #[arg(long = "look-at", value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<DVec3>,
    /// Up direction [default: 0,1,0].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<DVec3>,
    /// Image width, pixels [default: 1024].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height, pixels [default: 768].
    #[arg(long)]
    pub height: Option<u32>,
    /// Vertical field of view, degrees [default: 40].
    #[arg(long)]
    pub fov: Option<f64>,
    /// Near distance along the optical axis, metres [default: 1e-3 of the eye-target distance].
    #[arg(long, value_name = "METRES")]
    pub near: Option<f64>,
    /// Samples per pixel: 1, 4 or 16.
    #[arg(long, default_value_t = 1, value_parser = parse_supersample)]
    pub supersample: u32,
    /// Method.
    #[arg(long, value_enum, default_value = "paper")]
    pub method: MethodArg,
    /// Face culling.
    #[arg(long, value_enum, default_value = "back")]
    pub culling: CullingArg,
    /// Sierpinski depth cap for `paper` (0 = the article's stages alone).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u8).range(0..=16))]
    pub max_depth: u8,
    /// Also write a 16-bit depth PNG.
    #[arg(long, value_name = "D.png")]
    pub depth: Option<PathBuf>,
    /// Also write a normal PNG ((n + 1) / 2 per channel).
    #[arg(long, value_name = "N.png")]
    pub normals: Option<PathBuf>,
    /// Render the reference too (a second read of the input) and report accuracy.
    #[arg(long)]
    pub against_reference: bool,
    /// Print the report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn parse_supersample(s: &str) -> Result<u32, String> {
    match s.trim() {
        "1" => Ok(1),
        "4" => Ok(4),
        "16" => Ok(16),
        _ => Err(format!("expected 1, 4 or 16 samples per pixel, got `{s}`")),
    }
}

fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| {
            c.trim()
                .parse::<f64>()
                .map_err(|e| format!("`{c}` is not a number: {e}"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 3 || !v.iter().all(|c| c.is_finite()) {
        return Err(format!("expected three finite numbers X,Y,Z, got `{s}`"));
    }
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// The camera file.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    eye: Option<[f64; 3]>,
    look_at: Option<[f64; 3]>,
    up: Option<[f64; 3]>,
    fov: Option<f64>,
    width: Option<u32>,
    height: Option<u32>,
    near: Option<f64>,
}

/// Seconds per stage.
#[derive(Serialize, Default, Clone, Copy)]
struct Seconds {
    /// Reading and decoding blocks (or reading and snapping a mesh); from a
    /// raw file decoded on all threads, thread-seconds summed over threads.
    decode: f64,
    /// Stages 1-4 (or BVH build and trace). From a raw file, where every
    /// thread decodes and draws its own blocks, the draw stage's share of
    /// `frame` (see `stats.draw_thread_s`, `stats.decode_thread_s`).
    draw: f64,
    /// Decoding and drawing together, wall time (a raw file decoded on all
    /// threads; for other inputs decode + draw).
    frame: f64,
    /// BVH build (`reference`).
    bvh_build: f64,
    /// Ray tracing (`reference`).
    trace: f64,
    /// Shading and image writing.
    shade_and_write: f64,
    /// Everything.
    total: f64,
}

#[derive(Serialize)]
struct Report {
    input: String,
    output: String,
    method: &'static str,
    supersample: u32,
    width_px: u32,
    height_px: u32,
    camera: Camera,
    source: &'static str,
    triangles_streamed: u64,
    triangles_drawn: u64,
    blocks: u64,
    blocks_culled: u64,
    blocks_culled_view: u64,
    blocks_culled_facing: u64,
    children: u64,
    capped: u64,
    samples_covered: u64,
    pixels_covered: u64,
    seconds: Seconds,
    triangles_per_second: f64,
    depth_near_m: Option<f64>,
    depth_far_m: Option<f64>,
    frame_buffer_bytes: u64,
    largest_block_triangles: u64,
    stats: RenderStats,
    accuracy: Option<Accuracy>,
}

/// Where triangles come from.
enum Source {
    Packed(Box<BlockReader<Box<dyn Read>>>),
    Mesh(Lattice, Vec<LatticeTriangle>),
}

fn open(input: &Path) -> Result<(Source, f64), CmdError> {
    let t0 = Instant::now();
    let label = input.display();
    let mut r: Box<dyn Read> = if input.as_os_str() == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(BufReader::new(File::open(input).map_err(|e| {
            CmdError::Input(format!("cannot open {label}: {e}"))
        })?))
    };
    let mut magic = [0u8; 4];
    let mut got = 0;
    while got < 4 {
        match r.read(&mut magic[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(CmdError::Input(format!("cannot read {label}: {e}"))),
        }
    }
    let head = magic[..got].to_vec();
    if head == uts_format::header::MAGIC {
        let chained: Box<dyn Read> = Box::new(Cursor::new(head).chain(r));
        let reader =
            BlockReader::open(chained).map_err(|e| CmdError::Input(format!("{label}: {e}")))?;
        return Ok((Source::Packed(Box::new(reader)), t0.elapsed().as_secs_f64()));
    }
    // Not a packed file: read it whole as a mesh.
    let mut bytes = head;
    r.read_to_end(&mut bytes)
        .map_err(|e| CmdError::Input(format!("cannot read {label}: {e}")))?;
    let format = uts_io::Format::from_extension(input).or_else(|| uts_io::Format::sniff(&bytes));
    if format.is_none() && crate::cmd::info_uts::has_uts_extension(input) {
        // Named as a packed file but without its magic (empty, cut short):
        // the packed reader's error says what is wrong.
        if let Err(e) = BlockReader::open(Cursor::new(&bytes)) {
            return Err(CmdError::Input(format!("{label}: {e}")));
        }
    }
    let format = format.ok_or_else(|| {
            CmdError::Input(format!(
                "{label} is neither a packed UTS file (magic UTSF) nor a mesh format uts reads; pack it with `uts pack` or give an OBJ/PLY/STL/glTF file"
            ))
        })?;
    let mesh = uts_io::read_mesh_from(&bytes, format)
        .map_err(|e| CmdError::Input(format!("{label}: {e}")))?;
    // A lattice 2^18 steps across the object: far below a pixel at any
    // distance the object fits the screen from.
    let side = mesh.bounds().largest_side_m();
    let dl = if side > 0.0 {
        side / (1u32 << 18) as f64
    } else {
        1e-6
    };
    let (lattice, tris) =
        quantize_mesh(&mesh, dl).map_err(|e| CmdError::Input(format!("{label}: {e}")))?;
    Ok((Source::Mesh(lattice, tris), t0.elapsed().as_secs_f64()))
}

fn build_camera(a: &Args, centre: DVec3, radius_m: f64) -> Result<Camera, CmdError> {
    let file: CameraFile = match &a.camera {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                CmdError::Input(format!("cannot read camera file {}: {e}", p.display()))
            })?;
            toml::from_str(&text)
                .map_err(|e| CmdError::Input(format!("camera file {}: {e}", p.display())))?
        }
        None => CameraFile::default(),
    };
    let fov = a.fov.or(file.fov).unwrap_or(40.0);
    // Checked before the default eye is placed from it, so that a bad
    // angle is named as such (a NaN would otherwise surface as a NaN eye).
    if !(fov > 0.0 && fov < 180.0) {
        return Err(CmdError::input(uts_render::CameraError::Fov(fov)));
    }
    let eye = a.eye.or(file.eye.map(DVec3::from));
    let look = a.look_at.or(file.look_at.map(DVec3::from));
    let up = a.up.or(file.up.map(DVec3::from)).unwrap_or(DVec3::Y);
    let (eye, look) = match (eye, look) {
        (Some(e), Some(l)) => (e, l),
        (None, None) => {
            // The object's own radius, however small (a 1e-30 m object is
            // framed like a 1 m one; the old floor of 1e-9 m put its eye
            // 1e21 sizes away); a point object gets a nominal one. The
            // floor is now 1e-9 of the centre's coordinates where they are
            // below 1 m (so the eye stays distinct from the centre in f64;
            // 1e-9 m beyond), and never below 1e-150 m, whose square is
            // still a normal f64 (a subnormal distance squares to zero).
            let radius = if radius_m > 0.0 && radius_m.is_finite() {
                radius_m
            } else {
                1e-9
            }
            .max(1e-9 * centre.abs().max_element().min(1.0))
            .max(1e-150);
            let dist = radius / (0.5 * fov.clamp(1.0, 179.0).to_radians()).sin();
            let eye = centre + DVec3::new(0.25, 0.2, 1.0).normalize() * dist;
            if !eye.is_finite() {
                return Err(CmdError::Input(format!(
                    "{}: no default camera for an object of radius {radius_m:e} m centred at {centre:?} \
                     (the eye would not be finite); give --eye and --look-at",
                    a.input.display()
                )));
            }
            (eye, centre)
        }
        (Some(e), None) => (e, centre),
        (None, Some(_)) => {
            return Err(CmdError::Input(
                "--look-at needs --eye (or neither, for the default camera)".into(),
            ))
        }
    };
    let mut cam = Camera::new(
        eye,
        look,
        up,
        fov,
        a.width.or(file.width).unwrap_or(1024),
        a.height.or(file.height).unwrap_or(768),
    );
    cam.near_m = a.near.or(file.near);
    cam.ray_grid(1).map_err(CmdError::input)?;
    Ok(cam)
}

/// The number of blocks when the input can be decoded in parallel (a raw
/// packed file on disk, with an index, for a streaming method); `None`
/// otherwise (standard input, zstd transport, `reference`, a bad index:
/// then the sequential reader runs and reports any error).
fn parallel_blocks(a: &Args, h: &uts_format::Header, opts: RenderOptions) -> Option<usize> {
    if a.input.as_os_str() == "-"
        || opts.method == Method::Reference
        || h.transport != uts_format::Transport::Raw
    {
        return None;
    }
    let f = File::open(&a.input).ok()?;
    let r = IndexedReader::open(BufReader::new(f)).ok()?;
    Some(r.index().len())
}

/// Where the fused paper path reads block records: the shared mapping, or
/// the file by `pread` where it could not be mapped.
enum BlockSource<'a> {
    Mapped(&'a MappedFile),
    File(File),
}

impl ReadAt for BlockSource<'_> {
    fn read_exact_at(&mut self, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
        match self {
            BlockSource::Mapped(m) => m.read_exact_at(buf, offset),
            BlockSource::File(f) => f.read_exact_at(buf, offset),
        }
    }
}

struct Pass {
    rendered: Rendered,
    camera: Camera,
    decode_s: f64,
    largest_block: u64,
    source: &'static str,
}

fn render_pass(
    a: &Args,
    opts: RenderOptions,
    fixed_camera: Option<Camera>,
) -> Result<Pass, CmdError> {
    let (src, mut decode_s) = open(&a.input)?;
    let label = a.input.display();
    match src {
        Source::Packed(mut reader) => {
            let h = reader.header().clone();
            let max = h.max_coordinate_lsb().min(i32::MAX as i64) as i32;
            let scene = LatticeBox {
                min: [0; 3],
                max: [max; 3],
            };
            let o = DVec3::from(h.lattice.origin_m);
            let side = h.l_ts_m;
            let camera = match fixed_camera {
                Some(c) => c,
                None => build_camera(a, o + DVec3::splat(0.5 * side), 0.5 * 3f64.sqrt() * side)?,
            };
            let mut r =
                StreamRenderer::new(&camera, &h.lattice, scene, opts).map_err(CmdError::input)?;
            let mut largest = 0u64;
            if let Some(count) = parallel_blocks(a, &h, opts) {
                // A raw file on disk: every thread decodes its next block
                // through its own index reader and draws it at once.
                let path = a.input.clone();
                let largest_seen = std::sync::atomic::AtomicU64::new(0);
                // The visitor's block records are copied out of one mapping
                // of the file that the threads share (made by the first
                // thread to need it, inside the frame's time), instead of a
                // `pread` per block; a file that cannot be mapped is read
                // by `pread`.
                let mapped = std::sync::OnceLock::new();
                let map = || -> Option<&MappedFile> {
                    mapped
                        .get_or_init(|| File::open(&path).and_then(|f| MappedFile::map(&f)).ok())
                        .as_ref()
                };
                r.render_parallel(
                    count,
                    || {
                        File::open(&path)
                            .map_err(|e| CmdError::Input(format!("cannot open {label}: {e}")))
                            .and_then(|f| {
                                IndexedReader::open(BufReader::new(f))
                                    .map_err(|e| CmdError::Input(format!("{label}: {e}")))
                            })
                            .map(|reader| {
                                // `paper` on a paper-profile file: blocks
                                // decode straight into the renderer's
                                // vertex list, through a second handle
                                // (the index reader stays for blocks the
                                // visitor cannot prove valid: it gives
                                // their triangles or the typed error).
                                let visitor = if opts.method != Method::Paper {
                                    None
                                } else if let Some(m) = map() {
                                    StripVisitor::new(&reader, BlockSource::Mapped(m))
                                } else {
                                    File::open(&path).ok().and_then(|f| {
                                        StripVisitor::new(&reader, BlockSource::File(f))
                                    })
                                };
                                // Blocks are read by exact-size `read`s on
                                // the bare file (no copy through a buffer).
                                (
                                    reader.map_reader(BufReader::into_inner),
                                    uts_format::DecodedBlock::empty(),
                                    visitor,
                                )
                            })
                    },
                    |(reader, b, visitor), i, bufs, keep| {
                        // A block culled by its stored bounds is read and
                        // checksummed but not decoded; any other decodes
                        // into the thread's reused block, then trades
                        // triangle buffers with the renderer's: both keep
                        // their capacity, so a frame allocates per thread,
                        // not per block.
                        let bounds_of =
                            |bbox: &[[i32; 3]; 2], cone: &uts_format::NormalCone| BlockBounds {
                                bbox: LatticeBox {
                                    min: bbox[0],
                                    max: bbox[1],
                                },
                                cone: Some(NormalCone {
                                    axis: cone.axis,
                                    cos_half_angle: cone.cos_half_angle,
                                }),
                            };
                        if let Some(v) = visitor {
                            let s = &mut bufs.strips;
                            let visited = v.block_unless(i as u32, s, |bbox, cone| {
                                !keep(&bounds_of(bbox, cone))
                            });
                            let n = reader.block_triangles(i as u32).unwrap_or(0);
                            let bounds = bounds_of(&s.bbox_lsb, &s.normal_cone);
                            match visited {
                                Visited::Decoded => {
                                    largest_seen.fetch_max(n, std::sync::atomic::Ordering::Relaxed);
                                    return Ok(Fetched::Strips(bounds));
                                }
                                Visited::Culled(n) => {
                                    largest_seen.fetch_max(n, std::sync::atomic::Ordering::Relaxed);
                                    return Ok(Fetched::Culled(bounds, n));
                                }
                                Visited::Fallback => {}
                            }
                        }
                        let decoded = reader
                            .block_into_unless(i as u32, b, |bbox, cone| {
                                !keep(&bounds_of(bbox, cone))
                            })
                            .map_err(|e| CmdError::Input(format!("{label}: {e}")))?;
                        let n = reader.block_triangles(i as u32).unwrap_or(0);
                        largest_seen.fetch_max(n, std::sync::atomic::Ordering::Relaxed);
                        let bounds = bounds_of(&b.bbox_lsb, &b.normal_cone);
                        if !decoded {
                            return Ok(Fetched::Culled(bounds, n));
                        }
                        std::mem::swap(&mut b.triangles, &mut bufs.triangles);
                        Ok(Fetched::Decoded(Some(bounds)))
                    },
                )?;
                let rendered = r.finish();
                decode_s += rendered.stats.decode_thread_s;
                return Ok(Pass {
                    rendered,
                    camera,
                    decode_s,
                    largest_block: largest_seen.into_inner(),
                    source: "packed",
                });
            }
            loop {
                let t0 = Instant::now();
                let next = reader.next();
                decode_s += t0.elapsed().as_secs_f64();
                let Some(block) = next else { break };
                let b = block.map_err(|e| CmdError::Input(format!("{label}: {e}")))?;
                largest = largest.max(b.triangles.len() as u64);
                let bounds = BlockBounds {
                    bbox: LatticeBox {
                        min: b.bbox_lsb[0],
                        max: b.bbox_lsb[1],
                    },
                    cone: Some(NormalCone {
                        axis: b.normal_cone.axis,
                        cos_half_angle: b.normal_cone.cos_half_angle,
                    }),
                };
                r.render_block(&b.triangles, Some(&bounds));
            }
            Ok(Pass {
                rendered: r.finish(),
                camera,
                decode_s,
                largest_block: largest,
                source: "packed",
            })
        }
        Source::Mesh(lattice, tris) => {
            let scene = LatticeBox::around(&tris)
                .ok_or_else(|| CmdError::Input(format!("{label}: the mesh has no triangles")))?;
            let lo = lattice.dequantize(scene.min);
            let hi = lattice.dequantize(scene.max);
            let camera = match fixed_camera {
                Some(c) => c,
                None => build_camera(a, 0.5 * (lo + hi), 0.5 * (hi - lo).length())?,
            };
            let mut r =
                StreamRenderer::new(&camera, &lattice, scene, opts).map_err(CmdError::input)?;
            r.render_block(&tris, None);
            Ok(Pass {
                rendered: r.finish(),
                camera,
                decode_s,
                largest_block: tris.len() as u64,
                source: "mesh",
            })
        }
    }
}

/// Runs `uts render`.
pub fn run(a: Args) -> CmdResult {
    let t_all = Instant::now();
    let method = match a.method {
        MethodArg::Paper => Method::Paper,
        MethodArg::Exact => Method::Exact,
        MethodArg::Reference => Method::Reference,
    };
    let ss = Supersample::from_count(a.supersample)
        .ok_or_else(|| CmdError::Input("--supersample must be 1, 4 or 16".into()))?;
    let opts = RenderOptions::default()
        .with_method(method)
        .with_supersample(ss)
        .with_culling(match a.culling {
            CullingArg::Back => FaceCulling::Back,
            CullingArg::None => FaceCulling::None,
        })
        .with_max_depth(a.max_depth);
    if a.against_reference && a.input.as_os_str() == "-" {
        return Err(CmdError::Input(
            "--against-reference reads the input twice; give a file, not `-`".into(),
        ));
    }
    let pass = render_pass(&a, opts, None)?;
    let accuracy = if a.against_reference {
        let r = render_pass(&a, opts.with_method(Method::Reference), Some(pass.camera))?;
        Some(compare(
            &pass.rendered.frame,
            &r.rendered.frame,
            &pass.rendered.grid,
        ))
    } else {
        None
    };

    let t_shade = Instant::now();
    let Rendered { frame, grid, stats } = &pass.rendered;
    let img = shade(frame, grid);
    let create = |p: &Path| {
        File::create(p)
            .map(BufWriter::new)
            .map_err(|e| CmdError::Input(format!("cannot create {}: {e}", p.display())))
    };
    write_rgb_png(create(&a.output)?, &img).map_err(CmdError::input)?;
    let mut depth_range = (None, None);
    if let Some(p) = &a.depth {
        let d = depth_image(frame);
        depth_range = (Some(d.near_m), Some(d.far_m));
        write_depth_png(create(p)?, &d).map_err(CmdError::input)?;
    }
    if let Some(p) = &a.normals {
        write_rgb_png(create(p)?, &normal_image(frame)).map_err(CmdError::input)?;
    }
    let shade_s = t_shade.elapsed().as_secs_f64();

    let pixels_covered = img.rgb.chunks(3).filter(|p| p[0] != 0).count() as u64;
    let seconds = Seconds {
        decode: pass.decode_s,
        draw: stats.draw_s,
        frame: if stats.frame_s > 0.0 {
            stats.frame_s
        } else {
            pass.decode_s + stats.draw_s
        },
        bvh_build: stats.bvh_build_s,
        trace: stats.trace_s,
        shade_and_write: shade_s,
        total: t_all.elapsed().as_secs_f64(),
    };
    let report = Report {
        input: a.input.display().to_string(),
        output: a.output.display().to_string(),
        method: method.name(),
        supersample: ss.count(),
        width_px: pass.camera.width_px,
        height_px: pass.camera.height_px,
        camera: pass.camera,
        source: pass.source,
        triangles_streamed: stats.triangles_streamed,
        triangles_drawn: stats.counters.triangles,
        blocks: stats.blocks,
        blocks_culled: stats.blocks_culled_view + stats.blocks_culled_facing,
        blocks_culled_view: stats.blocks_culled_view,
        blocks_culled_facing: stats.blocks_culled_facing,
        children: stats.counters.children,
        capped: stats.counters.capped,
        samples_covered: stats.samples_covered,
        pixels_covered,
        seconds,
        triangles_per_second: if stats.draw_s > 0.0 {
            stats.triangles_streamed as f64 / stats.draw_s
        } else {
            0.0
        },
        depth_near_m: depth_range.0,
        depth_far_m: depth_range.1,
        frame_buffer_bytes: grid.ray_count() as u64 * 8,
        largest_block_triangles: pass.largest_block,
        stats: *stats,
        accuracy,
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(CmdError::input)?
        );
    } else {
        println!(
            "{}: {} triangles streamed ({} blocks, {} culled), {} drawn, {} children, {} of {} pixels covered; {} {}x{} ss{} in {:.3} s draw ({:.1} M triangles/s), {:.3} s decode",
            report.output,
            report.triangles_streamed,
            report.blocks,
            report.blocks_culled,
            report.triangles_drawn,
            report.children,
            report.pixels_covered,
            img.width as u64 * img.height as u64,
            report.method,
            img.width,
            img.height,
            report.supersample,
            seconds.draw,
            report.triangles_per_second / 1e6,
            seconds.decode
        );
        if let Some(acc) = &report.accuracy {
            println!(
                "against reference: holes {:.4}% (interior {:.4}%), spills {:.4}%, depth error median {:.2e} of distance, normal error median {:.3} deg, within 0.5 alpha {:.2}%",
                100.0 * acc.hole_share,
                100.0 * acc.interior_hole_share,
                100.0 * acc.spill_share,
                acc.depth_rel_median,
                acc.normal_deg_median,
                100.0 * acc.within_half_alpha_share
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
