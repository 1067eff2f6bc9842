// Global reflective symmetry planes of a model (paper section 3.2: "we first extract global
// symmetry planes ... and establish these constraints"; DESIGN.md section 5, step 10).
//
// Candidate planes: through the centroid of M (weighted by A_i), normal to each of the three frame
// axes and to the three principal axes of M's weighted covariance. A plane is scored on the
// surface points: the fraction (by weight) of points whose mirror image lies within `tolerance`
// (default 1% of the model's diagonal, which is 1 in the normalized frame) of M's surface. A plane
// with score >= `min_score` (0.9) is a symmetry plane.
//
// M's surface is what M's points stand for: each point with a unit normal stands for the disk of
// radius `tolerance` around it in its tangent plane (a point without one: for itself), and the
// distance from a mirrored point to M is its distance to the nearest such disk (exact, by an exact
// uniform grid of M, fidelity.h). Why disks: the distance to the nearest *point* of M also counts
// the gaps between samples, so an exact symmetry scores only about 1 - exp(-n pi tol^2 / A) (n
// points on a surface of area A in the normalized frame): 0.993 for a model of area 1.25 at
// n = 20,000, 0.88 for one of area 3 (under min_score), 0.87 for area 1.25 at n = 8,000. With the
// disks it is about 1 - exp(-4 n pi tol^2 / A): above 0.999 in all three cases.
//
// Each candidate that scores at least min_score / 2 on a spread subset of M is also refined by
// point-to-plane ICP on mirrored correspondences (it needs M's normals; without them the raw
// candidates are used), since an axis-based candidate is exact only for an axis-aligned model or an
// exactly symmetric sample (on real models the principal axes are off by up to a degree). Raw and
// refined planes whose normals are within 1 degree count as one plane, represented by the one with
// the lowest mean_distance. Deterministic for the input (no random choice).
#pragma once

#include <vector>

#include "coab/abstraction/point_set.h"
#include "coab/implicit/geometry.h"

namespace coab::abstraction {

struct SymmetryOptions {
  double tolerance = 0.01;  // mirrored point within this distance (normalized frame units); > 0
  double min_score = 0.9;   // weighted fraction of points that must mirror onto M; in [0, 1]
};

struct SymmetryPlane {
  implicit::MirrorPlane plane;  // unit normal, its largest-magnitude component positive
  double score = 0.0;           // weighted fraction of mirrored points within tolerance
  // Weighted mean over M of min(distance from the mirrored point to M, tolerance), each distance
  // resolved to 1% of the tolerance: a continuous measure that tells nearly equal planes apart
  // where the score cannot (lower is better).
  double mean_distance = 0.0;
};

// The symmetry planes with score >= min_score, best score first (ties: lower mean_distance, then
// the candidate order above), no two with normals within 1 degree. Empty when there is none, or
// for invalid input: positions and weights of different sizes or empty, a non-finite position, a
// weight not finite >= 0, zero total weight, options out of range. Cost: a few passes of
// grid queries over M (30-80 ms for 20,000 points on the chairs of scenes/default).
std::vector<SymmetryPlane> findSymmetryPlanes(const PointSet& points,
                                              const SymmetryOptions& options = {});

// The score of one plane, as above (the normal need not be unit; it is normalized). 0 for invalid
// input (as above, or a zero or non-finite plane, a tolerance not finite > 0).
double symmetryScore(const PointSet& points, const implicit::MirrorPlane& plane, double tolerance);

}  // namespace coab::abstraction
