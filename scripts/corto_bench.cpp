// Corto (Ponchio, cnr-isti-vclab/corto) on a uts mesh: encode positions +
// indices, decode REPS times on this thread's CPU clock, check the result.
// Our harness only; Corto's library is not part of this repository and is
// compiled from a checkout given at build time:
//
//   g++ -O3 -march=native -std=c++14 -I"$CORTO_SRC/include/corto" -o /tmp/corto/corto_bench
//       scripts/corto_bench.cpp "$CORTO_SRC"/src/{bitstream,cstream,tunstall,encoder,decoder,normal_attribute,color_attribute}.cpp
//   (one command line)
//
// Usage:
//   corto_bench MESH.ply --q STEP_M [--round] [--chunk TRIANGLES] [--reps N]
//
// MESH.ply: binary little-endian PLY with `float x y z` vertices (no other
// vertex property) and `list uchar int|uint` triangle faces, what
// `uts subdivide` writes.
// --q: Corto's position quantization step in metres (its `vertex_q`,
//   passed to Encoder::addPositions). Corto quantizes by truncation toward
//   zero (`(int)(x / q)`, GenericAttr::quantize), so its per-axis error is
//   below q, not q/2.
// --round: encode relative to the bounding box's minimum (Corto's origin
//   argument `o`, so every coordinate is >= 0 and the truncation is a
//   floor) and put each decoded vertex in the middle of its cell: the
//   decoder does not know `o`, so the harness adds o + q/2 to every decoded
//   vertex, inside the timed region. The error is then <= q/2, as a
//   rounding quantizer's.
// --chunk T: cut the triangles (in file order) into runs of T, each with
//   its own vertices, encoded as its own Corto stream (as Nexus stores a
//   patch); decode times then cover all the chunks. Default: one stream.
// Prints one JSON line: bytes, bits per triangle, encode seconds (wall),
// decode on-CPU seconds best / median of REPS (CLOCK_THREAD_CPUTIME_ID; the
// Decoder's construction, header parse and decode() into preallocated
// output arrays, plus the --round shift), M triangles per on-CPU second
// (from the best), the max per-axis error in metres and the triangle check.
//
// The check: Corto renumbers vertices (in traversal order) and may rotate a
// triangle's corners, so the comparison is made in Corto's quantized space:
// each input vertex's cell is computed as Corto's encoder does, each decoded
// vertex's from its position. max_error_m: for each decoded vertex, the
// largest per-axis distance to an input vertex of its cell (exact: all input
// vertices of a cell decode to its one position). triangles_matched: decoded
// triangles whose three cells, rotated to the smallest of the three
// rotations (orientation kept), are those of an input triangle (as a multiset);
// vertices_unmatched: decoded vertices whose cell holds no input vertex.

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "corto.h"

