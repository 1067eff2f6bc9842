// The candidate pool of basic primitives (Yumer and Kara 2012, section 3.3.1, "Basic Primitive
// Fit"; DESIGN.md section 5, step 5), with the revolved primitives after R. Schnabel, R. Wahl and
// R. Klein, "Efficient RANSAC for Point-Cloud Shape Detection", Computer Graphics Forum 2007
// (sections 4.3 and 4.4), and P-weighted draws by Walker's alias method (Vose's construction:
// M. D. Vose, "A linear algorithm for generating random numbers with a given distribution", IEEE
// TSE 1991). See candidates.h for each construction.
#include "coab/abstraction/candidates.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <new>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

namespace coab::abstraction {

namespace {

constexpr double kPi = 3.14159265358979323846;
const double kMinSinParallel = std::sin(10.0 * kPi / 180.0);
const double kMinTriangleAngle = 5.0 * kPi / 180.0;
const double kMinConeAngle = 5.0 * kPi / 180.0;
const double kMaxConeAngle = 80.0 * kPi / 180.0;

Error degenerate(const std::string& why) {
  return makeError(ErrorCode::kInvalidArgument, "degenerate candidate: " + why);
}

// A right-handed frame with local z = `z` and local x = `x` (both unit, orthogonal).
implicit::Frame frameFromZX(const glm::dvec3& origin, const glm::dvec3& z, const glm::dvec3& x) {
  implicit::Frame f;
  f.origin = origin;
  f.axes = glm::dmat3(x, glm::cross(z, x), z);
  return f;
}

// Any unit vector orthogonal to the unit vector `z`.
glm::dvec3 anyOrthogonal(const glm::dvec3& z) {
  const glm::dvec3 helper = std::abs(z.x) < 0.6
                                ? glm::dvec3(1, 0, 0)
                                : (std::abs(z.y) < 0.6 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
  return glm::normalize(helper - glm::dot(helper, z) * z);
}

bool extentOk(double length, const PoolOptions& o) {
  return std::isfinite(length) && length >= o.min_extent && length <= o.max_extent;
}

Result<implicit::Primitive> checked(const implicit::Primitive& p) {
  Status s = implicit::validatePrimitive(p);
  if (!s.ok()) return degenerate(s.error().message);
  return p;
}

// The base of the paper's prisms: a corner, the unit normal, the two base edge vectors and the
// height; the second edge orthogonalized against the first when `orthogonalize`.
struct PaperBase {
  glm::dvec3 a, n, e1, e2;
  double height;
};

Result<PaperBase> paperBase(std::span<const glm::dvec3> p, bool orthogonalize,
                            const PoolOptions& o) {
  PaperBase b;
  b.a = p[0];
  const glm::dvec3 h = p[1] - p[0];
  b.height = glm::length(h);
  if (!extentOk(b.height, o)) return degenerate("height out of range");
  b.n = h / b.height;
  b.e1 = (p[2] - b.a) - glm::dot(p[2] - b.a, b.n) * b.n;
  b.e2 = (p[3] - b.a) - glm::dot(p[3] - b.a, b.n) * b.n;
  const double l1 = glm::length(b.e1);
  if (!extentOk(l1, o)) return degenerate("first base edge out of range");
  if (orthogonalize) b.e2 -= glm::dot(b.e2, b.e1 / l1) * (b.e1 / l1);
  if (!extentOk(glm::length(b.e2), o)) return degenerate("second base edge out of range");
  return b;
}

Result<implicit::Primitive> paperBox(std::span<const glm::dvec3> p, const PoolOptions& o) {
  Result<PaperBase> rb = paperBase(p, true, o);
  if (!rb.ok()) return rb.error();
  const PaperBase& b = *rb;
  const glm::dvec3 x = glm::normalize(b.e1);
  const glm::dvec3 center = b.a + 0.5 * (b.e1 + b.e2) + 0.5 * b.height * b.n;
  return checked(implicit::Primitive::box(
      frameFromZX(center, b.n, x),
      glm::dvec3(0.5 * glm::length(b.e1), 0.5 * glm::length(b.e2), 0.5 * b.height)));
}

// A triangular prism with local z = `z` from three cross-section corners given as 2D coordinates
// on (x, y) = (x, z cross x), extruded over [z_lo, z_hi] along z. `c` are absolute coordinates
// (dot products with the axes); the frame origin is put at the triangle's centroid.
Result<implicit::Primitive> prismFromCorners(const glm::dvec3& z, const glm::dvec3& x,
                                             std::array<glm::dvec2, 3> c, double z_lo, double z_hi,
                                             const PoolOptions& o) {
  if (!extentOk(z_hi - z_lo, o)) return degenerate("prism length out of range");
  for (int i = 0; i < 3; ++i) {
    const double edge = glm::length(c[(i + 1) % 3] - c[i]);
    if (!extentOk(edge, o)) return degenerate("triangle edge out of range");
  }
  for (int i = 0; i < 3; ++i) {
    const glm::dvec2 u = glm::normalize(c[(i + 1) % 3] - c[i]);
    const glm::dvec2 v = glm::normalize(c[(i + 2) % 3] - c[i]);
    if (std::acos(std::clamp(glm::dot(u, v), -1.0, 1.0)) < kMinTriangleAngle) {
      return degenerate("triangle angle under 5 degrees");
    }
  }
  const glm::dvec2 d1 = c[1] - c[0], d2 = c[2] - c[0];
  if (d1.x * d2.y - d1.y * d2.x < 0.0) std::swap(c[1], c[2]);
  const glm::dvec2 centroid = (c[0] + c[1] + c[2]) / 3.0;
  const glm::dvec3 y = glm::cross(z, x);
  const glm::dvec3 origin = centroid.x * x + centroid.y * y + 0.5 * (z_lo + z_hi) * z;
  return checked(implicit::Primitive::triangularPrism(
      frameFromZX(origin, z, x), {c[0] - centroid, c[1] - centroid, c[2] - centroid},
      0.5 * (z_hi - z_lo)));
}

Result<implicit::Primitive> paperPrism(std::span<const glm::dvec3> p, const PoolOptions& o) {
  Result<PaperBase> rb = paperBase(p, false, o);
  if (!rb.ok()) return rb.error();
  const PaperBase& b = *rb;
  const glm::dvec3 x = glm::normalize(b.e1);
  const glm::dvec3 y = glm::cross(b.n, x);
  auto to2d = [&](const glm::dvec3& q) { return glm::dvec2(glm::dot(q, x), glm::dot(q, y)); };
  const double z0 = glm::dot(b.a, b.n);
  return prismFromCorners(b.n, x, {to2d(b.a), to2d(b.a + b.e1), to2d(b.a + b.e2)}, z0,
                          z0 + b.height, o);
}

Result<implicit::Primitive> orientedBox(std::span<const glm::dvec3> p,
                                        std::span<const glm::dvec3> n, const PoolOptions& o) {
  const glm::dvec3 x = n[0];
  glm::dvec3 y = n[1] - glm::dot(n[1], x) * x;
  if (glm::length(y) < kMinSinParallel) return degenerate("parallel normals");
  y = glm::normalize(y);
  const glm::dvec3 z = glm::cross(x, y);
  glm::dvec3 lo(std::numeric_limits<double>::infinity());
  glm::dvec3 hi(-std::numeric_limits<double>::infinity());
  for (int i = 0; i < 4; ++i) {
    const glm::dvec3 q(glm::dot(p[i], x), glm::dot(p[i], y), glm::dot(p[i], z));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  const glm::dvec3 ext = hi - lo;
  for (int k = 0; k < 3; ++k) {
    if (!extentOk(ext[k], o)) return degenerate("box extent out of range");
  }
  const glm::dvec3 mid = 0.5 * (lo + hi);
  const glm::dvec3 center = mid.x * x + mid.y * y + mid.z * z;
  return checked(implicit::Primitive::box(frameFromZX(center, z, x), 0.5 * ext));
}

Result<implicit::Primitive> roofPrism(std::span<const glm::dvec3> p, std::span<const glm::dvec3> n,
                                      const PoolOptions& o) {
  glm::dvec3 ridge = glm::cross(n[0], n[1]);
  const double s = glm::length(ridge);
  if (s < kMinSinParallel) return degenerate("parallel normals");
  const glm::dvec3 z = ridge / s;
  const glm::dvec3 up = glm::normalize(n[0] + n[1]);  // local y: away from the base
  const glm::dvec3 x = glm::cross(up, z);             // so that x cross y = z
  // The two roof lines n_i2 . q = c_i in the (x, y) coordinates of the cross-section.
  const glm::dvec2 m0(glm::dot(n[0], x), glm::dot(n[0], up));
  const glm::dvec2 m1(glm::dot(n[1], x), glm::dot(n[1], up));
  const double c0 = glm::dot(n[0], p[0]), c1 = glm::dot(n[1], p[1]);
  const double det = m0.x * m1.y - m0.y * m1.x;
  if (std::abs(det) < 1e-9) return degenerate("roof planes do not meet");
  const glm::dvec2 r((c0 * m1.y - m0.y * c1) / det, (m0.x * c1 - c0 * m1.x) / det);
  const double base = glm::dot(p[2], up);
  if (r.y - base < o.min_extent) return degenerate("base plane above the ridge");
  const glm::dvec2 q0((c0 - m0.y * base) / m0.x, base);
  const glm::dvec2 q1((c1 - m1.y * base) / m1.x, base);
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (int i = 0; i < 3; ++i) {
    z_lo = std::min(z_lo, glm::dot(p[i], z));
    z_hi = std::max(z_hi, glm::dot(p[i], z));
  }
  return prismFromCorners(z, x, {r, q0, q1}, z_lo, z_hi, o);
}

Result<implicit::Primitive> cylinder(std::span<const glm::dvec3> p, std::span<const glm::dvec3> n,
                                     const PoolOptions& o) {
  glm::dvec3 axis = glm::cross(n[0], n[1]);
  const double s = glm::length(axis);
  if (s < kMinSinParallel) return degenerate("parallel normals");
  axis /= s;
  // Normal lines q_i + t_i n_i in the plane across the axis (n_i is orthogonal to the axis):
  // solve t0 n0 - t1 n1 = q1 - q0 by its 2x2 normal equations.
  const glm::dvec3 q0 = p[0] - glm::dot(p[0], axis) * axis;
  const glm::dvec3 q1 = p[1] - glm::dot(p[1], axis) * axis;
  const double a00 = glm::dot(n[0], n[0]), a01 = -glm::dot(n[0], n[1]), a11 = glm::dot(n[1], n[1]);
  const glm::dvec3 rhs = q1 - q0;
  const double b0 = glm::dot(n[0], rhs), b1 = -glm::dot(n[1], rhs);
  const double det = a00 * a11 - a01 * a01;
  if (std::abs(det) < 1e-12) return degenerate("normal lines do not meet");
  const double t0 = (b0 * a11 - a01 * b1) / det;
  const glm::dvec3 center = q0 + t0 * n[0];
  const double r0 = glm::length(q0 - center), r1 = glm::length(q1 - center);
  if (std::abs(r0 - r1) > o.radius_tolerance * std::max(r0, r1)) {
    return degenerate("the two radii disagree");
  }
  const double radius = 0.5 * (r0 + r1);
  if (!extentOk(2.0 * radius, o)) return degenerate("diameter out of range");
  double h_lo = std::numeric_limits<double>::infinity(), h_hi = -h_lo;
  for (int i = 0; i < 3; ++i) {
    h_lo = std::min(h_lo, glm::dot(p[i], axis));
    h_hi = std::max(h_hi, glm::dot(p[i], axis));
  }
  if (!extentOk(h_hi - h_lo, o)) return degenerate("height out of range");
  const glm::dvec3 origin = center + 0.5 * (h_lo + h_hi) * axis;
  return checked(implicit::Primitive::cylinder(frameFromZX(origin, axis, anyOrthogonal(axis)),
                                               radius, 0.5 * (h_hi - h_lo)));
}

Result<implicit::Primitive> truncatedCone(std::span<const glm::dvec3> p,
                                          std::span<const glm::dvec3> n, const PoolOptions& o) {
  // Apex: the tangent planes n_i . x = n_i . p_i meet in one point (Cramer's rule).
  const glm::dmat3 m = glm::transpose(glm::dmat3(n[0], n[1], n[2]));  // rows n_i
  const double det = glm::determinant(m);
  if (std::abs(det) < 1e-6) return degenerate("tangent planes do not meet in a point");
  const glm::dvec3 rhs(glm::dot(n[0], p[0]), glm::dot(n[1], p[1]), glm::dot(n[2], p[2]));
  const glm::dvec3 apex = glm::inverse(m) * rhs;
  if (!std::isfinite(apex.x + apex.y + apex.z) || glm::length(apex - p[0]) > o.max_extent) {
    return degenerate("apex too far");
  }
  std::array<glm::dvec3, 3> u;
  for (int i = 0; i < 3; ++i) {
    const double len = glm::length(p[i] - apex);
    if (len < o.min_extent) return degenerate("a point at the apex");
    u[i] = apex + (p[i] - apex) / len;
  }
  glm::dvec3 axis = glm::cross(u[1] - u[0], u[2] - u[0]);
  if (glm::length(axis) < 1e-9) return degenerate("no axis");
  axis = glm::normalize(axis);
  if (glm::dot(axis, p[0] - apex) < 0.0) axis = -axis;
  double angle = 0.0;
  for (int i = 0; i < 3; ++i) {
    angle += std::acos(std::clamp(glm::dot(glm::normalize(p[i] - apex), axis), -1.0, 1.0)) / 3.0;
  }
  if (angle < kMinConeAngle || angle > kMaxConeAngle) return degenerate("cone angle out of range");
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  for (int i = 0; i < 5; ++i) {
    const double t = glm::dot(p[i] - apex, axis);
    t_lo = std::min(t_lo, t);
    t_hi = std::max(t_hi, t);
  }
  if (t_lo < 0.0) return degenerate("points on both nappes");
  if (!extentOk(t_hi - t_lo, o)) return degenerate("height out of range");
  const double slope = std::tan(angle);
  double r_bottom = t_lo * slope;
  const double r_top = t_hi * slope;
  if (!extentOk(2.0 * r_top, o)) return degenerate("diameter out of range");
  if (r_bottom < implicit::kMinLength) r_bottom = 0.0;
  const glm::dvec3 origin = apex + 0.5 * (t_lo + t_hi) * axis;
  return checked(implicit::Primitive::truncatedCone(frameFromZX(origin, axis, anyOrthogonal(axis)),
                                                    r_bottom, r_top, 0.5 * (t_hi - t_lo)));
}

// Revolved primitives are always localized; oriented boxes and roof prisms on every other slot of
// their construction (half of them span the model, half are local parts such as a chair's leg);
// the paper's two constructions never.
bool localized(Construction c, int construction_slot) {
  switch (c) {
    case Construction::kCylinder:
    case Construction::kTruncatedCone:
      return true;
    case Construction::kOrientedBox:
    case Construction::kRoofPrism:
      return construction_slot % 2 == 1;
    default:
      return false;
  }
}

}  // namespace

std::string_view constructionName(Construction construction) {
  switch (construction) {
    case Construction::kPaperBox:
      return "paper_box";
    case Construction::kPaperPrism:
      return "paper_prism";
    case Construction::kOrientedBox:
      return "oriented_box";
    case Construction::kRoofPrism:
      return "roof_prism";
    case Construction::kCylinder:
      return "cylinder";
    case Construction::kTruncatedCone:
      return "truncated_cone";
  }
  return "?";
}

int drawCount(Construction construction) {
  switch (construction) {
    case Construction::kPaperBox:
    case Construction::kPaperPrism:
    case Construction::kOrientedBox:
      return 4;
    case Construction::kRoofPrism:
    case Construction::kCylinder:
      return 3;
    case Construction::kTruncatedCone:
      return 5;
  }
  return 0;
}

Status validatePoolOptions(const PoolOptions& o) {
  auto bad = [](const std::string& what) {
    return Status(makeError(ErrorCode::kInvalidArgument, "candidate pool: " + what));
  };
  if (o.pool_size < 1 || o.pool_size > 10000000) return bad("pool size must be in [1, 10^7]");
  double total = 0.0;
  for (double s : o.shares) {
    if (!std::isfinite(s) || s < 0.0) return bad("shares must be finite and >= 0");
    total += s;
  }
  if (total <= 0.0) return bad("at least one construction share must be positive");
  if (!(o.min_extent > 0.0 && o.min_extent < o.max_extent && o.max_extent <= 100.0)) {
    return bad("extents must satisfy 0 < min_extent < max_extent <= 100");
  }
  if (!(o.locality_radius > 0.0 && o.locality_radius <= 100.0)) {
    return bad("locality radius must be in (0, 100]");
  }
  if (o.locality_retries < 1 || o.locality_retries > 1000) {
    return bad("locality retries must be in [1, 1000]");
  }
  if (!(o.radius_tolerance >= 0.0 && o.radius_tolerance <= 1.0)) {
    return bad("radius tolerance must be in [0, 1]");
  }
  if (o.attempts_per_candidate < 1 || o.attempts_per_candidate > 1000) {
    return bad("attempts per candidate must be in [1, 1000]");
  }
  return Status::Ok();
}

Result<AliasTable> AliasTable::build(std::span<const double> weights) {
  if (weights.empty()) return makeError(ErrorCode::kInvalidArgument, "alias table: no weights");
  if (weights.size() > std::numeric_limits<std::uint32_t>::max()) {
    return makeError(ErrorCode::kInvalidArgument, "alias table: too many weights");
  }
  double sum = 0.0;
  for (double w : weights) {
    if (!std::isfinite(w) || w < 0.0) {
      return makeError(ErrorCode::kInvalidArgument, "alias table: a negative or non-finite weight");
    }
    sum += w;
  }
  if (!(sum > 0.0)) return makeError(ErrorCode::kInvalidArgument, "alias table: zero total weight");
  AliasTable t;
  const std::size_t n = weights.size();
  try {
    t.probability_.resize(n);
    t.alias_.resize(n);
    std::vector<double> scaled(n);
    std::vector<std::uint32_t> small, large;
    small.reserve(n);
    large.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      scaled[i] = weights[i] * static_cast<double>(n) / sum;
      (scaled[i] < 1.0 ? small : large).push_back(static_cast<std::uint32_t>(i));
    }
    while (!small.empty() && !large.empty()) {
      const std::uint32_t s = small.back(), l = large.back();
      small.pop_back();
      t.probability_[s] = scaled[s];
      t.alias_[s] = l;
      scaled[l] = (scaled[l] + scaled[s]) - 1.0;
      if (scaled[l] < 1.0) {
        large.pop_back();
        small.push_back(l);
      }
    }
    // What is left is 1 up to rounding (Vose): those columns never use their alias.
    for (std::uint32_t i : large)
      t.probability_[i] = 1.0, t.alias_[i] = i;
    for (std::uint32_t i : small)
      t.probability_[i] = 1.0, t.alias_[i] = i;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "alias table: out of memory");
  }
  return t;
}

std::uint32_t AliasTable::draw(Rng& rng) const {
  const std::uint32_t column = static_cast<std::uint32_t>(rng.below(probability_.size()));
  return rng.uniform() < probability_[column] ? column : alias_[column];
}

Result<implicit::Primitive> construct(Construction construction, std::span<const glm::dvec3> points,
                                      std::span<const glm::dvec3> normals,
                                      const PoolOptions& options) {
  const std::size_t need = static_cast<std::size_t>(drawCount(construction));
  if (points.size() < need || normals.size() < need) {
    return makeError(ErrorCode::kInvalidArgument, std::string(constructionName(construction)) +
                                                      " needs " + std::to_string(need) +
                                                      " points and normals");
  }
  switch (construction) {
    case Construction::kPaperBox:
      return paperBox(points, options);
    case Construction::kPaperPrism:
      return paperPrism(points, options);
    case Construction::kOrientedBox:
      return orientedBox(points, normals, options);
    case Construction::kRoofPrism:
      return roofPrism(points, normals, options);
    case Construction::kCylinder:
      return cylinder(points, normals, options);
    case Construction::kTruncatedCone:
      return truncatedCone(points, normals, options);
  }
  return makeError(ErrorCode::kInvalidArgument, "unknown construction");
}

Result<std::vector<Candidate>> generatePool(std::span<const glm::dvec3> positions,
                                            std::span<const glm::dvec3> normals,
                                            const AliasTable& table, const PoolOptions& options,
                                            Rng& rng) {
  COAB_TRY(validatePoolOptions(options));
  if (positions.size() != normals.size() || positions.size() != table.size()) {
    return makeError(ErrorCode::kInvalidArgument,
                     "candidate pool: positions, normals and the alias table differ in size");
  }
  double total = 0.0;
  for (double s : options.shares)
    total += s;
  std::array<double, kConstructionCount> share{};
  for (int k = 0; k < kConstructionCount; ++k)
    share[k] = options.shares[k] / total;
  std::array<double, kConstructionCount> count{};

  std::vector<Candidate> pool;
  try {
    pool.reserve(static_cast<std::size_t>(options.pool_size));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "candidate pool: out of memory");
  }
  // Localized draws of the k-th localized slot use the radius locality_radius * {1/2, 1, 2}[k % 3]
  // (Schnabel et al. localize in octree cells of several sizes): a part's points span anything
  // from a wheel's tread to a chair leg's whole length (twice the base radius).
  int localized_slots = 0;
  std::array<glm::dvec3, 5> p, n;
  for (int slot = 0; slot < options.pool_size; ++slot) {
    // The construction furthest behind its share (lowest index on ties).
    int kind = 0;
    double deficit = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < kConstructionCount; ++k) {
      const double d = share[k] * (slot + 1) - count[k];
      if (share[k] > 0.0 && d > deficit) deficit = d, kind = k;
    }
    const int construction_slot = static_cast<int>(count[kind]);
    count[kind] += 1.0;
    const Construction c = static_cast<Construction>(kind);
    const bool local = localized(c, construction_slot);
    double r2 = 0.0;
    if (local) {
      static constexpr double kScale[3] = {0.5, 1.0, 2.0};
      const double r = options.locality_radius * kScale[localized_slots++ % 3];
      r2 = r * r;
    }
    const int draws = drawCount(c);
    for (int attempt = 0; attempt < options.attempts_per_candidate; ++attempt) {
      bool ok = true;
      for (int d = 0; d < draws && ok; ++d) {
        std::uint32_t index = table.draw(rng);
        if (d > 0 && local) {
          int tries = 1;
          while (glm::dot(positions[index] - p[0], positions[index] - p[0]) > r2) {
            if (tries++ >= options.locality_retries) {
              ok = false;
              break;
            }
            index = table.draw(rng);
          }
        }
        p[d] = positions[index];
        n[d] = normals[index];
      }
      if (!ok) continue;
      Result<implicit::Primitive> prim = construct(c, p, n, options);
      if (prim.ok()) {
        pool.push_back({*prim, c});
        break;
      }
    }
  }
  return pool;
}

}  // namespace coab::abstraction
