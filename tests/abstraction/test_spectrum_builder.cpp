// The level loop (spectrum_builder.h) end to end on hand-made meshes whose abstraction is known:
// a box is its own most abstract form, an L of two boxes needs two, and the same seed gives the
// same bytes whatever the thread count; replaying a spectrum reproduces the scores of its levels.
// Small pools and grids keep each case well under a second.
#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "abstraction/spectrum_test_meshes.h"
#include "coab/abstraction/fidelity.h"
#include "coab/abstraction/merging.h"
#include "coab/abstraction/point_set.h"
#include "coab/abstraction/scoring.h"
#include "coab/abstraction/spectrum_builder.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::abstraction {
namespace {

using testing::addBox;
using testing::lShape;
using testing::meshOf;
using testing::smallOptions;
using testing::table;

TEST(SpectrumBuilder, ABoxIsItsOwnMostAbstractForm) {
  // The oriented-box construction puts faces on drawn points, so among 3,000 candidates some box
  // has its six faces within a small fraction of R of the model's: it scores highest (coverage 1,
  // every point near its surface), visits every point, and leaves nothing unmatched; the box is its
  // own mirror image in the model's symmetry planes, so it is not paired. So level 1 is that one
  // box, beautification moves its faces onto the points, its Chamfer distance is within the
  // marching-cubes error (cells of 1/48 of the grid's longest side; 1.5% of the diagonal bounds
  // it), and with the design's rule (the matched stop from level 1) the spectrum stops on it.
  mesh::RawMesh raw;
  addBox(raw, {0, 0, 0}, {2.0f, 1.0f, 0.6f});
  const mesh::TriangleMesh m = meshOf(std::move(raw));
  SpectrumOptions o = smallOptions();
  o.matched_stop_min_level = 1;
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m, o, &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_GE(s->levelCount(), 1);
  EXPECT_EQ(s->levels[0].elements.size(), 1u);
  EXPECT_EQ(s->levels[0].elements[0].subvolume.primitive.type, implicit::PrimitiveType::kBox);
  ASSERT_FALSE(report.levels.empty());
  EXPECT_LT(report.levels[0].chamfer, 0.015);
  EXPECT_FALSE(s->levels[0].elements[0].mirrored);
  EXPECT_GE(report.levels[0].matched_fraction, 0.98);
  EXPECT_EQ(s->levelCount(), 1) << report.stop_reason;
  EXPECT_EQ(report.stop_reason.rfind("matched fraction reached", 0), 0u) << report.stop_reason;
  // Level 1's entropy is -log V with V the box's normalized volume (about 1).
  EXPECT_NEAR(report.levels[0].entropy, -std::log(report.levels[0].volume), 1e-12);
  EXPECT_GT(report.levels[0].volume, 0.9);
  // The transform maps the frame back to the model: the box diagonal is the model's.
  EXPECT_NEAR(s->transform.scale, std::sqrt(4.0 + 1.0 + 0.36), 1e-6);
}

TEST(SpectrumBuilder, TheMatchedStopWaitsForItsMinimumLevel) {
  // The same box with the default matched_stop_min_level (5): level 1 is matched as above, but the
  // matched rule may not end the spectrum before level 5, so it ends on another rule (or goes on).
  // Whatever else the levels do, no spectrum shorter than 5 levels may give the matched reason,
  // and one that ends at level L >= 5 on it must have been matched at L.
  mesh::RawMesh raw;
  addBox(raw, {0, 0, 0}, {2.0f, 1.0f, 0.6f});
  const mesh::TriangleMesh m = meshOf(std::move(raw));
  const SpectrumOptions o = smallOptions();
  ASSERT_EQ(o.matched_stop_min_level, 5);
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m, o, &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_FALSE(report.levels.empty());
  EXPECT_GE(report.levels[0].matched_fraction, 0.98);
  const bool matched_stop = report.stop_reason.rfind("matched fraction reached", 0) == 0;
  if (s->levelCount() < 5) {
    EXPECT_FALSE(matched_stop) << s->levelCount() << " levels: " << report.stop_reason;
  } else if (matched_stop) {
    EXPECT_GE(report.levels.back().matched_fraction, o.matched_fraction_stop);
  }
  // Here the box ends by itself at level 1: the next candidates, drawn on its faces, stay within
  // it, so the outer-shell guard finds each hidden (measured: 40 of 40 tries).
  EXPECT_EQ(s->levelCount(), 1);
  EXPECT_NE(report.stop_reason.find("no candidate passed the guards"), std::string::npos)
      << report.stop_reason;
}

TEST(SpectrumBuilder, AnLShapeNeedsMoreThanOneSubvolume) {
  // An L of a long bar [0,2]x[0,0.4]x[0,0.4] and an upright [0,0.4]x[0.4,1.6]x[0,0.4]: no single
  // box matches both, so the spectrum adds subvolumes until the finest level is within 2% of the
  // diagonal (the two bars as two boxes, or the bounding box minus the empty corner).
  const mesh::TriangleMesh m = lShape();
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m, smallOptions(), &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_GE(s->elementCount(), 2u);
  ASSERT_FALSE(report.levels.empty());
  EXPECT_LT(report.levels.back().chamfer, 0.02) << report.stop_reason;
  // Entropy grows with every level (each adds -log V > 0).
  for (std::size_t i = 1; i < report.levels.size(); ++i) {
    EXPECT_GT(report.levels[i].entropy, report.levels[i - 1].entropy);
  }
}

TEST(SpectrumBuilder, SameSeedSameBytesWhateverTheThreads) {
  const mesh::TriangleMesh m = lShape();
  SpectrumOptions a = smallOptions();
  a.fidelity_samples = 0;
  a.max_levels = 3;
  a.threads = 1;
  SpectrumOptions b = a;
  b.threads = 2;
  Result<implicit::Spectrum> sa = buildSpectrum(m, a);
  Result<implicit::Spectrum> sb = buildSpectrum(m, b);
  ASSERT_TRUE(sa.ok() && sb.ok());
  Result<std::string> ea = implicit::encodeSpectrum(*sa, implicit::Encoding::kBinary);
  Result<std::string> eb = implicit::encodeSpectrum(*sb, implicit::Encoding::kBinary);
  ASSERT_TRUE(ea.ok() && eb.ok());
  EXPECT_EQ(*ea, *eb);
  // Another seed draws other candidates: the bytes differ.
  SpectrumOptions c = a;
  c.seed = 2;
  Result<implicit::Spectrum> sc = buildSpectrum(m, c);
  ASSERT_TRUE(sc.ok());
  Result<std::string> ec = implicit::encodeSpectrum(*sc, implicit::Encoding::kBinary);
  ASSERT_TRUE(ec.ok());
  EXPECT_NE(*ea, *ec);
}

TEST(SpectrumBuilder, TheFidelityGuardKeepsEveryLaterLevelNearTheBest) {
  // A table (a top on four legs): the legs come after level 1, one level each or as mirrored
  // pairs. With max_fidelity_loss = 0.02 no level after the first may have a Chamfer distance
  // above 1.02 times the lowest before it. The reported distance is the guard's measurement,
  // reused: recomputed here from the level's geometry with the builder's samples and seeds, it
  // must be the same bits.
  const mesh::TriangleMesh m = table();
  SpectrumOptions o = smallOptions();
  o.max_fidelity_loss = 0.02;
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m, o, &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_GE(report.levels.size(), 2u) << report.stop_reason;
  double best = report.levels[0].chamfer;
  for (std::size_t k = 1; k < report.levels.size(); ++k) {
    EXPECT_LE(report.levels[k].chamfer, 1.02 * best) << "level " << k + 1;
    best = std::min(best, report.levels[k].chamfer);
  }
  Result<PointSet> reference = sampleSurface(m, s->transform, o.fidelity_samples, o.seed + 1);
  ASSERT_TRUE(reference.ok());
  Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(*s, s->levelCount());
  ASSERT_TRUE(g.ok());
  Result<PointSet> samples =
      sampleGeometrySurface(*g, o.fidelity_resolution, o.fidelity_samples, o.seed + 2, o.threads);
  ASSERT_TRUE(samples.ok());
  Result<Fidelity> f = measureFidelity(samples->positions, reference->positions);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->chamfer, report.levels.back().chamfer);
  EXPECT_EQ(f->hausdorff95, report.levels.back().hausdorff95);
}

