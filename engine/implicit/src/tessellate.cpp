// Tessellation of an abstraction geometry: table-free marching cubes with the asymptotic decider
// on ambiguous faces, Lipschitz culling of empty blocks, meshoptimizer reordering, and the export
// of a spectrum level as a mesh file. The method, and why the result is closed and consistently
// oriented, are in tessellate.h.
//
// References: W. E. Lorensen, H. E. Cline, "Marching cubes", SIGGRAPH 1987 (the cell-by-cell
// method); G. M. Nielson, B. Hamann, "The asymptotic decider: resolving the ambiguity in marching
// cubes", IEEE Visualization 1991 (the face rule). The per-cell loops are traced from the face
// segments here instead of being looked up in a case table.
#include "coab/implicit/tessellate.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <new>
#include <string>
#include <system_error>
#include <thread>

#include <meshoptimizer.h>
#include <glm/geometric.hpp>

#include "coab/mesh/mesh_writer.h"

namespace coab::implicit {

namespace {

constexpr int kBlock = 8;            // cells per block side and cell layers per slab
constexpr double kEdgeClamp = 1e-3;  // crossing position clamp along an edge
constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint32_t kNone = 0xFFFFFFFFu;

// Corner c of a cell is at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
// Local edges: 0..3 along x at (dy, dz) = (e & 1, e >> 1); 4..7 along y at (dx, dz); 8..11 along
// z at (dx, dy). Each edge joins corner a to corner b = a + 1, 2 or 4.
constexpr std::array<std::array<int, 2>, 12> kEdgeCorners = {{
    {0, 1},
    {2, 3},
    {4, 5},
    {6, 7},  // x
    {0, 2},
    {1, 3},
    {4, 6},
    {5, 7},  // y
    {0, 4},
    {1, 5},
    {2, 6},
    {3, 7},  // z
}};

// The corners of each face in counter-clockwise order seen from outside the cell.
constexpr std::array<std::array<int, 4>, 6> kFaceCorners = {{
    {0, 4, 6, 2},  // -x
    {1, 3, 7, 5},  // +x
    {0, 1, 5, 4},  // -y
    {2, 6, 7, 3},  // +y
    {0, 2, 3, 1},  // -z
    {4, 5, 7, 6},  // +z
}};

constexpr std::array<std::array<int, 8>, 8> makeEdgeLookup() {
  std::array<std::array<int, 8>, 8> t{};
  for (auto& row : t)
    row.fill(-1);
  for (int e = 0; e < 12; ++e) {
    t[kEdgeCorners[e][0]][kEdgeCorners[e][1]] = e;
    t[kEdgeCorners[e][1]][kEdgeCorners[e][0]] = e;
  }
  return t;
}
constexpr std::array<std::array<int, 8>, 8> kEdgeOf = makeEdgeLookup();

// A double as float32, saturated to +-FLT_MAX (valid but extreme faces can make |F| exceed the
// float range far from a surface; a cast out of range would be undefined).
float saturatedFloat(double x) {
  constexpr double kMax = std::numeric_limits<float>::max();
  return static_cast<float>(std::clamp(x, -kMax, kMax));
}

// Runs fn(begin, end) over [0, n) split across `threads` threads (1: inline).
template <typename Fn>
void parallelFor(std::size_t n, int threads, Fn&& fn) {
  if (threads <= 1 || n < 256) {
    fn(std::size_t{0}, n);
    return;
  }
  const std::size_t t = std::min<std::size_t>(static_cast<std::size_t>(threads), n / 128);
  std::vector<std::thread> pool;
  pool.reserve(t);
  const std::size_t chunk = (n + t - 1) / t;
  for (std::size_t i = 0; i < t; ++i) {
    const std::size_t b = i * chunk;
    const std::size_t e = std::min(n, b + chunk);
    if (b >= e) break;
    pool.emplace_back([&fn, b, e] { fn(b, e); });
  }
  for (std::thread& th : pool)
    th.join();
}

class Mesher {
 public:
  Mesher(const AbstractionGeometry& g, const TessellationOptions& o, Tessellation& out)
      : geometry_(g), options_(o), out_(out) {}

