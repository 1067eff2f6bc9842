// Surface merging (paper section 3.3.2, "surface blending and merging"; DESIGN.md section 5,
// "blend/merge into G"). The paper merges two neighbouring surfaces "when the edges of two
// neighboring surfaces are in close proximity and thus can be reduced to one" (the hood-roof
// boundary of its figure 10) and gives no test. Here a face of a new subvolume is merged onto a
// flat face of G when the points the face claims cannot tell the two planes apart:
//
// Planes. The flat faces of G: every planar face of degree 1 of every element of G, and of its
// mirror image for a mirrored pair (flatFacePlanes). Curved faces are not merge targets.
//
// Rule (applied by beautify, beautify.h). After a planar face's degree loop has chosen its surface
// S, let B be the points of its cluster Psi_f that S claims (within R_i of S) and E_B eq. 4's error
// summed over B only. Each plane of G whose normal is within max_angle of the face's normal
// (either orientation) is written as the face's degree-1 polynomial (planeOnFace); the face takes
// the plane of least E_B when
//     E_B(plane) < (1 + tolerance) E_B(S) + 1e-9 |Psi_f|,
// the 10% rule of eq. 4's degrees read the other way: the simpler description (one surface where
// there were two) is kept unless the face's own fit is better by more than 10% on the points it
// claims. The plane must pass the same admissibility and steepness checks as a fit. B leaves out
// the points of Psi_f far from S (inside the primitive, or on other parts of the model): each
// adds about 1 to E whatever the surface, so over all of Psi_f 10% of E let through a plane well
// off the face's own points (tests/abstraction/test_merging.cpp: 50 points 2 R inside let a plane
// 0.04 R off all 80 of the face's points pass). A step the model really has keeps its faces apart,
// since the points S claims lie off the other plane by more than the fit's scatter; a face fitted
// a little off the plane of a surface it continues, because its points also hold those of a
// neighbouring surface, is snapped onto that plane and the sliver between them disappears.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/implicit/face.h"
#include "coab/implicit/geometry.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction {

// The plane normal . x = offset (unit normal), in the frame of the points.
struct SurfacePlane {
  glm::dvec3 normal{0.0, 0.0, 1.0};
  double offset = 0.0;
};

// The planes of the flat faces of `elements`, in element order, then face order (face.h), the
// mirror image of a mirrored element's face right after it. Faces of degree >= 2 and lateral
// faces are left out; so is an element that does not compile (it cannot be part of G).
std::vector<SurfacePlane> flatFacePlanes(std::span<const implicit::Element> elements);

// `plane` in the local coordinates of `frame` (an orthonormal frame: implicit::orthonormalized).
SurfacePlane planeToLocal(const SurfacePlane& plane, const implicit::Frame& frame);

// The degree-1 polynomial of the planar face with frame `face` (face.h) whose surface w = P(s, t)
// is the plane `local` (primitive-local coordinates): P = c0 + c1 s + c2 t with
//     c0 = (c - m.o) / (m.n),  c1 = -scale_u (m.u) / (m.n),  c2 = -scale_v (m.v) / (m.n),
// m, c the plane's normal and offset, o, u, v, n the face's frame: substituting
// p = o + s scale_u u + t scale_v v + w n into m.p = c and solving for w. Empty when the face is
// lateral or |m.n| < min_cos - 1e-12 (the plane is more than acos(min_cos) from the face's
// orientation; 1e-12 for rounding).
std::optional<implicit::FacePolynomial> planeOnFace(const implicit::FaceFrame& face,
                                                    const SurfacePlane& local, double min_cos);

}  // namespace coab::abstraction