TEST(SpectrumBuilder, MergedFacesLieOnPlanesOfTheLevelsBefore) {
  // With surface merging on (merging.h), every merged face is the plane of a flat face of an
  // earlier element: so for each element, at least as many of its flat faces as the level report
  // says were merged lie on one of flatFacePlanes(the elements before it), up to the float32
  // rounding of the stored elements (1e-5 in normal and offset; the frame is unit-diagonal). Off
  // (the default), nothing is merged.
  const mesh::TriangleMesh m = table();
  SpectrumOptions o = smallOptions();
  SpectrumReport off;
  ASSERT_TRUE(buildSpectrum(m, o, &off).ok());
  EXPECT_EQ(off.merged_faces, 0);
  o.merge = true;
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m, o, &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_GT(report.merged_faces, 0) << "the table no longer exercises merging";
  std::vector<implicit::Element> before;
  int total = 0;
  for (std::size_t l = 0; l < s->levels.size(); ++l) {
    int on_planes = 0;
    for (const implicit::Element& e : s->levels[l].elements) {
      const std::vector<SurfacePlane> earlier = flatFacePlanes(before);
      implicit::Element alone = e;
      alone.mirrored = false;
      for (const SurfacePlane& p : flatFacePlanes(std::span(&alone, 1))) {
        for (const SurfacePlane& q : earlier) {
          const double side = glm::dot(p.normal, q.normal) < 0.0 ? -1.0 : 1.0;
          if (glm::length(p.normal - side * q.normal) < 1e-5 &&
              std::abs(p.offset - side * q.offset) < 1e-5) {
            ++on_planes;
            break;
          }
        }
      }
      before.push_back(e);
    }
    EXPECT_GE(on_planes, report.levels[l].merged_faces) << "level " << l + 1;
    total += report.levels[l].merged_faces;
  }
  EXPECT_EQ(total, report.merged_faces);
}

