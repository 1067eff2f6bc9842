// DESIGN.md section 5 asks: "check in a test that a hand-placed wheel cylinder outscores the
// level's winner on a car once the body is in place; if it does not, find out which term prevents
// it". On scopia_van (cars collection, default options) it does not, and this test pins down why.
//
// The wheel is placed by hand from the mesh's vertices near the front right wheel, in the
// builder's normalized frame (centred, diagonal 1; the van is 0.348 x 0.371 x 0.861 with z its
// length and y up): the tyre's vertices span x 0.101-0.144 and y -0.185 to -0.047 around z = 0.28,
// so the cylinder's axis is x, its centre (0.122, -0.116, 0.28), radius 0.069, half width 0.022.
//
// After level 1 (the body) the level-2 winner is a box refitting the front of the body. Scoring
// both against the replayed state (replaySpectrum) says which term of eq. 2 decides:
//   - coverage (A_sp / A_p)^3 does not: the wheel's surface lies on the model, so nearly all of it
//     is inside influence spheres (coverage >= 0.9);
//   - the alpha sum does: S_p <= (1 - 1/e) x (sum of P_i over the points within R_i of the
//     primitive's surface), since alpha_i <= 1 - 1/e and is 0 farther away. The points near the
//     wheel carry so little of P that even that bound, doubled for the mirrored pair the builder
//     would add, stays under the winner's score. A wheel cannot win until the body's unexplained
//     area (most of P) is gone, and the spectrum stops on its guards before that
//     (docs/SPECTRA.md).
// Measured (December 17): wheel score 0.101 with coverage 1.000 and alpha sum 0.101; P within R_i
// of the wheel 0.205, so the pair's bound is 0.259; the winner 0.517. The test keeps the margins
// those leave (a factor of 2 on the bound) and asserts the order, not the values.
#include <cmath>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "coab/abstraction/scoring.h"
#include "coab/abstraction/spectrum_builder.h"
#include "coab/implicit/primitive.h"
#include "coab/mesh/mesh_io.h"
#include "dev_data.h"

namespace coab::abstraction {
namespace {

TEST(WheelOnACar, TheAlphaSumNotTheCoverageKeepsTheWheelFromWinning) {
  const std::filesystem::path path = testing::devDataDir() / "cars" / "scopia_van.obj";
  COAB_SKIP_UNLESS_DEV_FILE(path);
  Result<mesh::LoadedMesh> m = mesh::loadMesh(path);
  ASSERT_TRUE(m.ok()) << m.error().message;
  SpectrumOptions o;
  o.max_levels = 2;
  o.fidelity_samples = 0;
  Result<implicit::Spectrum> s = buildSpectrum(m->mesh, o);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_EQ(s->levelCount(), 2);
  Result<LevelState> state = replaySpectrum(m->mesh, o, *s, 1);
  ASSERT_TRUE(state.ok()) << state.error().message;

  implicit::Frame frame;
  frame.origin = {0.122, -0.116, 0.28};
  frame.axes[0] = {0.0, 0.0, 1.0};   // local x: the van's length
  frame.axes[1] = {0.0, -1.0, 0.0};  // local y (right-handed with the others)
  frame.axes[2] = {1.0, 0.0, 0.0};   // local z, the cylinder's axis: across the van
  const implicit::Primitive wheel = implicit::Primitive::cylinder(frame, 0.069, 0.022);
  const implicit::Primitive winner = s->levels[1].elements.back().subvolume.primitive;

  Result<std::unique_ptr<CandidateScorer>> scorer = createCpuScorer(o.scoring);
  ASSERT_TRUE(scorer.ok());
  ScoringPoints sp;
  sp.positions = state->positions;
  sp.radius = state->radius;
  sp.impact = state->impact;
  ASSERT_TRUE((*scorer)->setPoints(sp).ok());
  const implicit::Primitive both[2] = {wheel, winner};
  std::vector<CandidateScore> score(2);
  ASSERT_TRUE((*scorer)->score(std::span(both), score).ok());

  double near_wheel = 0.0;  // sum of P_i within R_i of the wheel's surface
  for (std::size_t i = 0; i < sp.size(); ++i) {
    if (std::abs(implicit::signedDistance(wheel, sp.positions[i])) <= sp.radius[i])
      near_wheel += sp.impact[i];
  }
  const double alpha_max = 1.0 - std::exp(-1.0);
  RecordProperty("wheel_score", std::to_string(score[0].score));
  RecordProperty("winner_score", std::to_string(score[1].score));
  RecordProperty("impact_near_wheel", std::to_string(near_wheel));
  RecordProperty("wheel_coverage", std::to_string(score[0].coverage));
  EXPECT_GE(score[0].coverage, 0.9);
  EXPECT_LT(score[0].score, score[1].score);
  EXPECT_LE(score[0].alpha_sum, alpha_max * near_wheel * (1.0 + 1e-9));
  EXPECT_LT(2.0 * alpha_max * near_wheel, score[1].score)
      << "P near the wheel " << near_wheel << ", winner " << score[1].score;
}

}  // namespace
}  // namespace coab::abstraction
