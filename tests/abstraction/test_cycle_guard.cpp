// The cycle guard of the spectrum builder (spectrum_builder.h, step 8) on a real mesh of the data
// cache: bs0_yogurtBottle is a model on which, without the guard, a box is cut away and filled in
// again level after level from level 7 on (measured: 16 levels, finest Chamfer 0.0085; with the
// guard 10 levels, 0.0079; docs/SPECTRA.md).
#include <cstdint>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "coab/abstraction/spectrum_builder.h"
#include "coab/diffusion/grid.h"
#include "coab/implicit/spectrum.h"
#include "coab/mesh/mesh_io.h"
#include "dev_data.h"

namespace coab::abstraction {
namespace {

TEST(CycleGuard, NoLevelRedoesWhatTheLevelBeforeUndid) {
  const std::filesystem::path path =
      testing::devDataDir() / "bottles_vases" / "bs0_yogurtBottle.obj";
  COAB_SKIP_UNLESS_DEV_FILE(path);
  Result<mesh::LoadedMesh> m = mesh::loadMesh(path);
  ASSERT_TRUE(m.ok()) << m.error().message;
  SpectrumOptions o;
  o.max_levels = 9;  // the first levels of the default spectrum, the cycle's start included
  SpectrumReport report;
  Result<implicit::Spectrum> s = buildSpectrum(m->mesh, o, &report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_EQ(s->levelCount(), 9) << report.stop_reason;
  // The guard had something to do.
  int rejected = 0;
  for (const LevelReport& l : report.levels)
    rejected += l.cycle_rejections;
  EXPECT_GT(rejected, 0);

  // And no level L >= 4 (each adds one element) undoes level L - 1 where L - 1 undid L - 2, by
  // the guard's own measure on the builder's grid (makeGrid over the spectrum's box, 5% margin):
  // of the cells whose inside / outside state level L - 1 changed, more than 0.8 changed back.
  // The builder folds elements into cached cell values and this evaluates each level's whole
  // geometry, so a centre on a surface may round to the other side: 2 cells of slack, on the
  // side of not calling a level an undo. (With the guard off, cycle_undo_fraction = 1, this check
  // fails: levels 7 to 10 each change back 137-139 of the 138-141 cells the one before changed.)
  const double kUndo = SpectrumOptions{}.cycle_undo_fraction;
  Result<diffusion::GridSpec> grid = diffusion::makeGrid(s->bbox.min, s->bbox.max, o.grid, 0.05);
  ASSERT_TRUE(grid.ok());
  std::vector<std::vector<std::uint8_t>> inside;
  for (int level = 1; level <= s->levelCount(); ++level) {
    Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(*s, level);
    ASSERT_TRUE(g.ok());
    std::vector<std::uint8_t> in(grid->cellCount(), 0);
    for (int z = 0; z < grid->dims.z; ++z)
      for (int y = 0; y < grid->dims.y; ++y)
        for (int x = 0; x < grid->dims.x; ++x)
          in[grid->index(x, y, z)] = g->evaluate(grid->cellCenter(x, y, z)) < 0.0 ? 1 : 0;
    inside.push_back(std::move(in));
  }
  auto undoes = [&](int level) {  // level (1-based) undoes level - 1
    const std::vector<std::uint8_t>&a = inside[level - 3], &b = inside[level - 2],
          &c = inside[level - 1];
    std::size_t changed = 0, restored = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i] == b[i]) continue;
      ++changed;
      restored += c[i] == a[i] ? 1 : 0;
    }
    return static_cast<double>(restored) > kUndo * static_cast<double>(changed) + 2.0;
  };
  for (int level = 4; level <= s->levelCount(); ++level) {
    EXPECT_FALSE(undoes(level - 1) && undoes(level))
        << "levels " << level - 1 << " and " << level << " are a cut-and-fill cycle";
  }
}

}  // namespace
}  // namespace coab::abstraction
