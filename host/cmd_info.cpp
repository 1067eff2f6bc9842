// `coabstract info PATH... [--json]`: load meshes and report what is in them.
//
// Each PATH is a mesh file or a folder (its mesh files, sorted by name, not recursive). For every
// file it prints a human-readable report, or with --json one JSON object per line (the last line
// printed is therefore the last file's object):
//   file, format, vertices (as stored), triangles (after fan triangulation, before dropping),
//   dropped_degenerate, unreferenced_vertices, bbox_min, bbox_max (file units), surface_area,
//   warnings.
// Errors go to stderr, one line per bad file naming it; the exit code is 1 if any file was bad.
// Spectrum and scene files (.coab, .coabscene, .json) are reported by runCoabInfo
// (cmd_info_coab.cpp).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coab/mesh/mesh_io.h"
#include "commands.h"

namespace coab::host {

namespace fs = std::filesystem;

namespace {

struct InfoOptions {
  std::vector<std::string> paths;
  bool json = false;
};

// Expands folders into their mesh files (by extension), sorted; files are kept as given.
std::vector<fs::path> expandInputs(const std::vector<std::string>& inputs, bool& ok) {
  std::vector<fs::path> files;
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      Result<std::vector<fs::path>> found = meshFilesInFolder(input);
      if (!found.ok()) {
        std::fprintf(stderr, "coabstract: %s\n", found.error().message.c_str());
        ok = false;
        continue;
      }
      files.insert(files.end(), found->begin(), found->end());
    } else {
      files.emplace_back(input);
    }
  }
  return files;
}

nlohmann::json vec3Json(const glm::dvec3& v) {
  return nlohmann::json::array({v.x, v.y, v.z});
}

void printHuman(const mesh::LoadedMesh& m) {
  const mesh::LoadReport& r = m.report;
  const mesh::Aabb& b = m.mesh.bbox;
  const glm::dvec3 e = b.extent();
  std::printf("%s: %s, %llu vertices, %llu triangles\n", r.file.c_str(),
              std::string(mesh::formatName(r.format)).c_str(),
              static_cast<unsigned long long>(r.vertices),
              static_cast<unsigned long long>(r.triangles));
  std::printf("  dropped: %llu degenerate triangles, %llu unreferenced vertices\n",
              static_cast<unsigned long long>(r.dropped_degenerate),
              static_cast<unsigned long long>(r.unreferenced_vertices));
  std::printf("  bbox: [%g %g %g] .. [%g %g %g]  (size %g x %g x %g)\n", b.min.x, b.min.y, b.min.z,
              b.max.x, b.max.y, b.max.z, e.x, e.y, e.z);
  std::printf("  surface area: %g\n", m.mesh.surface_area);
  for (const std::string& w : r.warnings)
    std::printf("  warning: %s\n", w.c_str());
}

nlohmann::json reportJson(const mesh::LoadedMesh& m) {
  const mesh::LoadReport& r = m.report;
  nlohmann::json j;
  j["file"] = r.file;
  j["format"] = std::string(mesh::formatName(r.format));
  j["vertices"] = r.vertices;
  j["triangles"] = r.triangles;
  j["dropped_degenerate"] = r.dropped_degenerate;
  j["unreferenced_vertices"] = r.unreferenced_vertices;
  j["bbox_min"] = vec3Json(m.mesh.bbox.min);
  j["bbox_max"] = vec3Json(m.mesh.bbox.max);
  j["surface_area"] = m.mesh.surface_area;
  j["warnings"] = r.warnings;
  return j;
}

int runInfo(const InfoOptions& options) {
  bool ok = true;
  const std::vector<fs::path> files = expandInputs(options.paths, ok);
  for (const fs::path& file : files) {
    const std::string ext = lowerExtension(file);
    if (ext == "coab" || ext == "coabscene" || ext == "json") {
      if (runCoabInfo(file.string(), options.json) != kExitOk) ok = false;
      continue;
    }
    Result<mesh::LoadedMesh> loaded = mesh::loadMesh(file);
    if (!loaded.ok()) {
      std::fprintf(stderr, "coabstract: %s\n", loaded.error().message.c_str());
      ok = false;
      continue;
    }
    if (options.json) {
      std::cout << reportJson(loaded.value()).dump() << "\n";
    } else {
      printHuman(loaded.value());
    }
  }
  std::cout.flush();
  return ok ? kExitOk : kExitBadInput;
}

}  // namespace

void addInfoCommand(CLI::App& app, Action& run) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Load mesh files and report their contents");
  cmd->add_option("paths", options->paths,
                  "Mesh files (obj, gltf, glb, ply, off, stl), spectra (.coab, .json), scenes "
                  "(.coabscene) or folders")
      ->required();
  cmd->add_flag("--json", options->json, "One JSON object per file, one per line");
  cmd->callback([options, &run] { run = [options] { return runInfo(*options); }; });
}

}  // namespace coab::host
