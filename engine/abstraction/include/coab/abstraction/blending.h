// Blending where a natural continuity is found (paper section 3.3.2, "surface blending and
// merging"; DESIGN.md section 4). The paper decides "if a natural continuity across candidate
// surfaces exists using the vertices the surfaces claim at that instance" and then blends by a
// partition of unity (Ohtake et al. 2005). Here the blend is geometry.h's smooth minimum (or
// maximum, for a negative element) with radius k, and the decision is a fit to those points:
//
// Junction. The points of M that both surfaces claim: within R_i of G's surface before the element
// and within R_i of the element's surface (first-order distances, incremental_field.h).
//
// Error. For a blend radius k, E(k) = sum over the junction of 1 - exp(-d_k(x_i) / R_i), d_k the
// first-order distance from x_i to the surface of G with the element folded in at radius k: eq. 4's
// error, as beautification (beautify.h) scores a face. Radii tried: k = c * R for c in `ladder`,
// R the mean R_i of the junction.
//
// Rule. The element is blended at the k of least error when E(k) <= (1 - min_improvement) E(0),
// the 10% rule eq. 4's degrees use; otherwise it stays sharp (k = 0). A junction of fewer than
// `min_junction_points` points is kept sharp. Where the model has a crease (a chair leg under its
// seat) the sharp junction fits the points and blending moves the surface away from them; where
// the model's surface runs on smoothly from one part to the next (a bottle's shoulder, a fillet)
// the points lie off the sharp crease and a blend of about the fillet's size brings them back.
//
// A blend changes G only where both fields are within k of each other near both surfaces, and
// never by more than k / 4 (geometry.h).
#pragma once

#include <array>
#include <span>

#include <glm/vec3.hpp>

#include "coab/abstraction/incremental_field.h"
#include "coab/core/result.h"
#include "coab/implicit/geometry.h"

namespace coab::abstraction {

struct BlendOptions {
  bool enabled = true;
  // Radii tried, in units of the junction's mean influence radius R; each in (0, 16].
  std::array<double, 4> ladder = {0.5, 1.0, 2.0, 4.0};
  // Least fractional drop of E against the sharp junction to blend; in [0, 1).
  double min_improvement = 0.1;
  // Fewest junction points to consider a blend; in [1, 1,000,000].
  int min_junction_points = 16;
};

// Errors: kInvalidArgument naming the option and its range.
Status validateBlendOptions(const BlendOptions& options);

struct BlendChoice {
  double radius = 0.0;       // k chosen; 0 = sharp
  int junction_points = 0;   // points both surfaces claim
  double sharp_error = 0.0;  // E(0) over the junction
  double error = 0.0;        // E at the chosen radius (= sharp_error when sharp)
};

// The blend radius of `element` joining the geometry whose values at `points` are `before` (F_G
// and the defining term's gradient norm, as the builder caches them; f = +infinity: G empty).
// `radius` holds R_i. The element's own blend_radius is ignored. `direct`, when not empty, holds
// subvolumeSample of the element's subvolume at every point (the builder has them from the sign
// test): the same values, so the same choice, without evaluating them again. Spans of equal length
// (else kInvalidArgument); an empty G, a disabled option or a junction under min_junction_points
// gives radius 0. Errors: validateBlendOptions, those of implicit::compileSubvolume.
Result<BlendChoice> chooseBlendRadius(std::span<const glm::dvec3> points,
                                      std::span<const double> radius,
                                      std::span<const FieldSample> before,
                                      const implicit::Element& element, const BlendOptions& options,
                                      std::span<const FieldSample> direct = {});

}  // namespace coab::abstraction
