// The spectrum builder on the GPU backend (lavapipe in CI, validation on): the diffusion and the
// scoring run as compute kernels, everything else as on the CPU. The scorers agree to 1e-4
// relative and the solvers to about 1e-7, and on these hand-made meshes no two candidates that
// could win are that close, so the GPU path makes the CPU path's choices: the same bytes.
#include <gtest/gtest.h>

#include "abstraction/spectrum_test_meshes.h"
#include "coab/abstraction/spectrum_builder.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/mesh/triangle_mesh.h"
#include "gpu/gpu_test_support.h"

namespace coab::abstraction {
namespace {

using testing::lShape;

class SpectrumGpu : public gpu::testing::GpuTest {};

TEST_F(SpectrumGpu, SameSpectrumAsTheCpuPath) {
  const mesh::TriangleMesh lshape = lShape();
  const mesh::TriangleMesh* m = &lshape;
  SpectrumOptions o = testing::smallOptions();
  o.pool.pool_size = 1500;
  o.grid = 24;
  o.beautify.trials = 20;
  o.fidelity_samples = 0;
  o.max_levels = 3;
  SpectrumReport cpu_report, gpu_report;
  Result<implicit::Spectrum> cpu = buildSpectrum(*m, o, &cpu_report);
  o.backend = Backend::kGpu;
  Result<implicit::Spectrum> gpu = buildSpectrum(*m, o, &gpu_report, {}, &context());
  ASSERT_TRUE(cpu.ok()) << cpu.error().message;
  ASSERT_TRUE(gpu.ok()) << gpu.error().message;
  EXPECT_EQ(gpu_report.backend, "gpu");
  ASSERT_EQ(cpu_report.levels.size(), gpu_report.levels.size());
  for (std::size_t i = 0; i < cpu_report.levels.size(); ++i) {
    EXPECT_NEAR(gpu_report.levels[i].score, cpu_report.levels[i].score,
                1e-4 * cpu_report.levels[i].score)
        << "level " << i + 1;
  }
  Result<std::string> a = implicit::encodeSpectrum(*cpu, implicit::Encoding::kBinary);
  Result<std::string> b = implicit::encodeSpectrum(*gpu, implicit::Encoding::kBinary);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
}

}  // namespace
}  // namespace coab::abstraction
