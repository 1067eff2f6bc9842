// `coabstract export IN --level K|first|last --format glb|gltf|obj [--resolution N] -o OUT`:
// tessellates one level of a spectrum (.coab or its .json form) and writes it as a mesh.
//
// Levels count from 1 (the most abstract); first = 1, last = the finest (the default). The mesh is
// a closed, outward-oriented triangle mesh from marching cubes on a grid of N cells along the
// longest side of the level's bounds (default 128), in the model's own units (the spectrum's
// transform applied), with per-vertex normals from the implicit function's gradient. The format
// defaults to OUT's extension.
// Exit codes: 0 ok, 1 the input cannot be read or is invalid, or the mesh cannot be written;
// 2 usage (unknown format or level word, a level the spectrum does not have, a resolution
// outside 4..2048).
#include <cstdio>
#include <memory>
#include <string>

#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "coab/mesh/mesh_io.h"
#include "commands.h"

namespace coab::host {

namespace {

struct ExportOptions {
  std::string input;
  std::string output;
  std::string level = "last";
  std::string format;
  int resolution = 128;
};

int runExport(const ExportOptions& o) {
  using namespace coab::implicit;
  const std::string format_name = o.format.empty() ? lowerExtension(o.output) : o.format;
  const std::optional<mesh::MeshFormat> format = mesh::formatFromName(format_name);
  if (!format || (*format != mesh::MeshFormat::kObj && *format != mesh::MeshFormat::kGltf &&
                  *format != mesh::MeshFormat::kGlb)) {
    std::fprintf(stderr, "coabstract: export: format \"%s\" (use glb, gltf or obj)\n",
                 format_name.c_str());
    return kExitUsage;
  }
  if (o.resolution < kMinResolution || o.resolution > kMaxResolution) {
    std::fprintf(stderr, "coabstract: export: resolution %d (must be %d..%d)\n", o.resolution,
                 kMinResolution, kMaxResolution);
    return kExitUsage;
  }
  int level = 0;
  if (o.level != "first" && o.level != "last") {
    std::size_t used = 0;
    try {
      level = std::stoi(o.level, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != o.level.size() || level < 1) {
      std::fprintf(stderr, "coabstract: export: level \"%s\" (a number from 1, first or last)\n",
                   o.level.c_str());
      return kExitUsage;
    }
  }
  Result<Spectrum> spectrum = readSpectrum(o.input);
  if (!spectrum.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", spectrum.error().message.c_str());
    return kExitBadInput;
  }
  if (o.level == "first") level = 1;
  if (o.level == "last") level = spectrum->levelCount();
  if (level > spectrum->levelCount()) {
    std::fprintf(stderr, "coabstract: %s: level %d does not exist (the spectrum has %d levels)\n",
                 o.input.c_str(), level, spectrum->levelCount());
    return kExitUsage;
  }
  TessellationOptions options;
  options.resolution = o.resolution;
  Status s = exportLevel(*spectrum, level, options, *format, o.output);
  if (!s.ok()) {
    std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), s.error().message.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

void addExportCommand(CLI::App& app, Action& run) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* cmd =
      app.add_subcommand("export", "Tessellate one level of a spectrum into a mesh file");
  cmd->add_option("input", options->input, "Spectrum file (.coab or .json)")->required();
  cmd->add_option("-o,--output", options->output, "Mesh file to write")->required();
  cmd->add_option("--level", options->level, "Level: a number from 1, first or last (default)");
  cmd->add_option("--format", options->format, "glb, gltf or obj (default: from the extension)");
  cmd->add_option("--resolution", options->resolution,
                  "Grid cells along the longest side (default 128)");
  cmd->callback([options, &run] { run = [options] { return runExport(*options); }; });
}

}  // namespace coab::host
