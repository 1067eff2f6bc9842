// Primitive beautification (paper section 3.3.1, eq. 4; DESIGN.md section 5, step 7): each face of
// the winning basic primitive becomes a polynomial height field (implicit/face.h) of degree 1..4
// fitted to the points that face claims.
//
// Gathering. The points inside the primitive, or whose influence sphere meets its surface:
// implicit::signedDistance(primitive, x_i) <= R_i.
//
// Assignment. Each gathered point goes to its nearest face (cluster Psi_f): the face whose patch
// of the basic (unbeautified) primitive is nearest to it in Euclidean distance (a box face is its
// rectangle, a prism side its rectangle, a cap its triangle or disk, a lateral face the slanted
// segment in the meridian half-plane). A point deep inside goes to its nearest face as well; on
// ties the face that comes first in face.h's order wins. A point whose face coordinates lie
// outside the face's parameter range (planar |s| > 1 or |t| > 1, lateral |t| > 1) is beyond the
// face's edge and joins no cluster: fitted there, a quartic bent a chair leg's whole end face.
//
// Error (eq. 4). For a surface S of face f,
//     E(S) = sum_{v in Psi_f} 1 - exp(-d(v, S) / R_v),
// d(v, S) the absolute offset of v from S along the face normal, in face coordinates (face.h):
// planar |w - P(s, t)|, lateral |rho - R(t)| with R(t) = base0 + base1 t + P(t). The paper's eq. 4
// has exp(-d); dividing by the point's influence radius makes E scale-free (DESIGN.md step 7).
// The surface height is clamped to the clip box (implicit/subvolume.h, kClipGrowth) before d is
// taken, because F_s is clipped there: a planar P(s, t) to the clip box's extent along the face
// normal, [n.(c - o) - sum_k h_k |n_k|, n.(c - o) + sum_k h_k |n_k|] (c, h: the clip box's centre
// and half extents, o: the face origin; exact for faces whose normal is a local axis, a superset
// for a prism's side), a radius profile R(t) to [0, kClipGrowth * max radius] (the clip box's
// inscribed radius; in its corners the box reaches further). So E scores the surface F_s
// actually has, and a face gains nothing from running out of the clip box.
//
// Fitting, for each face with |Psi_f| >= min_points. The primitive's own face (degree 1, all
// coefficients zero, error E_0) is the first degree-1 hypothesis. For d = 1, 2, ..., max_degree,
// with k = coefficientCount(kind, d) coefficients (3, 6, 10, 15 planar; 2, 3, 4, 5 lateral):
//   - stop when |Psi_f| < k;
//   - `trials` times: draw m = min(|Psi_f|, 2k) points of Psi_f without replacement (m >= k), and
//     solve the least-squares problem w_i = P(s_i, t_i) (lateral: rho_i - base0 - base1 t_i =
//     P(t_i)) by Householder QR; a subset whose design matrix is numerically rank deficient (a
//     column's part outside the span of the previous columns under 1e-7 of its norm) gives no fit.
//     When m == |Psi_f| every subset is the whole cluster and one trial is made;
//   - a fit is admissible when its coefficients are finite with magnitude <= 1e6 (what
//     implicit::validateSubvolume demands) and its surface is not wholly outside the clip box over
//     the face's patch: on a 9 x 9 grid of (s, t) in [-1, 1]^2 (lateral: 33 values of t in
//     [-1, 1]) the height is neither above the clamp range at every node (the face would be
//     inactive) nor below it at every node (the face would cut the subvolume away), and at no node
//     below the primitive's mid-surface (planar: the clip box's centre along the normal; lateral:
//     half the primitive's radius): a face may move in at most halfway through the primitive, so
//     that a wavy fit on one side of a thin slab (a chair back) never cuts holes through it;
//   - the admissible fit of least E is degree d's result (the first one on ties). Degree d is taken
//     when its E is below the current surface's E by more than max(min_improvement * E, 1e-9 *
//     |Psi_f|) (for d = 1, by more than 1e-9 * |Psi_f|: the 10% rule is between degrees, and the
//     primitive's face is a degree-1 surface); otherwise the current surface is kept and the loop
//     ends (for d = 1 the loop goes on to d = 2 against the primitive's face). The floor
//     1e-9 * |Psi_f| (a mean offset of 1e-9 R) keeps rounding noise on exact data from counting
//     as an improvement.
// So the kept surface is never worse than the primitive's face: a face whose points no fit
// matches better keeps the primitive's plane (degree 1, zero coefficients).
//
// Surface merging (merging.h): when `planes` (the flat faces of G) is not empty, a planar face
// with |Psi_f| >= min_points, at least min_points of them within R_i of the surface S the degree
// loop kept (the set B), then tries each plane within merge_max_angle_degrees of its normal as a
// degree-1 surface and takes the one of least E over B when E_B(plane) < (1 + merge_tolerance)
// E_B(S) + 1e-9 |Psi_f|, and the plane is admissible and not too steep (as a fit must be). The
// face's reported error is then E of the plane over all of Psi_f.
//
// Randomness: beautify draws exactly one number from `rng` and derives one independent stream per
// face from it (Rng::split), used to shuffle the cluster (the order E is summed in) and to draw
// the subsets. Deterministic for (inputs, rng state): the same bits on every run.
//
// Cost: E is summed in blocks over a precomputed monomial table, and a trial is abandoned as soon
// as its partial sum cannot beat the best so far (nor the bar the degree must clear), which leaves
// the result unchanged.
#pragma once

