// `coabstract spectrum MESH -o OUT.coab [options]`: builds the abstraction spectrum of one mesh
// (paper section 3; coab/abstraction/spectrum_builder.h), writes it as a spectrum file, and
// optionally a PNG contact sheet of every level side by side (--sheet).
//
// Progress goes to stderr (one line per level: level, subvolumes, candidates scored, time, an
// estimate of the time left) unless --quiet. With --json the last stdout line is one JSON object:
// file, output, levels, seconds, stop_reason, backend, points, symmetry_planes, cpu_fallbacks
// (GPU backend: pools the device refused, scored on the CPU), blended_elements, merged_faces,
// construction_wins and per_level (subvolumes, sign, mirrored, volume, entropy, chamfer,
// hausdorff95, score, matched_fraction, visited_fraction, candidates, guard_rejections,
// fidelity_rejections, cycle_rejections, construction, blend_radius, merged_faces, seconds).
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
#include "spectrum_flags.h"

namespace coab::host {

namespace {

struct SpectrumCliOptions {
  std::string input;
  std::string output;
  std::string sheet;
  SpectrumFlags flags;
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
          {"fidelity_rejections", l.fidelity_rejections},
          {"cycle_rejections", l.cycle_rejections},
          {"construction", l.construction},
          {"blend_radius", num(l.blend_radius)},
          {"merged_faces", l.merged_faces},
          {"seconds", num(l.seconds)}};
}

}  // namespace

namespace {

int runSpectrum(const SpectrumCliOptions& o) {
  abstraction::SpectrumOptions options;
  const gpu::Context* context = nullptr;
  if (int rc = spectrumOptionsFromFlags(o.flags, "spectrum", &options, &context); rc != 0) {
    return rc;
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
                 o.input.c_str(), loaded->mesh.triangleCount(), o.flags.backend.c_str());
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
    j["blended_elements"] = report.blended_elements;
    j["merged_faces"] = report.merged_faces;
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
  addSpectrumFlags(cmd, o->flags);
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--json", o->json, "Print a JSON report (last line)");
  cmd->callback([o, &run] { run = [o] { return runSpectrum(*o); }; });
}

}  // namespace coab::host
