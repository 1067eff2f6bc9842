// `coabstract spectrum MESH -o OUT.coab [options]`: builds the abstraction spectrum of one mesh
// (paper section 3; coab/abstraction/spectrum_builder.h), writes it as a spectrum file, and
// optionally a PNG contact sheet of every level side by side (--sheet).
//
// Progress goes to stderr (one line per level: level, subvolumes, candidates scored, time, an
// estimate of the time left) unless --quiet. With --json the last stdout line is one JSON object:
// file, output, levels, seconds, stop_reason, backend, points, symmetry_planes, cpu_fallbacks
// (GPU backend: pools the device refused, scored on the CPU), construction_wins
// and per_level (subvolumes, sign, mirrored, volume, entropy, chamfer, hausdorff95, score,
// matched_fraction, visited_fraction, candidates, guard_rejections, construction, seconds).
// Exit codes: 0 ok; 1 the mesh cannot be read or no level could be built, or an output cannot be
// written; 2 usage (an option out of range, --backend gpu without a usable device).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "coab/abstraction/spectrum_builder.h"
#include "coab/core/file_io.h"
#include "coab/gpu/context.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "coab/mesh/mesh_io.h"
#include "coab/render/contact_sheet.h"
#include "commands.h"

namespace coab::host {

namespace {

struct SpectrumCliOptions {
  std::string input;
  std::string output;
  std::string sheet;
  std::uint64_t seed = 1;
  int pool = 50000;
  double gamma = 0.05;
  int grid = 64;
  std::string points = "surface";
  double area_exponent = 3.0;
  bool no_guards = false;
  double matched_stop = -1.0;
  bool no_beautify = false;
  bool no_symmetry = false;
  std::string backend = "cpu";
  int threads = 0;
  bool quiet = false;
  bool json = false;
};

nlohmann::json levelJson(const abstraction::LevelReport& l) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"subvolumes", l.subvolumes},
          {"sign", l.sign == implicit::Sign::kPositive ? "positive" : "negative"},
          {"mirrored", l.mirrored},
          {"volume", num(l.volume)},
          {"entropy", num(l.entropy)},
          {"chamfer", l.chamfer < 0.0 ? nlohmann::json() : num(l.chamfer)},
          {"hausdorff95", l.hausdorff95 < 0.0 ? nlohmann::json() : num(l.hausdorff95)},
          {"score", num(l.score)},
          {"matched_fraction", num(l.matched_fraction)},
          {"visited_fraction", num(l.visited_fraction)},
          {"candidates", l.candidates},
          {"guard_rejections", l.guard_rejections},
          {"construction", l.construction},
          {"seconds", num(l.seconds)}};
}

}  // namespace

// Renders the original (when given) and every level of `spectrum` (tessellated at `resolution`,
// in model units) into one contact sheet, captioned with the level and its Chamfer distance when
// `report` has it.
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

