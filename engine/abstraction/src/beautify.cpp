// Primitive beautification (paper section 3.3.1, "Primitive Beautification", eq. 4; DESIGN.md
// section 5, step 7): gather the points near the winning primitive, assign each to its nearest
// face, and replace every face by the polynomial height field (degree 1..4) of least exponential
// error among many least-squares fits to random subsets of its points, raising the degree only
// while the error improves by 10%. The contract, and every rule the paper leaves open, is in
// beautify.h; this file follows it.
#include "coab/abstraction/beautify.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "coab/implicit/face.h"

namespace coab::abstraction {

namespace {

using implicit::FaceFrame;
using implicit::FaceKind;
using implicit::FacePolynomial;
using implicit::kMaxCoefficients;
using implicit::Primitive;
using implicit::PrimitiveType;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Rank test of the least-squares solve (beautify.h): a column whose part outside the span of the
// previous columns is under this fraction of its norm makes the subset degenerate.
constexpr double kRankTolerance = 1e-7;
// Per-point floor on an improvement of E (beautify.h): a mean offset of 1e-9 R.
constexpr double kErrorFloor = 1e-9;
// Nodes per side of the patch grid of the admissibility test (planar faces), and of t (lateral).
constexpr int kPatchGridPlanar = 9;
constexpr int kPatchGridLateral = 33;
// 1 - exp(-x) rounds to 1 in double for x >= 38 (exp(-38) < 2^-54); larger x are clamped to it.
constexpr double kSaturation = 38.0;
// Points per block of the error sum (the partial sum is checked after each block).
constexpr int kBlock = 64;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

// e^-x for 0 <= x <= kSaturation, within 1e-15 relative (a few ulps): x = k ln 2 - r with k the
// integer nearest to x / ln 2 (so |r| <= ln 2 / 2; adding 1.5 * 2^52 rounds to an integer and
// leaves k in the low bits), ln 2 split in two parts (Cody and Waite; fdlibm's ln2_hi has 21
// trailing zero bits, so k ln2_hi is exact), e^r by its Taylor polynomial of degree 12 (remainder
// under r^13 / 13! < 2e-16), and 2^-k from its bits. E is summed over every point of a cluster for
// every trial: this inlined, vectorizable form is several times faster than calls to libm, and
// plain arithmetic, so deterministic. At x = kSaturation, 1 - e^-x rounds to 1.
inline double expNegative(double x) {
  constexpr double kLog2e = 1.4426950408889634;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShift = 0x1.8p52;
  const double shifted = x * kLog2e + kShift;
  const double k = shifted - kShift;  // exact: an integer in [0, 55]
  const double r = (k * kLn2Hi - x) + k * kLn2Lo;
  // Horner, written out (so that the calling loop vectorizes): sum r^i / i!, i = 0..12.
  const double p =
      1.0 +
      r * (1.0 + r * (1.0 / 2 +
                      r * (1.0 / 6 +
                           r * (1.0 / 24 +
                                r * (1.0 / 120 +
                                     r * (1.0 / 720 +
                                          r * (1.0 / 5040 +
                                               r * (1.0 / 40320 +
                                                    r * (1.0 / 362880 +
                                                         r * (1.0 / 3628800 +
                                                              r * (1.0 / 39916800 +
                                                                   r * (1.0 / 479001600))))))))))));
  // 2^-k: exponent field 1023 - k; k is the low mantissa bits of `shifted`.
  const std::uint64_t ki =
      std::bit_cast<std::uint64_t>(shifted) - std::bit_cast<std::uint64_t>(kShift);
  return p * std::bit_cast<double>((1023 - ki) << 52);
}

// ---- Distances to the patches of the basic primitive (primitive-local coordinates) ----

double segmentDistance(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b) {
  const glm::dvec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

double cross2(const glm::dvec2& a, const glm::dvec2& b) {
  return a.x * b.y - a.y * b.x;
}

// Distance from p to a counter-clockwise triangle (0 inside it).
double triangleDistance(const glm::dvec2& p, const glm::dvec2& q0, const glm::dvec2& q1,
                        const glm::dvec2& q2) {
  const bool inside = cross2(q1 - q0, p - q0) >= 0.0 && cross2(q2 - q1, p - q1) >= 0.0 &&
                      cross2(q0 - q2, p - q2) >= 0.0;
  if (inside) return 0.0;
  return std::min(
      {segmentDistance(p, q0, q1), segmentDistance(p, q1, q2), segmentDistance(p, q2, q0)});
}

// Euclidean distance from a local point to face `face`'s patch of the basic primitive.
double patchDistance(const Primitive& p, int face, const glm::dvec3& q) {
  const double hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox: {
      const glm::dvec3 h = p.halfExtents();
      const int k = face / 2;
      const double sign = face % 2 == 0 ? 1.0 : -1.0;
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      const double dn = q[k] - sign * h[k];
      const double da = std::max(std::abs(q[a]) - h[a], 0.0);
      const double db = std::max(std::abs(q[b]) - h[b], 0.0);
      return std::sqrt(dn * dn + da * da + db * db);
    }
    case PrimitiveType::kTriangularPrism: {
      const glm::dvec2 xy(q.x, q.y);
      if (face < 3) {
        const double d2 = segmentDistance(xy, p.corner(face), p.corner((face + 1) % 3));
        const double dz = std::max(std::abs(q.z) - hz, 0.0);
        return std::hypot(d2, dz);
      }
      const double d2 = triangleDistance(xy, p.corner(0), p.corner(1), p.corner(2));
      return std::hypot(d2, q.z - (face == 3 ? hz : -hz));
    }
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone: {
      const double r0 = p.radiusBottom(), r1 = p.radiusTop();
      const double rho = std::hypot(q.x, q.y);
      if (face == 0) return segmentDistance({rho, q.z}, {r0, -hz}, {r1, hz});
      const double r = face == 1 ? r1 : r0;
      return std::hypot(std::max(rho - r, 0.0), q.z - (face == 1 ? hz : -hz));
    }
  }
  return kInf;
}

// ---- One face's cluster, ready for fitting ----

// Monomials stored per point: all 15 planar ones, or the 5 of a profile (face.h order).
int monomialCount(FaceKind kind) {
  return kind == FaceKind::kPlanar ? kMaxCoefficients : implicit::kMaxFaceDegree + 1;
}

struct Cluster {
  FaceKind kind = FaceKind::kPlanar;
  FaceFrame frame;
  int n = 0;
  std::vector<double> basis;   // basis[k * n + i]: monomial k at point i
  std::vector<double> target;  // planar w_i, lateral rho_i
  std::vector<double> base;    // planar 0, lateral base0 + base1 t_i: the surface is base + P
  std::vector<double> inv_r;   // 1 / R_i
  double lo = 0.0;             // clamp range of the surface height base + P (beautify.h)
  double hi = 0.0;
};

void fillMonomials(FaceKind kind, double s, double t, double* out) {
  const double ps[5] = {1.0, s, s * s, s * s * s, s * s * s * s};
  const double pt[5] = {1.0, t, t * t, t * t * t, t * t * t * t};
  if (kind == FaceKind::kLateral) {
    for (int i = 0; i < 5; ++i)
      out[i] = pt[i];
    return;
  }
  for (int k = 0; k < kMaxCoefficients; ++k) {
    const std::array<int, 2> e = implicit::planarMonomialPowers(k);  // face.h's order
    out[k] = ps[e[0]] * pt[e[1]];
  }
}

// Builds the cluster of one face from the local coordinates of its points (in a random order
// drawn from `rng`, the order E is summed in).
Cluster makeCluster(const implicit::Primitive& primitive, int face,
                    const std::vector<glm::dvec3>& local, const std::vector<double>& radius,
                    Rng& rng) {
  Cluster c;
  c.frame = implicit::faceFrame(primitive, face);
  c.kind = c.frame.kind;
  c.n = static_cast<int>(local.size());
  std::vector<int> order(c.n);
  for (int i = 0; i < c.n; ++i)
    order[i] = i;
  for (int i = c.n - 1; i > 0; --i)
    std::swap(order[i], order[rng.below(static_cast<std::uint64_t>(i) + 1)]);

  const int mc = monomialCount(c.kind);
  c.basis.assign(static_cast<size_t>(mc) * c.n, 0.0);
  c.target.resize(c.n);
  c.base.resize(c.n);
  c.inv_r.resize(c.n);
  double row[kMaxCoefficients];
  for (int i = 0; i < c.n; ++i) {
    const int src = order[i];
    const glm::dvec3 fc = implicit::faceCoordinates(c.frame, local[src]);
    if (c.kind == FaceKind::kLateral) {
      fillMonomials(c.kind, 0.0, fc.x, row);
      c.target[i] = fc.y;
      c.base[i] = c.frame.base0 + c.frame.base1 * fc.x;
    } else {
      fillMonomials(c.kind, fc.x, fc.y, row);
      c.target[i] = fc.z;
      c.base[i] = 0.0;
    }
    for (int k = 0; k < mc; ++k)
      c.basis[static_cast<size_t>(k) * c.n + i] = row[k];
    c.inv_r[i] = 1.0 / radius[src];
  }

  const implicit::LocalBox clip = implicit::clipBox(primitive);
  if (c.kind == FaceKind::kLateral) {
    c.lo = 0.0;
    c.hi = implicit::kClipGrowth * std::max(primitive.radiusBottom(), primitive.radiusTop());
  } else {
    const glm::dvec3& nn = c.frame.n;
    const double centre = glm::dot(nn, clip.center - c.frame.origin);
    const double half =
        clip.half.x * std::abs(nn.x) + clip.half.y * std::abs(nn.y) + clip.half.z * std::abs(nn.z);
    c.lo = centre - half;
    c.hi = centre + half;
  }
  return c;
}

// d / R of a point at offset `target` along the face normal from the surface height h, the
// height clamped to the clip range [lo, hi], the result at most kSaturation (eq. 4's d / R_v).
inline double scaledDistance(double h, double lo, double hi, double target, double inv_r) {
  const double surface = h < lo ? lo : (h > hi ? hi : h);
  const double x = std::abs(target - surface) * inv_r;
  return x < kSaturation ? x : kSaturation;
}

// E (eq. 4) of the surface base + P, P with coefficients coef[0..k), over the cluster, summed in
// cluster order. Returns +inf as soon as the partial sum reaches `limit` after a block of kBlock
// points (terms are >= 0, so the sum only grows and such a surface cannot have E < limit); a
// returned value does not depend on `limit`.
double exponentialError(const Cluster& c, const double* coef, int k, double limit) {
  const double lo = c.lo, hi = c.hi;
  double sum = 0.0;
  double height[kBlock];
  for (int i0 = 0; i0 < c.n; i0 += kBlock) {
    const int m = std::min(kBlock, c.n - i0);
    const double* base = c.base.data() + i0;
    for (int j = 0; j < m; ++j)
      height[j] = base[j];
    for (int q = 0; q < k; ++q) {
      const double cq = coef[q];
      if (cq == 0.0) continue;
      const double* b = c.basis.data() + static_cast<size_t>(q) * c.n + i0;
      for (int j = 0; j < m; ++j)
        height[j] += cq * b[j];
    }
    const double* target = c.target.data() + i0;
    const double* inv_r = c.inv_r.data() + i0;
    // d / R, then the terms, in separate loops (both vectorize; with the clamp in the second, the
    // compiler would branch around a constant-folded exp).
    for (int j = 0; j < m; ++j)
      height[j] = scaledDistance(height[j], lo, hi, target[j], inv_r[j]);
    for (int j = 0; j < m; ++j)
      height[j] = 1.0 - expNegative(height[j]);
    for (int j = 0; j < m; ++j)
      sum += height[j];
    if (sum >= limit) return kInf;
  }
  return sum;
}

// d / R_i of cluster point i from the surface base + P (P with coefficients coef[0..k)), as
// exponentialError computes it, for one point.
double scaledOffset(const Cluster& c, const double* coef, int k, int i) {
  double h = c.base[i];
  for (int q = 0; q < k; ++q)
    h += coef[q] * c.basis[static_cast<size_t>(q) * c.n + i];
  return scaledDistance(h, c.lo, c.hi, c.target[i], c.inv_r[i]);
}

// Least squares min |A x - b| by Householder QR. `a` is m x k, column-major (a[j * m + i]), and is
// overwritten, as is b. False when a column's part outside the span of the previous ones is under
// kRankTolerance of its norm (or zero): the subset does not determine the polynomial.
bool solveLeastSquares(double* a, double* b, int m, int k, double* x) {
  double diag[kMaxCoefficients];
  for (int j = 0; j < k; ++j) {
    double* col = a + static_cast<size_t>(j) * m;
    double full2 = 0.0;
    for (int i = 0; i < m; ++i)
      full2 += col[i] * col[i];
    double tail2 = 0.0;
    for (int i = j; i < m; ++i)
      tail2 += col[i] * col[i];
    const double tail = std::sqrt(tail2);
    if (!(full2 > 0.0) || !(tail > kRankTolerance * std::sqrt(full2))) return false;
    const double alpha = col[j] > 0.0 ? -tail : tail;
    // v = col[j..m) - alpha e_j, stored in place; H = I - 2 v v^T / (v^T v).
    col[j] -= alpha;
    const double vtv = tail2 - 2.0 * alpha * (col[j] + alpha) + alpha * alpha;  // |v|^2
    diag[j] = alpha;
    auto reflect = [&](double* y) {
      double dot = 0.0;
      for (int i = j; i < m; ++i)
        dot += col[i] * y[i];
      const double f = 2.0 * dot / vtv;
      for (int i = j; i < m; ++i)
        y[i] -= f * col[i];
    };
    for (int jj = j + 1; jj < k; ++jj)
      reflect(a + static_cast<size_t>(jj) * m);
    reflect(b);
  }
  // R x = Q^T b: R's diagonal in diag, its upper part above the diagonal of a.
  for (int j = k - 1; j >= 0; --j) {
    double r = b[j];
    for (int jj = j + 1; jj < k; ++jj)
      r -= a[static_cast<size_t>(jj) * m + j] * x[jj];
    x[j] = r / diag[j];
    if (!std::isfinite(x[j])) return false;
  }
  return true;
}

// The admissibility test of beautify.h: coefficients finite and within kMaxCoefficientMagnitude,
// surface not wholly above or wholly below the clamp range over the face's patch.
bool admissible(const Cluster& c, const FacePolynomial& p) {
  const int k = implicit::coefficientCount(c.kind, p.degree);
  for (int q = 0; q < k; ++q) {
    const double v = p.coefficients[q];
    if (!std::isfinite(v) || std::abs(v) > implicit::kMaxCoefficientMagnitude) return false;
  }
  bool any_not_above = false, any_not_below = false, cuts_through = false;
  // `inner`: the primitive's mid-surface under this node (planar: the clip box's centre along the
  // normal; lateral: half the primitive's radius).
  auto visit = [&](double height, double inner) {
    any_not_above = any_not_above || height <= c.hi;
    any_not_below = any_not_below || height >= c.lo;
    cuts_through = cuts_through || height < inner;
  };
  if (c.kind == FaceKind::kLateral) {
    for (int i = 0; i < kPatchGridLateral; ++i) {
      const double t = -1.0 + 2.0 * i / (kPatchGridLateral - 1);
      const double base = c.frame.base0 + c.frame.base1 * t;
      visit(base + implicit::evaluateProfile(p, t, nullptr), 0.5 * base);
    }
  } else {
    const double mid = 0.5 * (c.lo + c.hi);
    for (int i = 0; i < kPatchGridPlanar; ++i) {
      const double s = -1.0 + 2.0 * i / (kPatchGridPlanar - 1);
      for (int j = 0; j < kPatchGridPlanar; ++j) {
        const double t = -1.0 + 2.0 * j / (kPatchGridPlanar - 1);
        visit(implicit::evaluatePlanar(p, s, t, nullptr, nullptr), mid);
      }
    }
  }
  return any_not_above && any_not_below && !cuts_through;
}

struct DegreeFit {
  bool found = false;
  FacePolynomial polynomial;
  double error = kInf;
};

// The admissible fit of degree `degree` with least E < limit over `trials` random subsets (the
// first one on ties); found = false when none has E < limit. `index` is the cluster's index
// permutation used for the draws (partial Fisher-Yates), carried between calls.
DegreeFit fitDegree(const Cluster& c, int degree, int trials, double limit, Rng& rng,
                    std::vector<int>& index) {
  DegreeFit best;
  const int k = implicit::coefficientCount(c.kind, degree);
  const int m = std::min(c.n, 2 * k);
  const int runs = m == c.n ? 1 : trials;
  std::vector<double> a(static_cast<size_t>(m) * k);
  std::vector<double> b(m);
  double x[kMaxCoefficients];
  for (int trial = 0; trial < runs; ++trial) {
    for (int i = 0; i < m; ++i) {
      if (m < c.n) {
        const int r = i + static_cast<int>(rng.below(static_cast<std::uint64_t>(c.n - i)));
        std::swap(index[i], index[r]);
      }
      const int p = index[i];
      for (int q = 0; q < k; ++q)
        a[static_cast<size_t>(q) * m + i] = c.basis[static_cast<size_t>(q) * c.n + p];
      b[i] = c.target[p] - c.base[p];
    }
    if (!solveLeastSquares(a.data(), b.data(), m, k, x)) continue;
    const double bound = std::min(limit, best.error);
    const double e = exponentialError(c, x, k, bound);
    if (!(e < bound)) continue;
    FacePolynomial poly;
    poly.degree = degree;
    for (int q = 0; q < k; ++q)
      poly.coefficients[q] = x[q];
    if (!admissible(c, poly)) continue;
    best.found = true;
    best.polynomial = poly;
    best.error = e;
  }
  return best;
}

// The degree loop of beautify.h for one face; fills `fit` and returns the face's polynomial.
// `planes`: G's flat faces in the primitive's local frame (merging.h).
FacePolynomial fitFace(const Cluster& c, const BeautifyOptions& options, Rng& rng, FaceFit& fit,
                       const std::function<bool(const FacePolynomial&)>& steep,
                       std::span<const SurfacePlane> planes) {
  FacePolynomial current;  // the primitive's own face
  const double zero = 0.0;
  double current_error = exponentialError(c, &zero, 1, kInf);
  fit.points = c.n;
  fit.degree = 1;
  fit.error_primitive = current_error;
  fit.error = current_error;
  fit.fitted = false;
  if (c.n < options.min_points) return current;

  std::vector<int> index(c.n);
  for (int i = 0; i < c.n; ++i)
    index[i] = i;
  const double floor = kErrorFloor * c.n;
  for (int degree = 1; degree <= options.max_degree; ++degree) {
    if (c.n < implicit::coefficientCount(c.kind, degree)) break;
    const double margin =
        degree == 1 ? floor : std::max(options.min_improvement * current_error, floor);
    const double limit = current_error - margin;
    if (!(limit > 0.0)) break;  // nothing can clear the bar
    const DegreeFit result = fitDegree(c, degree, options.trials, limit, rng, index);
    if (!result.found) {
      if (degree == 1) continue;  // the primitive's face stays the degree-1 surface
      break;
    }
    if (steep(result.polynomial)) break;  // the lower degree stays (see max_lipschitz)
    current = result.polynomial;
    current_error = result.error;
    fit.fitted = true;
    fit.degree = degree;
    fit.error = current_error;
  }
  if (c.kind != FaceKind::kPlanar || planes.empty()) return current;

  // Surface merging (merging.h): over the points S claims (d_S <= R_i), the plane of G of least E
  // under the bar, the first on ties.
  const int k = implicit::coefficientCount(c.kind, current.degree);
  const int k_plane = implicit::coefficientCount(c.kind, 1);
  std::vector<int> band;
  double band_error = 0.0;
  for (int i = 0; i < c.n; ++i) {
    const double x = scaledOffset(c, current.coefficients.data(), k, i);
    if (x > 1.0) continue;
    band.push_back(i);
    band_error += 1.0 - expNegative(x);
  }
  if (static_cast<int>(band.size()) < options.min_points) return current;
  const double min_cos = std::cos(options.merge_max_angle_degrees * (std::numbers::pi / 180.0));
  double best = (1.0 + options.merge_tolerance) * band_error + floor;
  int merged = -1;
  for (std::size_t p = 0; p < planes.size(); ++p) {
    const std::optional<FacePolynomial> poly = planeOnFace(c.frame, planes[p], min_cos);
    if (!poly) continue;
    double e = 0.0;
    for (std::size_t j = 0; j < band.size() && e < best; ++j)
      e += 1.0 - expNegative(scaledOffset(c, poly->coefficients.data(), k_plane, band[j]));
    if (!(e < best) || !admissible(c, *poly) || steep(*poly)) continue;
    best = e;
    current = *poly;
    merged = static_cast<int>(p);
  }
  if (merged >= 0) {
    fit.fitted = true;
    fit.degree = 1;
    fit.error = exponentialError(c, current.coefficients.data(), k_plane, kInf);
    fit.merged_plane = merged;
  }
  return current;
}

}  // namespace

Status validateBeautifyOptions(const BeautifyOptions& options) {
  if (options.trials < 1 || options.trials > 100000) {
    return invalid("beautify trials is " + std::to_string(options.trials) +
                   " (must be in [1, 100000])");
  }
  if (options.max_degree < implicit::kMinFaceDegree ||
      options.max_degree > implicit::kMaxFaceDegree) {
    return invalid("beautify max_degree is " + std::to_string(options.max_degree) +
                   " (must be in [1, 4])");
  }
  if (!(options.min_improvement >= 0.0 && options.min_improvement <= 1.0)) {
    return invalid("beautify min_improvement is " + std::to_string(options.min_improvement) +
                   " (must be in [0, 1])");
  }
  if (options.min_points < 1) {
    return invalid("beautify min_points is " + std::to_string(options.min_points) +
                   " (must be >= 1)");
  }
  if (!(options.max_lipschitz >= 1.0 && options.max_lipschitz <= 1e6)) {
    return invalid("beautify max_lipschitz is " + std::to_string(options.max_lipschitz) +
                   " (must be in [1, 1e6])");
  }
  if (!(options.merge_tolerance >= 0.0 && options.merge_tolerance <= 10.0)) {
    return invalid("beautify merge_tolerance is " + std::to_string(options.merge_tolerance) +
                   " (must be in [0, 10])");
  }
  if (!(options.merge_max_angle_degrees >= 0.0 && options.merge_max_angle_degrees <= 45.0)) {
    return invalid("beautify merge_max_angle_degrees is " +
                   std::to_string(options.merge_max_angle_degrees) + " (must be in [0, 45])");
  }
  return Status::Ok();
}

Result<implicit::Subvolume> beautify(const implicit::Primitive& primitive,
                                     std::span<const glm::dvec3> positions,
                                     std::span<const double> radius, Rng& rng,
                                     const BeautifyOptions& options, BeautifyReport* report,
                                     std::span<const SurfacePlane> planes) {
  COAB_TRY(validateBeautifyOptions(options));
  if (Status s = implicit::validatePrimitive(primitive); !s.ok()) {
    return s.error().withContext("beautify");
  }
  if (positions.size() != radius.size()) {
    return invalid("beautify: " + std::to_string(positions.size()) + " positions but " +
                   std::to_string(radius.size()) + " radii");
  }
  for (size_t i = 0; i < positions.size(); ++i) {
    const glm::dvec3& x = positions[i];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) {
      return invalid("beautify: position " + std::to_string(i) + " is not finite");
    }
    if (!(std::isfinite(radius[i]) && radius[i] > 0.0)) {
      return invalid("beautify: radius " + std::to_string(i) + " is not finite and positive");
    }
  }

