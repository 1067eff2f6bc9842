// The candidate pool (paper section 3.3.1, "Basic Primitive Fit"; DESIGN.md section 5, step 5):
// basic primitives built from points of M drawn with probability P (eq. 1).
//
// Constructions (a, b, c, d: successive draws; n_a the drawn point's normal):
//  kPaperBox           the paper's rectangular prism: a is a base corner, b - a the height
//                      vector and base normal; c and d projected onto the base plane through a
//                      give two edge vectors from a, orthogonalized (the second against the first).
//  kPaperPrism         the paper's triangular prism: the same, the two base vectors kept as they
//                      are (the base triangle is a, a + e1, a + e2).
//  kOrientedBox        DESIGN.md's oriented box: axes from n_a and n_b (n_b orthogonalized against
//                      n_a; their cross product the third), the box the smallest one on those axes
//                      holding a, b, c and d, so that faces lie on drawn points.
//  kRoofPrism          DESIGN.md's roof prism: the planes through a and b with normals n_a and n_b
//                      meet in a ridge along n_a x n_b; the cross-section is bounded by them and by
//                      the base plane through c normal to -(n_a + n_b); the extrusion spans the
//                      projections of a, b and c on the ridge.
//  kCylinder           after Schnabel et al. 2007 (section 4.3): the axis is n_a x n_b, its
//                      position the 2D intersection of the normal lines of a and b in the plane
//                      across it, the radius the mean distance of a and b to it (rejected when the
//                      two differ by more than `radius_tolerance`); the height spans the
//                      projections of a, b and c on the axis.
//  kTruncatedCone      after Schnabel et al. 2007 (section 4.4): the apex is the intersection of
//                      the tangent planes of a, b and c; the axis the normal of the plane through
//                      apex + unit(p - apex) for p = a, b, c (oriented away from the apex); the
//                      opening angle their mean angle to the axis; the truncation spans the
//                      projections of a, b, c and two more draws d, e on the axis.
// Localization (DESIGN.md: an unlocalized cylinder height gave an axle through both wheels of a
// car): every draw after the first of a cylinder or cone, and of every other oriented box and
// roof prism (the odd slots of that construction; the even ones span the model), is redrawn, up
// to `locality_retries` times, until it lies within a radius of a: locality_radius times 1/2, 1
// and 2 on successive localized slots (Schnabel et al. localize in octree cells of several sizes;
// a single radius of 0.2 could never span a chair leg of length 0.45). Without local boxes,
// 4 draws on a chair's legs almost always land on different legs, and a block through all four
// legs beat every single leg. The paper's two constructions are never localized.
//
// Rejected as degenerate: any extent (edge, diameter, height) under `min_extent` (1% of the
// diagonal) or over `max_extent`; parallel normals (|n_a x n_b| < sin 10 degrees); a cone angle
// under 5 or over 80 degrees, or an apex farther than `max_extent` from a; a triangle whose
// smallest angle is under 5 degrees.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/random.h"
#include "coab/core/result.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction {

enum class Construction : std::uint8_t {
  kPaperBox = 0,
  kPaperPrism = 1,
  kOrientedBox = 2,
  kRoofPrism = 3,
  kCylinder = 4,
  kTruncatedCone = 5,
};
inline constexpr int kConstructionCount = 6;

// "paper_box", "paper_prism", "oriented_box", "roof_prism", "cylinder", "truncated_cone".
std::string_view constructionName(Construction construction);

struct Candidate {
  implicit::Primitive primitive;
  Construction construction = Construction::kPaperBox;
};

struct PoolOptions {
  int pool_size = 50000;  // candidates generated (before the intersection filter); [1, 10^7]
  // Share of the pool per construction, in Construction order (normalized; zero disables one).
  double shares[kConstructionCount] = {0.2, 0.1, 0.25, 0.1, 0.25, 0.1};
  double min_extent = 0.01;  // normalized frame units (the diagonal is 1)
  double max_extent = 1.5;
  double locality_radius = 0.2;  // localized draws within this distance of the first draw
  int locality_retries = 16;
  double radius_tolerance = 0.1;   // cylinder: |r_a - r_b| / max(r_a, r_b) at most this
  int attempts_per_candidate = 8;  // a rejected construction is retried this many times
};

// Errors: kInvalidArgument naming the option and its range.
Status validatePoolOptions(const PoolOptions& options);

// Walker's alias method (A. J. Walker, "An efficient method for generating discrete random
// variables with general distributions", ACM TOMS 1977; Vose's stable construction): O(1) draws
// of index i with probability w_i / sum w.
class AliasTable {
 public:
  // Errors: kInvalidArgument (empty, a negative or non-finite weight, a zero sum).
  static Result<AliasTable> build(std::span<const double> weights);
  std::uint32_t draw(Rng& rng) const;
  std::size_t size() const { return probability_.size(); }

 private:
  std::vector<double> probability_;
  std::vector<std::uint32_t> alias_;
};

// Generates options.pool_size attempts' worth of candidates: for candidate slot j the
// construction is chosen by the shares (a fixed interleaving, so the shares hold exactly up to
// rounding), each attempt draws its points through `table`, and a slot whose
// attempts_per_candidate attempts are all degenerate yields nothing. Every returned primitive
// passes implicit::validatePrimitive. Deterministic for (inputs, rng state).
// Errors: validatePoolOptions; kInvalidArgument (positions and normals of different sizes, or a
// table of another size).
Result<std::vector<Candidate>> generatePool(std::span<const glm::dvec3> positions,
                                            std::span<const glm::dvec3> normals,
                                            const AliasTable& table, const PoolOptions& options,
                                            Rng& rng);

// One construction from given points and normals (for tests): the primitive, or an error
// (kInvalidArgument) saying why it is degenerate. `points` holds the draws in order (2 for
// nothing, 3 for cylinders and roof prisms, 4 for boxes and paper prisms, 5 for cones).
Result<implicit::Primitive> construct(Construction construction, std::span<const glm::dvec3> points,
                                      std::span<const glm::dvec3> normals,
                                      const PoolOptions& options = {});

// Number of draws each construction uses.
int drawCount(Construction construction);

}  // namespace coab::abstraction
