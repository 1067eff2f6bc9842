// Surface merging (paper section 3.3.2, Yumer and Kara 2012: "surface merging is applied when the
// edges of two neighboring surfaces are in close proximity and thus can be reduced to one"): the
// flat faces of the abstraction as planes, and a plane written as a face's degree-1 polynomial.
// The decision itself is beautify's (beautify.cpp), where the face's cluster and its eq. 4 error
// are; merging.h states the rule.
#include "coab/abstraction/merging.h"

#include <cmath>

#include <glm/geometric.hpp>

#include "coab/implicit/subvolume.h"

namespace coab::abstraction {

namespace {

// The world plane of a compiled planar face of degree 1, w = c0 + c1 s + c2 t in face coordinates.
// With s = u.(p - o) / scale_u, t = v.(p - o) / scale_v and w = n.(p - o), the surface is
// N.(p - o) = c0 with N = n - (c1 / scale_u) u - (c2 / scale_v) v: through o + c0 n (u, v, n are
// orthonormal), normal N.
SurfacePlane worldPlane(const implicit::CompiledSubvolume& sv, const implicit::CompiledFace& f) {
  const glm::dvec3 n_local = f.n - (f.c[1] * f.inv_scale_u) * f.u - (f.c[2] * f.inv_scale_v) * f.v;
  const glm::dvec3 point = sv.frame.toWorld(f.origin + f.c[0] * f.n);
  const glm::dvec3 normal = glm::normalize(sv.frame.directionToWorld(n_local));
  return {normal, glm::dot(normal, point)};
}

SurfacePlane mirrored(const SurfacePlane& p, const implicit::MirrorPlane& m) {
  const glm::dvec3 normal = p.normal - 2.0 * glm::dot(p.normal, m.normal) * m.normal;
  const glm::dvec3 point = m.reflect(p.offset * p.normal);
  return {normal, glm::dot(normal, point)};
}

}  // namespace

std::vector<SurfacePlane> flatFacePlanes(std::span<const implicit::Element> elements) {
  std::vector<SurfacePlane> planes;
  for (const implicit::Element& e : elements) {
    Result<implicit::CompiledSubvolume> sv = implicit::compileSubvolume(e.subvolume);
    if (!sv.ok()) continue;
    for (int i = 0; i < sv->face_count; ++i) {
      const implicit::CompiledFace& f = sv->faces[i];
      if (f.kind != implicit::FaceKind::kPlanar || f.degree != 1) continue;
      const SurfacePlane p = worldPlane(*sv, f);
      planes.push_back(p);
      if (e.mirrored) planes.push_back(mirrored(p, e.mirror));
    }
  }
  return planes;
}

SurfacePlane planeToLocal(const SurfacePlane& plane, const implicit::Frame& frame) {
  // n.(origin + A p) = c  <=>  (A^T n).p = c - n.origin, and A^T n is a unit vector (A a rotation).
  return {glm::transpose(frame.axes) * plane.normal,
          plane.offset - glm::dot(plane.normal, frame.origin)};
}

std::optional<implicit::FacePolynomial> planeOnFace(const implicit::FaceFrame& face,
                                                    const SurfacePlane& local, double min_cos) {
  if (face.kind != implicit::FaceKind::kPlanar) return std::nullopt;
  const glm::dvec3& m = local.normal;
  const double mn = glm::dot(m, face.n);
  if (!(std::abs(mn) >= min_cos - 1e-12)) return std::nullopt;  // 1e-12: rounding of m and n
  implicit::FacePolynomial p;
  p.degree = 1;
  p.coefficients[0] = (local.offset - glm::dot(m, face.origin)) / mn;
  p.coefficients[1] = -face.scale_u * glm::dot(m, face.u) / mn;
  p.coefficients[2] = -face.scale_v * glm::dot(m, face.v) / mn;
  return p;
}

}  // namespace coab::abstraction