#include <array>
#include <span>

#include <glm/vec3.hpp>

#include "coab/abstraction/merging.h"
#include "coab/core/random.h"
#include "coab/core/result.h"
#include "coab/implicit/subvolume.h"

namespace coab::abstraction {

struct BeautifyOptions {
  int trials = 200;              // random subsets per face and degree; in [1, 100000]
  int max_degree = 4;            // in [1, 4]
  double min_improvement = 0.1;  // relative decrease of E needed to take the next degree; [0, 1]
  int min_points = 8;            // a face with fewer points keeps the primitive's plane; >= 1
  // Steepest face allowed: a fit whose face Lipschitz bound over the clip box (subvolume.h:
  // sqrt(1 + slope^2)) exceeds this is not taken, and the lower degree stays. A steep height
  // field is no longer a face (it folds back over the patch), and one steep face would make G's
  // global bound L_G, and every distance estimate and ray-marching step divided by it, useless
  // (a chair leg's quartic end face measured L = 170,000). 3 allows slopes up to 70 degrees.
  double max_lipschitz = 3.0;  // in [1, 1e6]
  // Surface merging (merging.h): a face is merged onto a plane of G whose E over the points the
  // face's own surface claims is under (1 + this) times that surface's; in [0, 10]. 0.1: the 10%
  // rule of the degrees.
  double merge_tolerance = 0.1;
  // Planes more than this from the face's orientation are not tried; in [0, 45].
  double merge_max_angle_degrees = 10.0;
};

// Ok when every option is in its range (above). Errors: kInvalidArgument naming the option.
Status validateBeautifyOptions(const BeautifyOptions& options);

struct FaceFit {
  int points = 0;                // |Psi_f|
  int degree = 1;                // degree of the face's final polynomial
  double error = 0.0;            // E of the face's final surface (error_primitive when !fitted)
  double error_primitive = 0.0;  // E of the primitive's own (unbeautified) face
  // true: the face holds a fitted (or merged) polynomial. false: it kept the primitive's plane,
  // because it had fewer than min_points points (points < min_points) or because no admissible
  // fit or plane had a lower E than the primitive's face.
  bool fitted = false;
  int merged_plane = -1;  // index into `planes` of the plane the face was merged onto; -1: none
};

struct BeautifyReport {
  std::array<FaceFit, implicit::kMaxFaces> faces{};  // faceCount(primitive.type) used
  int gathered = 0;  // points gathered over all faces (the sum of faces[f].points)
  int merged = 0;    // faces merged onto a plane of G
};

// The beautified subvolume of `primitive` from the points (normalized frame) and their influence
// radii R_i (radius[i] belongs to positions[i]), its planar faces merged onto `planes` (the flat
// faces of G in the points' frame, merging.h; empty: no merging) where the rule above says so.
// The result passes implicit::validateSubvolume;
// faces that were not fitted are at their default (degree 1, zero coefficients), so with no
// points the result is Subvolume::fromPrimitive(primitive). `report`, when given, is overwritten
// on success (left as it was on an error).
// Errors: kInvalidArgument (sizes differ, a position not finite, a radius not finite and > 0,
// invalid primitive or options).
Result<implicit::Subvolume> beautify(const implicit::Primitive& primitive,
                                     std::span<const glm::dvec3> positions,
                                     std::span<const double> radius, Rng& rng,
                                     const BeautifyOptions& options = {},
                                     BeautifyReport* report = nullptr,
                                     std::span<const SurfacePlane> planes = {});

}  // namespace coab::abstraction