namespace {

struct Mesh {
  std::vector<float> xyz;       // 3 per vertex
  std::vector<uint32_t> index;  // 3 per triangle
};

[[noreturn]] void die(const std::string &msg) {
  std::fprintf(stderr, "corto_bench: %s\n", msg.c_str());
  std::exit(2);
}

Mesh read_ply(const char *path) {
  FILE *f = std::fopen(path, "rb");
  if (!f) die(std::string("cannot open ") + path + ": " + std::strerror(errno));
  std::vector<char> data;
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) data.insert(data.end(), buf, buf + n);
  std::fclose(f);
  const std::string marker = "end_header\n";
  auto it = std::search(data.begin(), data.end(), marker.begin(), marker.end());
  if (it == data.end()) die("no end_header");
  const std::string head(data.begin(), it);
  const size_t body = (it - data.begin()) + marker.size();
  if (head.find("format binary_little_endian 1.0") == std::string::npos) die("not binary little-endian");
  long nv = -1, nf = -1;
  int vprops = 0;
  bool in_vertex = false, in_face = false, face_ok = false;
  size_t pos = 0;
  while (pos < head.size()) {
    size_t end = head.find('\n', pos);
    if (end == std::string::npos) end = head.size();
    const std::string line = head.substr(pos, end - pos);
    pos = end + 1;
    if (line.rfind("element vertex ", 0) == 0) {
      nv = std::atol(line.c_str() + 15);
      in_vertex = true;
      in_face = false;
    } else if (line.rfind("element face ", 0) == 0) {
      nf = std::atol(line.c_str() + 13);
      in_vertex = false;
      in_face = true;
    } else if (line.rfind("element ", 0) == 0) {
      in_vertex = in_face = false;
    } else if (line.rfind("property ", 0) == 0) {
      if (in_vertex) {
        const char *want[3] = {"property float x", "property float y", "property float z"};
        if (vprops >= 3 || line != want[vprops]) die("vertex properties must be exactly float x y z");
        vprops++;
      } else if (in_face) {
        if (line == "property list uchar uint vertex_indices" || line == "property list uchar int vertex_indices" ||
            line == "property list uchar uint vertex_index" || line == "property list uchar int vertex_index")
          face_ok = true;
        else
          die("face property must be list uchar int|uint");
      }
    }
  }
  if (nv < 0 || nf < 0 || vprops != 3 || !face_ok) die("unsupported header");
  const size_t need = body + size_t(nv) * 12 + size_t(nf) * 13;
  if (data.size() < need) die("file shorter than its header says");
  Mesh m;
  m.xyz.resize(size_t(nv) * 3);
  std::memcpy(m.xyz.data(), data.data() + body, size_t(nv) * 12);
  m.index.resize(size_t(nf) * 3);
  const char *p = data.data() + body + size_t(nv) * 12;
  for (long i = 0; i < nf; i++, p += 13) {
    if (uint8_t(p[0]) != 3) die("a face is not a triangle");
    std::memcpy(&m.index[size_t(i) * 3], p + 1, 12);
    for (int k = 0; k < 3; k++)
      if (m.index[size_t(i) * 3 + k] >= uint32_t(nv)) die("index out of range");
  }
  return m;
}

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

double wall_s() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  // 21 bits a coordinate (offset so that negative cells map too).
  const int64_t o = 1 << 20;
  return (uint64_t(x + o) & 0x1fffff) | ((uint64_t(y + o) & 0x1fffff) << 21) | ((uint64_t(z + o) & 0x1fffff) << 42);
}