TEST(SpectrumBuilder, ReplayReproducesTheNextLevelsScores) {
  // replaySpectrum rebuilds the loop's state after L levels (the elements applied and claiming
  // points, then the diffusion weights), so scoring level L + 1's winner against it must give the
  // score the builder reported for that level. The spectrum stores the winner's primitive rounded
  // to float32, which moves a score by about 1e-7 relative: hence 1e-4.
  const mesh::TriangleMesh m = table();
  const SpectrumOptions o = smallOptions();
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m, o, &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_GE(s->levelCount(), 2) << report.stop_reason;
  Result<std::unique_ptr<CandidateScorer>> scorer = createCpuScorer(o.scoring);
  ASSERT_TRUE(scorer.ok());
  for (int l = 1; l < s->levelCount(); ++l) {
    Result<LevelState> state = replaySpectrum(m, o, *s, l);
    ASSERT_TRUE(state.ok()) << state.error().message;
    ScoringPoints sp;
    sp.positions = state->positions;
    sp.radius = state->radius;
    sp.impact = state->impact;
    ASSERT_TRUE((*scorer)->setPoints(sp).ok());
    const implicit::Primitive winner =
        s->levels[static_cast<std::size_t>(l)].elements.back().subvolume.primitive;
    std::vector<CandidateScore> score(1);
    ASSERT_TRUE((*scorer)->score(std::span(&winner, 1), score).ok());
    const double expected = report.levels[static_cast<std::size_t>(l)].score;
    EXPECT_NEAR(score[0].score, expected, 1e-4 * expected) << "level " << l + 1;
  }
  // Out of range, and a spectrum of another mesh (another frame).
  EXPECT_EQ(replaySpectrum(m, o, *s, s->levelCount() + 1).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(replaySpectrum(lShape(), o, *s, 1).error().code, ErrorCode::kInvalidArgument);
}

TEST(SpectrumBuilder, OptionsAreValidated) {
  SpectrumOptions o;
  EXPECT_TRUE(validateSpectrumOptions(o).ok());
  o.gamma = 0.0;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.grid = 300;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.pool.pool_size = 0;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.scoring.area_exponent = -1.0;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.match_radius = 0.0;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o.match_radius = 1.5;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.max_fidelity_loss = -0.1;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.beautify.merge_tolerance = -1.0;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.cycle_undo_fraction = 0.0;  // (0, 1]: 1 disables the cycle guard
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o.cycle_undo_fraction = 1.5;
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o.cycle_undo_fraction = 1.0;
  EXPECT_TRUE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.matched_stop_min_level = 0;  // [1, 4096]: 1 is the design's rule
  EXPECT_FALSE(validateSpectrumOptions(o).ok());
  o.matched_stop_min_level = 1;
  EXPECT_TRUE(validateSpectrumOptions(o).ok());
  o = SpectrumOptions{};
  o.backend = Backend::kGpu;  // without a context
  mesh::RawMesh raw;
  addBox(raw, {0, 0, 0}, {1, 1, 1});
  const mesh::TriangleMesh m = meshOf(std::move(raw));
  EXPECT_FALSE(buildSpectrum(m, o).ok());
}

}  // namespace
}  // namespace coab::abstraction