  // Gather and assign (local coordinates in the orthonormalized frame, as evaluateSubvolume).
  const int faces = implicit::faceCount(primitive.type);
  const implicit::Frame frame = implicit::orthonormalized(primitive.frame);
  std::array<std::vector<glm::dvec3>, implicit::kMaxFaces> local;
  std::array<std::vector<double>, implicit::kMaxFaces> radii;
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!(implicit::signedDistance(primitive, positions[i]) <= radius[i])) continue;
    const glm::dvec3 q = frame.toLocal(positions[i]);
    int nearest = 0;
    double nearest_distance = kInf;
    for (int f = 0; f < faces; ++f) {
      const double d = patchDistance(primitive, f, q);
      if (d < nearest_distance) {
        nearest_distance = d;
        nearest = f;
      }
    }
    // A height field over the face's patch: a point whose face coordinates fall outside the
    // patch's parameter range (|s|, |t| > 1; lateral faces |t| > 1) lies beyond the face's edge,
    // next to a neighbouring face's region, and would only bend the polynomial where the face does
    // not exist (a quartic fitted beyond a leg's end face twisted the whole end).
    const glm::dvec3 fc = implicit::faceCoordinates(implicit::faceFrame(primitive, nearest), q);
    const bool lateral = implicit::faceKind(primitive.type, nearest) == FaceKind::kLateral;
    if (std::abs(fc.x) > 1.0 || (!lateral && std::abs(fc.y) > 1.0)) continue;
    local[nearest].push_back(q);
    radii[nearest].push_back(radius[i]);
  }

  std::vector<SurfacePlane> local_planes(planes.size());
  for (size_t i = 0; i < planes.size(); ++i)
    local_planes[i] = planeToLocal(planes[i], frame);

  // One stream per face from one draw of the caller's generator.
  const Rng base(rng.next());
  implicit::Subvolume result = implicit::Subvolume::fromPrimitive(primitive);
  BeautifyReport out;
  for (int f = 0; f < faces; ++f) {
    Rng face_rng = base.split(static_cast<std::uint64_t>(f));
    const Cluster cluster = makeCluster(primitive, f, local[f], radii[f], face_rng);
    // The face's Lipschitz bound over the clip box (subvolume.h), with this polynomial in place.
    auto steep = [&](const FacePolynomial& polynomial) {
      implicit::Subvolume trial = implicit::Subvolume::fromPrimitive(primitive);
      trial.faces[f] = polynomial;
      Result<implicit::CompiledSubvolume> cs = implicit::compileSubvolume(trial);
      return !cs.ok() || cs->faces[f].lipschitz > options.max_lipschitz;
    };
    result.faces[f] = fitFace(cluster, options, face_rng, out.faces[f], steep, local_planes);
    out.gathered += cluster.n;
    out.merged += out.faces[f].merged_plane >= 0 ? 1 : 0;
  }
  if (Status s = implicit::validateSubvolume(result); !s.ok()) {
    // Cannot happen: every kept fit passed the same checks (admissible()).
    return makeError(ErrorCode::kInternal,
                     "beautify produced an invalid subvolume: " + s.error().message);
  }
  if (report) *report = out;
  return result;
}

}  // namespace coab::abstraction
