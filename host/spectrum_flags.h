// The spectrum builder's command-line flags, shared by `spectrum` and `collection`, and the
// contact sheets both commands write.
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "coab/abstraction/spectrum_builder.h"
#include "coab/implicit/spectrum.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::gpu {
class Context;
}

namespace coab::host {

struct SpectrumFlags {
  std::uint64_t seed = 1;
  int pool = 50000;
  double gamma = 0.05;
  int grid = 64;
  std::string points = "surface";
  double area_exponent = 3.0;
  bool no_guards = false;
  double matched_stop = -1.0;
  int matched_stop_level = -1;
  double match_radius = -1.0;
  double max_fidelity_loss = -1.0;
  int guard_tries = -1;  // -1: the builder's default
  bool no_beautify = false;
  bool no_blend = false;
  bool merge = false;
  bool no_symmetry = false;
  std::string backend = "cpu";
  int threads = 0;
};

// Registers --seed, --pool, --gamma, --grid, --points, --area-exponent, --matched-stop,
// --matched-stop-level, --match-radius, --max-fidelity-loss, --guard-tries, --no-guards,
// --no-beautify, --no-blend, --merge, --no-symmetry, --backend and --threads on `cmd`.
void addSpectrumFlags(CLI::App* cmd, SpectrumFlags& flags);

// The builder options the flags ask for, validated, and the GPU context for --backend gpu (null
// for cpu). Returns 0, or kExitUsage after printing "coabstract: <command>: <problem>" to stderr.
int spectrumOptionsFromFlags(const SpectrumFlags& flags, const char* command,
                             abstraction::SpectrumOptions* options, const gpu::Context** context);

// Renders the original (when given) and every level of `spectrum` (tessellated at `resolution`,
// in model units) into one contact sheet, captioned with the level and its Chamfer distance when
// `report` has it.
Status writeSpectrumSheet(const implicit::Spectrum& spectrum, const mesh::TriangleMesh* original,
                          const std::string& title, const abstraction::SpectrumReport* report,
                          int resolution, const std::string& path);

}  // namespace coab::host