struct Tri {
  uint64_t a, b, c;
  bool operator==(const Tri &t) const { return a == t.a && b == t.b && c == t.c; }
};
struct TriHash {
  size_t operator()(const Tri &t) const {
    uint64_t h = t.a * 0x9E3779B97F4A7C15ull;
    h ^= (t.b + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2));
    h ^= (t.c + 0x85EBCA77C2B2AE63ull + (h << 6) + (h >> 2));
    return size_t(h);
  }
};
// The lexicographically smallest of the three rotations (so that a
// triangle with two corners in one cell still has one canonical form).
Tri canon(uint64_t a, uint64_t b, uint64_t c) {
  const Tri r[3] = {{a, b, c}, {b, c, a}, {c, a, b}};
  const Tri *best = &r[0];
  for (int k = 1; k < 3; k++)
    if (std::tie(r[k].a, r[k].b, r[k].c) < std::tie(best->a, best->b, best->c)) best = &r[k];
  return *best;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 2) die("usage: corto_bench MESH.ply --q STEP_M [--round] [--chunk TRIANGLES] [--reps N]");
  const char *path = argv[1];
  double q = 0;
  bool round = false;
  int reps = 5;
  uint32_t chunk_tris = 0;
  for (int i = 2; i < argc; i++) {
    std::string a = argv[i];
    if (a == "--q" && i + 1 < argc)
      q = std::atof(argv[++i]);
    else if (a == "--round")
      round = true;
    else if (a == "--chunk" && i + 1 < argc)
      chunk_tris = uint32_t(std::max(0, std::atoi(argv[++i])));
    else if (a == "--reps" && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else
      die("unknown argument " + a);
  }
  if (!(q > 0)) die("--q STEP_M (> 0) is required");

  const Mesh mesh = read_ply(path);
  const uint32_t nv = uint32_t(mesh.xyz.size() / 3), nf = uint32_t(mesh.index.size() / 3);

  // --round: encode relative to the bounding box's minimum (every
  // coordinate >= 0, so truncation is a floor) and decode to the middle of
  // each cell: shift = o + q/2.
  crt::Point3f origin(0.0f);
  double shift[3] = {0, 0, 0};
  if (round) {
    crt::Point3f lo(mesh.xyz[0], mesh.xyz[1], mesh.xyz[2]);
    for (uint32_t i = 0; i < nv; i++) lo.setMin(crt::Point3f(mesh.xyz[i * 3], mesh.xyz[i * 3 + 1], mesh.xyz[i * 3 + 2]));
    origin = lo;
    for (int k = 0; k < 3; k++) shift[k] = double(lo[k]) + q / 2;
  }

  // Chunks: --chunk T cuts the triangle list (in file order) into runs of T
  // triangles, each with its own vertices (first-use order; a vertex shared
  // by two chunks is stored in both), encoded as its own Corto stream, as a
  // Nexus patch is. Without --chunk: one stream for the whole mesh.
  struct Chunk {
    std::vector<float> xyz;
    std::vector<uint32_t> index;
    std::vector<uint32_t> packed;  // the decoder wants 4-byte aligned input
    size_t bytes = 0;
    uint32_t nvert = 0, nface = 0;  // as encoded
    size_t vbase = 0, tbase = 0;    // offsets in the output arrays
  };
  std::vector<Chunk> chunks;
  const uint32_t per = chunk_tris ? chunk_tris : nf;
  {
    std::vector<uint32_t> local(nv, UINT32_MAX);
    for (uint32_t t0 = 0; t0 < nf; t0 += per) {
      const uint32_t t1 = std::min(nf, t0 + per);
      Chunk c;
      std::vector<uint32_t> used;
      for (uint32_t k = t0 * 3; k < t1 * 3; k++) {
        const uint32_t v = mesh.index[k];
        if (local[v] == UINT32_MAX) {
          local[v] = uint32_t(used.size());
          used.push_back(v);
          c.xyz.insert(c.xyz.end(), &mesh.xyz[v * 3], &mesh.xyz[v * 3] + 3);
        }
        c.index.push_back(local[v]);
      }
      for (uint32_t v : used) local[v] = UINT32_MAX;
      chunks.push_back(std::move(c));
    }
  }

  // Encode: positions + indices only, Tunstall entropy (Corto's default).
  const double te = wall_s();
  size_t total_bytes = 0, out_nvert = 0, out_nface = 0;
  for (Chunk &c : chunks) {
    crt::Encoder enc(uint32_t(c.xyz.size() / 3), uint32_t(c.index.size() / 3), crt::Stream::TUNSTALL);
    if (!enc.addPositions(c.xyz.data(), c.index.data(), float(q), origin)) die("addPositions failed");
    enc.encode();
    c.bytes = enc.stream.size();
    c.packed.resize((c.bytes + 3) / 4);
    std::memcpy(c.packed.data(), enc.stream.data(), c.bytes);
    c.nvert = enc.nvert;
    c.nface = enc.nface;
    c.vbase = out_nvert;
    c.tbase = out_nface;
    out_nvert += c.nvert;
    out_nface += c.nface;
    total_bytes += c.bytes;
  }
  const double encode_s = wall_s() - te;

  // Decode every chunk into its place in one output array (preallocated,
  // reused across repetitions; indices stay chunk-local).
  std::vector<float> out_xyz(out_nvert * 3);
  std::vector<uint32_t> out_index(out_nface * 3);
  std::vector<double> cpu(reps), wall(reps);
  for (int r = 0; r < reps; r++) {
    const double w0 = wall_s(), c0 = thread_cpu_s();
    for (const Chunk &c : chunks) {
      crt::Decoder dec(int(c.bytes), reinterpret_cast<const uchar *>(c.packed.data()));
      if (dec.nvert != c.nvert || dec.nface != c.nface) die("decoded counts differ from encoded");
      float *xyz = out_xyz.data() + c.vbase * 3;
      dec.setPositions(xyz);
      dec.setIndex(out_index.data() + c.tbase * 3);
      dec.decode();
      if (round) {
        const float ox = float(shift[0]), oy = float(shift[1]), oz = float(shift[2]);
        float *p = xyz;
        for (uint32_t i = 0; i < c.nvert; i++, p += 3) {
          p[0] += ox;
          p[1] += oy;
          p[2] += oz;
        }
      }
    }
    cpu[r] = thread_cpu_s() - c0;
    wall[r] = wall_s() - w0;
  }
  const uint32_t dec_nvert = uint32_t(out_nvert), dec_nface = uint32_t(out_nface);
  // Chunk-local indices to global ones, for the check.
  for (const Chunk &c : chunks)
    for (size_t k = c.tbase * 3; k < (c.tbase + c.nface) * 3; k++) out_index[k] += uint32_t(c.vbase);
  std::vector<double> sorted = cpu;
  std::sort(sorted.begin(), sorted.end());
  const double cpu_best = sorted.front();
  const double cpu_median = reps % 2 ? sorted[reps / 2] : 0.5 * (sorted[reps / 2 - 1] + sorted[reps / 2]);
  const double wall_best = *std::min_element(wall.begin(), wall.end());

  // Check, in Corto's quantized space. Each input vertex's cell is
  // computed as Corto's encoder does (float (x - o) / q, truncated); each
  // decoded vertex's cell is its (unshifted) position / q, rounded. Error:
  // for each decoded vertex, the largest per-axis distance to an input
  // vertex of its cell (every input vertex of a cell is decoded to that
  // cell's one position). Triangles: each decoded triangle's three cells,
  // in their smallest rotation (orientation kept), must be one of
  // the input triangles' (a multiset: each input triangle matches once).
  const float qf = float(q);
  auto in_cell = [&](uint32_t i) {
    int64_t k[3];
    for (int c = 0; c < 3; c++) k[c] = int64_t(int((mesh.xyz[i * 3 + c] - origin[c]) / qf));
    return cell_key(k[0], k[1], k[2]);
  };
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
  cells.reserve(nv);
  std::vector<uint64_t> vcell(nv);
  for (uint32_t i = 0; i < nv; i++) cells[vcell[i] = in_cell(i)].push_back(i);
  std::vector<uint64_t> dcell(dec_nvert);
  double max_err = 0;
  uint32_t unmatched = 0;
  for (uint32_t i = 0; i < dec_nvert; i++) {
    int64_t k[3];
    for (int c = 0; c < 3; c++) k[c] = std::llround((double(out_xyz[i * 3 + c]) - shift[c]) / double(qf));
    dcell[i] = cell_key(k[0], k[1], k[2]);
    auto g = cells.find(dcell[i]);
    if (g == cells.end()) {
      unmatched++;
      continue;
    }
    for (uint32_t j : g->second)
      for (int c = 0; c < 3; c++)
        max_err = std::max(max_err, std::fabs(double(out_xyz[i * 3 + c]) - double(mesh.xyz[j * 3 + c])));
  }
  std::unordered_map<Tri, uint32_t, TriHash> input_tris;
  input_tris.reserve(nf);
  for (uint32_t t = 0; t < nf; t++)
    input_tris[canon(vcell[mesh.index[t * 3]], vcell[mesh.index[t * 3 + 1]], vcell[mesh.index[t * 3 + 2]])]++;
  uint32_t matched = 0;
  for (uint32_t t = 0; t < dec_nface; t++) {
    auto g = input_tris.find(canon(dcell[out_index[t * 3]], dcell[out_index[t * 3 + 1]], dcell[out_index[t * 3 + 2]]));
    if (g != input_tris.end() && g->second > 0) {
      g->second--;
      matched++;
    }
  }

  std::printf(
      "{\"codec\": \"corto\", \"q_m\": %.6e, \"round\": %s, \"chunk_triangles\": %u, \"chunks\": %zu, \"vertices_in\": %u, \"triangles_in\": %u, "
      "\"vertices\": %u, \"triangles\": %u, \"bytes\": %zu, \"bits_per_triangle\": %.4f, \"encode_s\": %.4f, "
      "\"reps\": %d, \"decode_cpu_s_best\": %.6f, \"decode_cpu_s_median\": %.6f, \"decode_wall_s_best\": %.6f, "
      "\"decode_cpu_tri_per_s\": %.4e, \"max_error_m\": %.6e, \"vertices_unmatched\": %u, "
      "\"triangles_matched\": %u}\n",
      q, round ? "true" : "false", chunk_tris, chunks.size(), nv, nf, dec_nvert, dec_nface, total_bytes,
      total_bytes * 8.0 / nf, encode_s, reps,
      cpu_best, cpu_median, wall_best, dec_nface / cpu_best, max_err, unmatched, matched);
  return 0;
}
