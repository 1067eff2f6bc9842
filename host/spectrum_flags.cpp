// The spectrum builder's flags and the spectrum contact sheet (spectrum_flags.h).
#include "spectrum_flags.h"

#include <cstdio>
#include <vector>

#include "coab/gpu/context.h"
#include "coab/implicit/tessellate.h"
#include "coab/render/contact_sheet.h"
#include "commands.h"

namespace coab::host {

void addSpectrumFlags(CLI::App* cmd, SpectrumFlags& flags) {
  cmd->add_option("--seed", flags.seed, "Random seed (default 1)");
  cmd->add_option("--pool", flags.pool, "Candidates per iteration (default 50000; paper 25K-100K)");
  cmd->add_option("--gamma", flags.gamma, "Influence sphere scale (default 0.05)");
  cmd->add_option("--grid", flags.grid, "Diffusion cells on the longest axis (default 64, 8..256)");
  cmd->add_option("--points", flags.points,
                  "Point set: surface (area-uniform samples, default) or vertices (paper)");
  cmd->add_option("--area-exponent", flags.area_exponent,
                  "Exponent k of the area term (default 3; paper 1)");
  cmd->add_option("--matched-stop", flags.matched_stop,
                  "Stop when this fraction of the points is matched (default 0.98)");
  cmd->add_option("--matched-stop-level", flags.matched_stop_level,
                  "The matched stop applies from this level on (default 5; 1: from level 1)");
  cmd->add_option(
      "--match-radius", flags.match_radius,
      "Matched within this fraction of the influence radius R_i (default 0.5; paper 1)");
  cmd->add_option("--max-fidelity-loss", flags.max_fidelity_loss,
                  "Reject a subvolume raising the Chamfer distance above (1 + this) times the "
                  "best level's (default 0.25; 0: off)");
  cmd->add_option("--guard-tries", flags.guard_tries,
                  "Candidates tried against the guards before a level gives up (default 40)");
  cmd->add_flag("--no-guards", flags.no_guards,
                "Disable every guard (shell, monotonicity, fidelity)");
  cmd->add_flag("--no-beautify", flags.no_beautify, "Keep the basic primitives (no eq. 4 fits)");
  cmd->add_flag("--no-blend", flags.no_blend,
                "Sharp junctions only (no blending where continuity is found)");
  cmd->add_flag("--merge", flags.merge,
                "Merge faces onto the abstraction's flat faces where the points allow (paper "
                "3.3.2; off by default)");
  cmd->add_flag("--no-symmetry", flags.no_symmetry, "Do not mirror subvolumes in symmetry planes");
  cmd->add_option("--backend", flags.backend, "cpu (default) or gpu (Vulkan compute)");
  cmd->add_option("--threads", flags.threads, "CPU threads (default: all)");
}

int spectrumOptionsFromFlags(const SpectrumFlags& flags, const char* command,
                             abstraction::SpectrumOptions* out, const gpu::Context** context) {
  abstraction::SpectrumOptions& options = *out;
  options.seed = flags.seed;
  options.pool.pool_size = flags.pool;
  options.gamma = flags.gamma;
  options.grid = flags.grid;
  options.scoring.area_exponent = flags.area_exponent;
  options.guards = !flags.no_guards;
  if (flags.matched_stop >= 0.0) options.matched_fraction_stop = flags.matched_stop;
  if (flags.matched_stop_level != -1) options.matched_stop_min_level = flags.matched_stop_level;
  if (flags.match_radius >= 0.0) options.match_radius = flags.match_radius;
  if (flags.max_fidelity_loss >= 0.0) options.max_fidelity_loss = flags.max_fidelity_loss;
  if (flags.guard_tries != -1) options.max_guard_tries = flags.guard_tries;
  options.beautify_faces = !flags.no_beautify;
  options.blend.enabled = !flags.no_blend;
  options.merge = flags.merge;
  options.symmetry = !flags.no_symmetry;
  options.threads = flags.threads;
  if (flags.points == "surface") {
    options.points = abstraction::PointSource::kSurfaceSamples;
  } else if (flags.points == "vertices") {
    options.points = abstraction::PointSource::kVertices;
  } else {
    std::fprintf(stderr, "coabstract: %s: --points \"%s\" (use surface or vertices)\n", command,
                 flags.points.c_str());
    return kExitUsage;
  }
  if (flags.backend != "cpu" && flags.backend != "gpu") {
    std::fprintf(stderr, "coabstract: %s: --backend \"%s\" (use cpu or gpu)\n", command,
                 flags.backend.c_str());
    return kExitUsage;
  }
  options.backend =
      flags.backend == "gpu" ? abstraction::Backend::kGpu : abstraction::Backend::kCpu;
  if (Status s = abstraction::validateSpectrumOptions(options); !s.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", s.error().message.c_str());
    return kExitUsage;
  }
  *context = nullptr;
  if (options.backend == abstraction::Backend::kGpu) {
    Result<gpu::Context*> c = gpu::defaultContext();
    if (!c.ok()) {
      std::fprintf(stderr, "coabstract: %s: --backend gpu: %s\n", command,
                   c.error().message.c_str());
      return kExitUsage;
    }
    *context = *c;
  }
  return kExitOk;
}

Status writeSpectrumSheet(const implicit::Spectrum& spectrum, const mesh::TriangleMesh* original,
                          const std::string& title, const abstraction::SpectrumReport* report,
                          int resolution, const std::string& path) {
  std::vector<render::SheetPanel> panels;
  if (original) {
    render::SheetPanel panel;
    panel.positions = original->positions;
    panel.triangles = original->triangles;
    panel.caption = "original";
    panel.color = {0.62f, 0.66f, 0.72f};
    panels.push_back(std::move(panel));
  }
  for (int level = 1; level <= spectrum.levelCount(); ++level) {
    render::SheetPanel panel;
    char caption[96];
    std::snprintf(caption, sizeof caption, "level %d", level);
    if (report && static_cast<std::size_t>(level) <= report->levels.size()) {
      const abstraction::LevelReport& l = report->levels[static_cast<std::size_t>(level) - 1];
      if (l.chamfer >= 0.0) {
        std::snprintf(caption, sizeof caption, "level %d  cd %.3f", level, l.chamfer);
      }
    }
    panel.caption = caption;
    Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(spectrum, level);
    if (!g.ok()) return g.error();
    implicit::TessellationOptions to;
    to.resolution = resolution;
    to.optimize = false;
    to.normals = false;
    Result<implicit::Tessellation> t = implicit::tessellate(*g, to);
    if (t.ok()) {
      implicit::applyTransform(spectrum.transform, *t);
      panel.positions = std::move(t->positions);
      panel.triangles = std::move(t->triangles);
    }
    panels.push_back(std::move(panel));
  }
  render::ContactSheetOptions so;
  so.title = title;
  Result<render::Image> image = render::renderContactSheet(panels, so);
  if (!image.ok()) return image.error();
  return render::writePng(path, *image);
}

}  // namespace coab::host
