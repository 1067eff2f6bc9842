// Helpers shared by the implicit-representation tests: the example spectra, a seeded generator
// of random valid elements and spectra, mesh checks (closed and consistently oriented, point to
// mesh distance) and a tiny deterministic random source.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "coab/implicit/spectrum.h"
#include "coab/implicit/spectrum_file.h"

namespace coab::implicit::testing {

inline std::filesystem::path examplesDir() {
  return COAB_EXAMPLES_DIR;
}
inline std::filesystem::path badCorpusDir() {
  return std::filesystem::path(COAB_TEST_DATA_DIR) / "bad" / "coab";
}

inline Spectrum loadExample(const std::string& name) {
  Result<Spectrum> s = readSpectrum(examplesDir() / name);
  if (!s.ok()) throw std::runtime_error(s.error().message);
  return std::move(s).value();
}

class Rng {
 public:
  explicit Rng(std::uint32_t seed) : engine_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(engine_); }
  bool coin(double p = 0.5) { return uniform(0.0, 1.0) < p; }
  glm::dvec3 inBox(const glm::dvec3& lo, const glm::dvec3& hi) {
    return {uniform(lo.x, hi.x), uniform(lo.y, hi.y), uniform(lo.z, hi.z)};
  }
  glm::dvec3 unitVector() {
    for (;;) {
      const glm::dvec3 v = inBox(glm::dvec3(-1.0), glm::dvec3(1.0));
      const double len = glm::length(v);
      if (len > 0.1 && len <= 1.0) return v / len;
    }
  }
  // A uniformly random rotation (normalized random quaternion).
  glm::dmat3 rotation() {
    glm::dquat q(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    while (glm::length(q) < 0.1)
      q = glm::dquat(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), 1);
    return glm::mat3_cast(glm::normalize(q));
  }
  std::mt19937& engine() { return engine_; }

 private:
  std::mt19937 engine_;
};

// A random primitive of `type` with extents in [0.1, 0.4], centred within `spread` of the origin.
inline Primitive randomPrimitive(Rng& rng, PrimitiveType type, double spread = 0.2) {
  Frame f;
  f.origin = rng.inBox(glm::dvec3(-spread), glm::dvec3(spread));
  f.axes = rng.rotation();
  switch (type) {
    case PrimitiveType::kBox:
      return Primitive::box(f,
                            {rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.4)});
    case PrimitiveType::kTriangularPrism: {
      for (;;) {
        std::array<glm::dvec2, 3> q;
        for (auto& c : q)
          c = {rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4)};
        const double twice_area =
            (q[1].x - q[0].x) * (q[2].y - q[0].y) - (q[1].y - q[0].y) * (q[2].x - q[0].x);
        if (std::abs(twice_area) < 0.05) continue;
        if (twice_area < 0) std::swap(q[1], q[2]);
        return Primitive::triangularPrism(f, q, rng.uniform(0.1, 0.4));
      }
    }
    case PrimitiveType::kCylinder:
      return Primitive::cylinder(f, rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.4));
    case PrimitiveType::kTruncatedCone:
      return Primitive::truncatedCone(f, rng.uniform(0.1, 0.4),
                                      rng.coin(0.2) ? 0.0 : rng.uniform(0.05, 0.4),
                                      rng.uniform(0.1, 0.4));
  }
  return {};
}

// A positive element holding the basic primitive.
inline Element elementOf(const Primitive& p) {
  Element e;
  e.subvolume = Subvolume::fromPrimitive(p);
  return e;
}

// Random face polynomials: degree 1..4, coefficients up to `magnitude` (frame units) so that the
// faces bend visibly but stay mostly inside the clip box.
inline void randomizeFaces(Rng& rng, Subvolume& sv, double magnitude) {
  for (int f = 0; f < faceCount(sv.primitive.type); ++f) {
    FacePolynomial& p = sv.faces[f];
    p = FacePolynomial{};
    p.degree = rng.integer(1, 4);
    const int n = coefficientCount(faceKind(sv.primitive.type, f), p.degree);
    for (int k = 0; k < n; ++k)
      p.coefficients[k] = rng.uniform(-magnitude, magnitude);
  }
}