namespace {

int runSpectrum(const SpectrumCliOptions& o) {
  abstraction::SpectrumOptions options;
  options.seed = o.seed;
  options.pool.pool_size = o.pool;
  options.gamma = o.gamma;
  options.grid = o.grid;
  options.scoring.area_exponent = o.area_exponent;
  options.guards = !o.no_guards;
  if (o.matched_stop >= 0.0) options.matched_fraction_stop = o.matched_stop;
  options.beautify_faces = !o.no_beautify;
  options.symmetry = !o.no_symmetry;
  options.threads = o.threads;
  if (o.points == "surface") {
    options.points = abstraction::PointSource::kSurfaceSamples;
  } else if (o.points == "vertices") {
    options.points = abstraction::PointSource::kVertices;
  } else {
    std::fprintf(stderr, "coabstract: spectrum: --points \"%s\" (use surface or vertices)\n",
                 o.points.c_str());
    return kExitUsage;
  }
  if (o.backend != "cpu" && o.backend != "gpu") {
    std::fprintf(stderr, "coabstract: spectrum: --backend \"%s\" (use cpu or gpu)\n",
                 o.backend.c_str());
    return kExitUsage;
  }
  options.backend = o.backend == "gpu" ? abstraction::Backend::kGpu : abstraction::Backend::kCpu;
  if (Status s = abstraction::validateSpectrumOptions(options); !s.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", s.error().message.c_str());
    return kExitUsage;
  }
  const gpu::Context* context = nullptr;
  if (options.backend == abstraction::Backend::kGpu) {
    Result<gpu::Context*> c = gpu::defaultContext();
    if (!c.ok()) {
      std::fprintf(stderr, "coabstract: spectrum: --backend gpu: %s\n", c.error().message.c_str());
      return kExitUsage;
    }
    context = *c;
  }

  Result<mesh::LoadedMesh> loaded = mesh::loadMesh(o.input);
  if (!loaded.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", loaded.error().message.c_str());
    return kExitBadInput;
  }
  abstraction::SpectrumProgress progress;
  if (!o.quiet) {
    progress = [&](int level, int iteration, const abstraction::SpectrumReport& r) {
      if (iteration >= 0) {
        if (level == 1) std::fprintf(stderr, "  level 1: subvolume %d\n", iteration);
        return;
      }
      const abstraction::LevelReport& l = r.levels.back();
      double done = 0.0;
      for (const abstraction::LevelReport& x : r.levels)
        done += x.seconds;
      const int left = options.max_levels - level;
      std::fprintf(stderr,
                   "  level %2d: %d subvolume%s (%s%s %s), %d candidates, matched %.2f, "
                   "chamfer %.4f, %.2f s (at most ~%.0f s left)\n",
                   level, l.subvolumes, l.subvolumes == 1 ? "" : "s",
                   l.sign == implicit::Sign::kPositive ? "+" : "-", l.mirrored ? " mirrored" : "",
                   l.construction.c_str(), l.candidates, l.matched_fraction, l.chamfer, l.seconds,
                   left * done / static_cast<double>(r.levels.size()));
    };
    std::fprintf(stderr, "coabstract: spectrum of %s (%zu triangles, %s backend)\n",
                 o.input.c_str(), loaded->mesh.triangleCount(), o.backend.c_str());
  }
  abstraction::SpectrumReport report;
  Result<implicit::Spectrum> spectrum =
      abstraction::buildSpectrum(loaded->mesh, options, &report, progress, context);
  if (!spectrum.ok()) {
    std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), spectrum.error().message.c_str());
    return spectrum.error().code == ErrorCode::kInvalidArgument ? kExitUsage : kExitBadInput;
  }
  spectrum->source = std::filesystem::path(o.input).filename().string();
  if (!implicit::isValidUtf8(spectrum->source) ||
      spectrum->source.size() > implicit::kMaxSourceBytes) {
    spectrum->source.clear();
  }
  const implicit::Encoding encoding =
      lowerExtension(o.output) == "json" ? implicit::Encoding::kJson : implicit::Encoding::kBinary;
  if (Status s = implicit::writeSpectrum(o.output, *spectrum, encoding); !s.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", s.error().message.c_str());
    return kExitBadInput;
  }
  if (!o.sheet.empty()) {
    Status s =
        writeSpectrumSheet(*spectrum, &loaded->mesh, spectrum->source, &report, 160, o.sheet);
    if (!s.ok()) {
      std::fprintf(stderr, "coabstract: %s: %s\n", o.sheet.c_str(), s.error().message.c_str());
      return kExitBadInput;
    }
  }
  if (!o.quiet) {
    std::fprintf(stderr, "coabstract: %d levels in %.2f s (%s); wrote %s\n", spectrum->levelCount(),
                 report.seconds, report.stop_reason.c_str(), o.output.c_str());
  }
  if (o.json) {
    nlohmann::json j;
    j["file"] = o.input;
    j["output"] = o.output;
    j["levels"] = spectrum->levelCount();
    j["seconds"] = report.seconds;
    j["stop_reason"] = report.stop_reason;
    j["backend"] = report.backend;
    j["points"] = report.points;
    j["symmetry_planes"] = report.symmetry_planes;
    j["cpu_fallbacks"] = report.cpu_fallbacks;
    nlohmann::json wins = nlohmann::json::object();
    for (int k = 0; k < abstraction::kConstructionCount; ++k) {
      wins[std::string(abstraction::constructionName(static_cast<abstraction::Construction>(k)))] =
          report.construction_wins[k];
    }
    j["construction_wins"] = wins;
    j["per_level"] = nlohmann::json::array();
    for (const abstraction::LevelReport& l : report.levels)
      j["per_level"].push_back(levelJson(l));
    std::printf("%s\n", j.dump().c_str());
  }
  return kExitOk;
}

}  // namespace

void addSpectrumCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<SpectrumCliOptions>();
  CLI::App* cmd = app.add_subcommand("spectrum", "Build the abstraction spectrum of one mesh");
  cmd->add_option("mesh", o->input, "Mesh file (OBJ, glTF/GLB, PLY, OFF, STL)")->required();
  cmd->add_option("-o,--output", o->output, "Spectrum file to write (.coab, or .json)")->required();
  cmd->add_option("--sheet", o->sheet, "Also write a PNG contact sheet of every level");
  cmd->add_option("--seed", o->seed, "Random seed (default 1)");
  cmd->add_option("--pool", o->pool, "Candidates per iteration (default 50000; paper 25K-100K)");
  cmd->add_option("--gamma", o->gamma, "Influence sphere scale (default 0.05)");
  cmd->add_option("--grid", o->grid, "Diffusion cells on the longest axis (default 64, 8..256)");
  cmd->add_option("--points", o->points,
                  "Point set: surface (area-uniform samples, default) or vertices (paper)");
  cmd->add_option("--area-exponent", o->area_exponent,
                  "Exponent k of the area term (default 3; paper 1)");
  cmd->add_option("--matched-stop", o->matched_stop,
                  "Stop when this fraction of the points is matched (default 0.98)");
  cmd->add_flag("--no-guards", o->no_guards, "Disable the outer-shell and monotonicity guards");
  cmd->add_flag("--no-beautify", o->no_beautify, "Keep the basic primitives (no eq. 4 fits)");
  cmd->add_flag("--no-symmetry", o->no_symmetry, "Do not mirror subvolumes in symmetry planes");
  cmd->add_option("--backend", o->backend, "cpu (default) or gpu (Vulkan compute)");
  cmd->add_option("--threads", o->threads, "CPU threads (default: all)");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--json", o->json, "Print a JSON report (last line)");
  cmd->callback([o, &run] { run = [o] { return runSpectrum(*o); }; });
}

}  // namespace coab::host