  Status run();

 private:
  glm::dvec3 vertexPosition(int i, int j, int k) const {
    return out_.grid_origin + out_.cell_size * glm::dvec3(i, j, k);
  }
  std::size_t layerIndex(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_ + 1) +
           static_cast<std::size_t>(i);
  }
  // A box of cells [i0, i1) x [j0, j1) x [k0, k1); sign +-1 when F provably keeps that sign on
  // it, 0 when its vertices must be evaluated.
  struct Region {
    int i0 = 0, i1 = 0, j0 = 0, j1 = 0, k0 = 0, k1 = 0;
    float sign = 0.0f;
  };
  void classify(const Region& region, std::vector<Region>& out, std::uint64_t& evaluations) const;
  void prepareSlab(int z0, int z1);
  Status meshCellLayer(int k, int z0);
  std::uint32_t crossing(int local_edge, int i, int j, int k, const float* v);

  const AbstractionGeometry& geometry_;
  const TessellationOptions& options_;
  Tessellation& out_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  int threads_ = 1;
  std::size_t layer_size_ = 0;
  std::vector<float> values_;                          // vertex layers z0..z1 of the current slab
  std::array<std::vector<std::uint32_t>, 2> ex_, ey_;  // x / y edge vertices of a vertex layer
  std::vector<std::uint32_t> ez_;                      // z edge vertices of the current cell layer
  std::vector<std::uint8_t> block_uniform_;  // per block of the current slab: no surface in it
  int nbx_ = 0;
  std::atomic<std::uint64_t> evaluations_{0};
};

// Splits a box of cells until each part either provably holds no surface (|F(c)| > L * r at its
// centre c, r = half its diagonal: then F keeps the sign of F(c) on the whole closed box) or is
// at most 2 cells on every side. Appends the parts to `out` (sign 0 = must be evaluated).
void Mesher::classify(const Region& region, std::vector<Region>& out,
                      std::uint64_t& evaluations) const {
  const glm::dvec3 lo = vertexPosition(region.i0, region.j0, region.k0);
  const glm::dvec3 hi = vertexPosition(region.i1, region.j1, region.k1);
  const double f = geometry_.evaluate(0.5 * (lo + hi));
  ++evaluations;
  const double r = 0.5 * glm::length(hi - lo);
  if (std::abs(f) > geometry_.lipschitz() * r * (1.0 + 1e-6) + 1e-12) {
    Region uniform = region;
    uniform.sign = f > 0.0 ? 1.0f : -1.0f;
    out.push_back(uniform);
    return;
  }
  const int si = region.i1 - region.i0, sj = region.j1 - region.j0, sk = region.k1 - region.k0;
  if (si <= 2 && sj <= 2 && sk <= 2) {
    out.push_back(region);
    return;
  }
  // Halve every side longer than 2 cells.
  const int mi = si > 2 ? region.i0 + si / 2 : region.i1;
  const int mj = sj > 2 ? region.j0 + sj / 2 : region.j1;
  const int mk = sk > 2 ? region.k0 + sk / 2 : region.k1;
  const int is[3] = {region.i0, mi, region.i1};
  const int js[3] = {region.j0, mj, region.j1};
  const int ks[3] = {region.k0, mk, region.k1};
  for (int c = 0; c < 8; ++c) {
    Region child;
    child.i0 = is[c & 1];
    child.i1 = is[(c & 1) + 1];
    child.j0 = js[(c >> 1) & 1];
    child.j1 = js[((c >> 1) & 1) + 1];
    child.k0 = ks[(c >> 2) & 1];
    child.k1 = ks[((c >> 2) & 1) + 1];
    if (child.i0 == child.i1 || child.j0 == child.j1 || child.k0 == child.k1) continue;
    classify(child, out, evaluations);
  }
}

void Mesher::prepareSlab(int z0, int z1) {
  const int layers = z1 - z0 + 1;
  const std::size_t total = layer_size_ * static_cast<std::size_t>(layers);
  // Layer z0 is carried over from the previous slab (its last layer); the rest is unknown.
  if (z0 == 0) {
    std::fill(values_.begin(), values_.end(), kUnknown);
  } else {
    std::copy(values_.begin() + static_cast<std::ptrdiff_t>(layer_size_ * kBlock),
              values_.begin() + static_cast<std::ptrdiff_t>(layer_size_ * (kBlock + 1)),
              values_.begin());
    std::fill(values_.begin() + static_cast<std::ptrdiff_t>(layer_size_), values_.end(), kUnknown);
  }
  // Classify each block of 8 x 8 x (slab) cells, in parallel; the parts are merged in block order.
  const int nbx = (nx_ + kBlock - 1) / kBlock;
  const int nby = (ny_ + kBlock - 1) / kBlock;
  const std::size_t blocks = static_cast<std::size_t>(nbx) * static_cast<std::size_t>(nby);
  std::vector<std::vector<Region>> parts(blocks);
  std::vector<std::uint64_t> counts(blocks, 0);
  parallelFor(blocks, threads_, [&](std::size_t b0, std::size_t b1) {
    for (std::size_t b = b0; b < b1; ++b) {
      Region region;
      region.i0 = static_cast<int>(b % static_cast<std::size_t>(nbx)) * kBlock;
      region.i1 = std::min(nx_, region.i0 + kBlock);
      region.j0 = static_cast<int>(b / static_cast<std::size_t>(nbx)) * kBlock;
      region.j1 = std::min(ny_, region.j0 + kBlock);
      region.k0 = z0;
      region.k1 = z1;
      classify(region, parts[b], counts[b]);
    }
  });
  for (std::uint64_t c : counts)
    evaluations_ += c;
  // Blocks proven empty of surface as a whole: their cells are skipped by the mesher, and their
  // vertices need no value (any vertex a meshed cell reads lies in a block that is not).
  nbx_ = nbx;
  block_uniform_.assign(blocks, 0);
  for (std::size_t b = 0; b < blocks; ++b) {
    block_uniform_[b] = parts[b].size() == 1 && parts[b][0].sign != 0.0f ? 1 : 0;
  }
  auto slot = [&](int i, int j, int k) -> std::size_t {
    return layer_size_ * static_cast<std::size_t>(k - z0) + layerIndex(i, j);
  };
  // Vertices of the parts that may hold surface, and have no value yet, are evaluated.
  std::vector<std::uint8_t> need(total, 0);
  for (const std::vector<Region>& list : parts) {
    for (const Region& g : list) {
      if (g.sign != 0.0f) continue;
      for (int k = g.k0; k <= g.k1; ++k) {
        for (int j = g.j0; j <= g.j1; ++j) {
          for (int i = g.i0; i <= g.i1; ++i) {
            const std::size_t idx = slot(i, j, k);
            if (!std::isfinite(values_[idx])) need[idx] = 1;
          }
        }
      }
    }
  }
  std::vector<std::uint32_t> todo;
  const std::uint8_t* need_data = need.data();
  for (std::size_t idx = 0; idx < total; ++idx) {
    if (need_data[idx]) todo.push_back(static_cast<std::uint32_t>(idx));
  }
  parallelFor(todo.size(), threads_, [&](std::size_t t0, std::size_t t1) {
    for (std::size_t t = t0; t < t1; ++t) {
      const std::size_t idx = todo[t];
      const int k = static_cast<int>(idx / layer_size_);
      const std::size_t in_layer = idx % layer_size_;
      const int j = static_cast<int>(in_layer / static_cast<std::size_t>(nx_ + 1));
      const int i = static_cast<int>(in_layer % static_cast<std::size_t>(nx_ + 1));
      const int gk = z0 + k;
      float v = saturatedFloat(geometry_.evaluate(vertexPosition(i, j, gk)));
      // The grid's outermost vertices are outside by construction (bounds + one cell).
      const bool border = i == 0 || j == 0 || gk == 0 || i == nx_ || j == ny_ || gk == nz_;
      if (border && !(v > 0.0f)) v = std::numeric_limits<float>::min();
      // A value already certified by a uniform part (in the previous slab) keeps that sign.
      const float old = values_[idx];
      if (std::isinf(old) && (old > 0.0f) != (v >= 0.0f)) {
        v = old > 0.0f ? std::numeric_limits<float>::min() : -std::numeric_limits<float>::min();
      }
      values_[idx] = v;
    }
  });
  evaluations_ += todo.size();
  // The remaining vertices of the other blocks take the sign of a uniform part holding them.
  for (std::size_t b = 0; b < blocks; ++b) {
    if (block_uniform_[b]) continue;
    for (const Region& g : parts[b]) {
      if (g.sign == 0.0f) continue;
      for (int k = g.k0; k <= g.k1; ++k) {
        for (int j = g.j0; j <= g.j1; ++j) {
          for (int i = g.i0; i <= g.i1; ++i) {
            float& v = values_[slot(i, j, k)];
            if (std::isnan(v)) v = g.sign * kInf;
          }
        }
      }
    }
  }
}

std::uint32_t Mesher::crossing(int e, int i, int j, int k, const float* v) {
  std::uint32_t* slot;
  if (e < 4) {
    const int dy = e & 1, dz = e >> 1;
    slot = &ex_[static_cast<std::size_t>((k + dz) & 1)][layerIndex(i, j + dy)];
  } else if (e < 8) {
    const int dx = (e - 4) & 1, dz = (e - 4) >> 1;
    slot = &ey_[static_cast<std::size_t>((k + dz) & 1)][layerIndex(i + dx, j)];
  } else {
    const int dx = (e - 8) & 1, dy = (e - 8) >> 1;
    slot = &ez_[layerIndex(i + dx, j + dy)];
  }
  if (*slot != kNone) return *slot;
  const int a = kEdgeCorners[e][0];
  const int b = kEdgeCorners[e][1];
  const double fa = v[a];
  const double fb = v[b];
  double t = fa / (fa - fb);
  t = std::isfinite(t) ? std::clamp(t, kEdgeClamp, 1.0 - kEdgeClamp) : 0.5;
  const glm::dvec3 pa = vertexPosition(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1));
  const glm::dvec3 pb = vertexPosition(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
  const glm::dvec3 p = pa + t * (pb - pa);
  *slot = static_cast<std::uint32_t>(out_.positions.size());
  out_.positions.emplace_back(p);
  return *slot;
}

Status Mesher::meshCellLayer(int k, int z0) {
  // Fresh slots for the vertex layer k + 1 and this cell layer's z edges.
  std::fill(ex_[static_cast<std::size_t>((k + 1) & 1)].begin(),
            ex_[static_cast<std::size_t>((k + 1) & 1)].end(), kNone);
  std::fill(ey_[static_cast<std::size_t>((k + 1) & 1)].begin(),
            ey_[static_cast<std::size_t>((k + 1) & 1)].end(), kNone);
  std::fill(ez_.begin(), ez_.end(), kNone);
  const float* lower = values_.data() + layer_size_ * static_cast<std::size_t>(k - z0);
  const float* upper = lower + layer_size_;
  const std::size_t row = static_cast<std::size_t>(nx_ + 1);
  for (int j = 0; j < ny_; ++j) {
    // Rows of corners (dy, dz) = (0, 0), (1, 0), (0, 1), (1, 1): corner c is rows[c >> 1][i + (c &
    // 1)].
    const float* rows[4] = {
        lower + static_cast<std::size_t>(j) * row, lower + static_cast<std::size_t>(j + 1) * row,
        upper + static_cast<std::size_t>(j) * row, upper + static_cast<std::size_t>(j + 1) * row};
    const std::uint8_t* uniform = block_uniform_.data() + static_cast<std::size_t>(j / kBlock) *
                                                              static_cast<std::size_t>(nbx_);
    for (int i = 0; i < nx_; ++i) {
      if (uniform[i / kBlock]) {
        i = (i / kBlock) * kBlock + kBlock - 1;  // skip the rest of this block's row
        continue;
      }
      float v[8];
      int mask = 0;
      for (int c = 0; c < 8; ++c) {
        v[c] = rows[c >> 1][i + (c & 1)];
        mask |= (v[c] < 0.0f ? 1 : 0) << c;
      }
      if (mask == 0 || mask == 0xFF) continue;
      auto inside = [mask](int c) { return ((mask >> c) & 1) != 0; };
      // Directed segments on the faces: next[exit edge] = entry edge (see tessellate.h).
      std::array<int, 12> next;
      next.fill(-1);
      std::array<bool, 12> on_ambiguous{};  // edges of faces with four crossings
      for (const auto& fc : kFaceCorners) {
        int edges[4];
        bool exits[4];
        int crossings = 0;
        for (int q = 0; q < 4; ++q) {
          const int ca = fc[q];
          const int cb = fc[(q + 1) & 3];
          if (inside(ca) != inside(cb)) {
            edges[crossings] = kEdgeOf[ca][cb];
            exits[crossings] = inside(ca);
            ++crossings;
          }
        }
        if (crossings == 2) {
          const int x = exits[0] ? 0 : 1;
          next[static_cast<std::size_t>(edges[x])] = edges[1 - x];
        } else if (crossings == 4) {
          // Inside diagonal (p, p'), outside diagonal (q, q'): the insides are joined through
          // the face when the saddle value is negative, i.e. f_p f_p' > f_q f_q'.
          const int d0 = inside(fc[0]) ? 0 : 1;
          const double inside_product =
              static_cast<double>(v[fc[d0]]) * static_cast<double>(v[fc[d0 + 2]]);
          const double outside_product =
              static_cast<double>(v[fc[1 - d0]]) * static_cast<double>(v[fc[3 - d0]]);
          const bool joined = inside_product > outside_product;
          for (int q = 0; q < 4; ++q)
            on_ambiguous[static_cast<std::size_t>(edges[q])] = true;
          for (int q = 0; q < 4; ++q) {
            if (!exits[q]) continue;
            // Crossings alternate entry / exit around the face: the next entry is q + 1, the
            // previous one q - 1.
            const int to = joined ? (q + 1) & 3 : (q + 3) & 3;
            next[static_cast<std::size_t>(edges[q])] = edges[to];
          }
        }
      }
      // Trace the loops and triangulate them, wound so that normals point outward.
      std::array<bool, 12> used{};
      for (int start = 0; start < 12; ++start) {
        if (next[static_cast<std::size_t>(start)] < 0 || used[static_cast<std::size_t>(start)])
          continue;
        std::uint32_t loop[12];
        int count = 0;
        bool touches_ambiguous = false;
        int e = start;
        while (!used[static_cast<std::size_t>(e)]) {
          if (count == 12 || next[static_cast<std::size_t>(e)] < 0) {
            return makeError(ErrorCode::kInternal, "marching cubes: open loop in a cell");
          }
          used[static_cast<std::size_t>(e)] = true;
          touches_ambiguous = touches_ambiguous || on_ambiguous[static_cast<std::size_t>(e)];
          loop[count++] = crossing(e, i, j, k, v);
          e = next[static_cast<std::size_t>(e)];
        }
        if (e != start || count < 3) {
          return makeError(ErrorCode::kInternal, "marching cubes: malformed loop in a cell");
        }
        if (count > 3 && touches_ambiguous) {
          // A fan diagonal could join two crossings of the ambiguous face, lie in that face and
          // meet the neighbour cell's own diagonal there: triangulate around a centre vertex, so
          // that every edge on a face is a segment.
          glm::dvec3 centre(0.0);
          for (int t = 0; t < count; ++t)
            centre += glm::dvec3(out_.positions[loop[t]]);
          const auto c = static_cast<std::uint32_t>(out_.positions.size());
          out_.positions.emplace_back(centre / static_cast<double>(count));
          for (int t = 0; t < count; ++t)
            out_.triangles.emplace_back(c, loop[(t + 1) % count], loop[t]);
        } else {
          for (int t = 1; t + 1 < count; ++t)
            out_.triangles.emplace_back(loop[0], loop[t + 1], loop[t]);
        }
      }
      if (out_.positions.size() >= (std::size_t{1} << 31)) {
        return makeError(ErrorCode::kLimitExceeded, "tessellation: over 2^31 vertices");
      }
    }
  }
  return Status::Ok();
}

Status Mesher::run() {
  const mesh::Aabb& b = geometry_.bounds();
  const glm::dvec3 extent = b.extent();
  const double longest = std::max({extent.x, extent.y, extent.z});
  if (!(longest > 0.0) || !std::isfinite(longest)) {
    return makeError(ErrorCode::kEmpty, "tessellation: the geometry has no extent");
  }
  const double cell = longest / options_.resolution;
  glm::ivec3 cells;
  for (int a = 0; a < 3; ++a) {
    cells[a] = static_cast<int>(std::ceil(extent[a] / cell - 1e-9)) + 2;
    cells[a] = std::max(cells[a], 3);
  }
  out_.cell_size = cell;
  out_.cells = cells;
  out_.grid_origin = b.center() - 0.5 * cell * glm::dvec3(cells);
  nx_ = cells.x;
  ny_ = cells.y;
  nz_ = cells.z;
  threads_ = options_.threads > 0
                 ? options_.threads
                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  layer_size_ = static_cast<std::size_t>(nx_ + 1) * static_cast<std::size_t>(ny_ + 1);
  values_.assign(layer_size_ * (kBlock + 1), kUnknown);
  for (int s = 0; s < 2; ++s) {
    ex_[static_cast<std::size_t>(s)].assign(layer_size_, kNone);
    ey_[static_cast<std::size_t>(s)].assign(layer_size_, kNone);
  }
  ez_.assign(layer_size_, kNone);
  for (int z0 = 0; z0 < nz_; z0 += kBlock) {
    const int z1 = std::min(nz_, z0 + kBlock);
    prepareSlab(z0, z1);
    for (int k = z0; k < z1; ++k)
      COAB_TRY(meshCellLayer(k, z0));
  }
  out_.evaluations = evaluations_.load();
  if (out_.triangles.empty()) {
    return makeError(ErrorCode::kEmpty, "tessellation: no surface at resolution " +
                                            std::to_string(options_.resolution));
  }
  return Status::Ok();
}

void optimizeOrder(Tessellation& t) {
  const std::size_t index_count = t.triangles.size() * 3;
  const std::size_t vertex_count = t.positions.size();
  auto* indices = reinterpret_cast<unsigned int*>(t.triangles.data());
  static_assert(sizeof(glm::uvec3) == 3 * sizeof(unsigned int));
  std::vector<unsigned int> reordered(index_count);
  meshopt_optimizeVertexCache(reordered.data(), indices, index_count, vertex_count);
  std::vector<unsigned int> remap(vertex_count);
  const std::size_t unique =
      meshopt_optimizeVertexFetchRemap(remap.data(), reordered.data(), index_count, vertex_count);
  meshopt_remapIndexBuffer(indices, reordered.data(), index_count, remap.data());
  std::vector<glm::vec3> positions(unique);
  meshopt_remapVertexBuffer(positions.data(), t.positions.data(), vertex_count, sizeof(glm::vec3),
                            remap.data());
  t.positions = std::move(positions);
}

void computeNormals(const AbstractionGeometry& g, int threads, Tessellation& t) {
  t.normals.assign(t.positions.size(), glm::vec3(0.0f));
  parallelFor(t.positions.size(), threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      glm::dvec3 grad;
      g.evaluate(glm::dvec3(t.positions[i]), &grad);
      const double len = glm::length(grad);
      if (len > 0.0 && std::isfinite(len)) t.normals[i] = glm::vec3(grad / len);
    }
  });
  // Where the gradient vanishes (a kink of a clamped term), fall back on the face normals.
  std::vector<glm::dvec3> fallback;
  for (std::size_t i = 0; i < t.normals.size(); ++i) {
    if (t.normals[i] != glm::vec3(0.0f)) continue;
    if (fallback.empty()) {
      fallback.assign(t.positions.size(), glm::dvec3(0.0));
      for (const glm::uvec3& tri : t.triangles) {
        const glm::dvec3 a(t.positions[tri.x]), bb(t.positions[tri.y]), c(t.positions[tri.z]);
        const glm::dvec3 n = glm::cross(bb - a, c - a);
        for (int k = 0; k < 3; ++k)
          fallback[tri[k]] += n;
      }
    }
    const double len = glm::length(fallback[i]);
    t.normals[i] = len > 0.0 ? glm::vec3(fallback[i] / len) : glm::vec3(0.0f, 0.0f, 1.0f);
  }
}

}  // namespace