inline Element randomElement(Rng& rng, bool first, double face_magnitude = 0.03) {
  Element e;
  const auto type = static_cast<PrimitiveType>(rng.integer(0, kPrimitiveTypeCount - 1));
  e.subvolume = Subvolume::fromPrimitive(randomPrimitive(rng, type));
  if (rng.coin(0.7)) randomizeFaces(rng, e.subvolume, face_magnitude);
  e.sign = first || rng.coin(0.6) ? Sign::kPositive : Sign::kNegative;
  e.blend_radius = rng.coin(0.5) ? 0.0 : rng.uniform(0.0, 0.1);
  if (rng.coin(0.3)) {
    e.mirrored = true;
    e.mirror.normal = rng.unitVector();
    e.mirror.offset = rng.uniform(-0.1, 0.1);
  }
  quantizeToFloat32(e);
  // Rounding may leave a frame slightly off orthonormal: still well within kFrameTolerance.
  return e;
}

inline Spectrum randomSpectrum(Rng& rng, int levels, int first_level_elements) {
  Spectrum s;
  s.source = "random spectrum";
  s.transform.scale = rng.uniform(0.5, 3.0);
  s.transform.offset = rng.inBox(glm::dvec3(-5.0), glm::dvec3(5.0));
  s.bbox.min = glm::dvec3(-0.5);
  s.bbox.max = glm::dvec3(0.5);
  s.levels.resize(static_cast<std::size_t>(levels));
  for (int l = 0; l < levels; ++l) {
    const int n = l == 0 ? first_level_elements : 1;
    for (int e = 0; e < n; ++e)
      s.levels[static_cast<std::size_t>(l)].elements.push_back(
          randomElement(rng, l == 0 && e == 0));
  }
  quantizeToFloat32(s);
  return s;
}

// Why a mesh is not closed and consistently oriented, or "" when it is: every directed edge
// (a, b) of a triangle must occur exactly once, and its reverse (b, a) exactly once.
inline std::string closednessProblem(const std::vector<glm::uvec3>& triangles) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const glm::uvec3& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a == b) return "a triangle repeats a vertex";
      ++directed[{a, b}];
    }
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1) return "directed edge used " + std::to_string(count) + " times";
    const auto it = directed.find({edge.second, edge.first});
    if (it == directed.end()) return "edge with a single triangle (a hole)";
  }
  return "";
}

// Distance from p to triangle (a, b, c).
inline double pointTriangleDistance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                                    const glm::dvec3& c) {
  auto segment = [](const glm::dvec3& q, const glm::dvec3& s0, const glm::dvec3& s1) {
    const glm::dvec3 d = s1 - s0;
    const double len2 = glm::dot(d, d);
    const double t = len2 > 0 ? std::clamp(glm::dot(q - s0, d) / len2, 0.0, 1.0) : 0.0;
    return glm::length(q - (s0 + t * d));
  };
  const glm::dvec3 n = glm::cross(b - a, c - a);
  const double n2 = glm::dot(n, n);
  if (n2 > 0) {
    const double dist = glm::dot(p - a, n) / std::sqrt(n2);
    const glm::dvec3 q = p - dist * n / std::sqrt(n2);
    const bool inside = glm::dot(glm::cross(b - a, q - a), n) >= 0 &&
                        glm::dot(glm::cross(c - b, q - b), n) >= 0 &&
                        glm::dot(glm::cross(a - c, q - c), n) >= 0;
    if (inside) return std::abs(dist);
  }
  return std::min({segment(p, a, b), segment(p, b, c), segment(p, c, a)});
}

inline double pointMeshDistance(const glm::dvec3& p, const std::vector<glm::vec3>& positions,
                                const std::vector<glm::uvec3>& triangles) {
  double best = std::numeric_limits<double>::infinity();
  for (const glm::uvec3& t : triangles) {
    const glm::dvec3 a(positions[t.x]), b(positions[t.y]), c(positions[t.z]);
    // Cheap rejection by the distance to the first corner minus the triangle's size.
    const double reach = std::max(glm::length(b - a), glm::length(c - a));
    if (glm::length(p - a) - reach > best) continue;
    best = std::min(best, pointTriangleDistance(p, a, b, c));
  }
  return best;
}

inline double meshArea(const std::vector<glm::vec3>& positions,
                       const std::vector<glm::uvec3>& triangles) {
  double area = 0.0;
  for (const glm::uvec3& t : triangles) {
    const glm::dvec3 a(positions[t.x]), b(positions[t.y]), c(positions[t.z]);
    area += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return area;
}

}  // namespace coab::implicit::testing