Result<Tessellation> tessellate(const AbstractionGeometry& geometry,
                                const TessellationOptions& options) {
  if (options.resolution < kMinResolution || options.resolution > kMaxResolution) {
    return makeError(ErrorCode::kInvalidArgument,
                     "tessellation: resolution " + std::to_string(options.resolution) +
                         " (must be " + std::to_string(kMinResolution) + ".." +
                         std::to_string(kMaxResolution) + ")");
  }
  if (geometry.empty()) return makeError(ErrorCode::kEmpty, "tessellation: empty geometry");
  try {
    Tessellation t;
    Mesher mesher(geometry, options, t);
    COAB_TRY(mesher.run());
    if (options.optimize) optimizeOrder(t);
    if (options.normals) {
      const int threads = options.threads > 0
                              ? options.threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
      computeNormals(geometry, threads, t);
    }
    return t;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "tessellation: out of memory at resolution " +
                                                    std::to_string(options.resolution));
  } catch (const std::system_error& e) {
    return makeError(ErrorCode::kInternal,
                     std::string("tessellation: cannot start threads: ") + e.what());
  }
}

double enclosedVolume(const std::vector<glm::vec3>& positions,
                      const std::vector<glm::uvec3>& triangles) {
  double six_v = 0.0;
  for (const glm::uvec3& t : triangles) {
    const glm::dvec3 a(positions[t.x]), b(positions[t.y]), c(positions[t.z]);
    six_v += glm::dot(a, glm::cross(b, c));
  }
  return six_v / 6.0;
}

void applyTransform(const ModelTransform& transform, Tessellation& t) {
  for (glm::vec3& p : t.positions)
    p = glm::vec3(transform.apply(glm::dvec3(p)));
  t.grid_origin = transform.apply(t.grid_origin);
  t.cell_size *= transform.scale;
}

Status exportLevel(const Spectrum& spectrum, int level, const TessellationOptions& options,
                   mesh::MeshFormat format, const std::filesystem::path& path) {
  Result<AbstractionGeometry> g = geometryAtLevel(spectrum, level);
  if (!g.ok()) return g.error();
  Result<Tessellation> t = tessellate(*g, options);
  if (!t.ok()) return t.error().withContext("level " + std::to_string(level));
  applyTransform(spectrum.transform, *t);
  mesh::MeshView view{t->positions, t->triangles, t->normals};
  return mesh::writeMesh(path, view, format);
}

}  // namespace coab::implicit
