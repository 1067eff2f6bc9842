// `coabstract export IN --level K|first|last --format glb|gltf|obj [--resolution N] -o OUT`:
// tessellates one level of a spectrum (.coab or its .json form) and writes it as a mesh.
// `coabstract export SCENE [--model I] --level chosen|first|last|K ...`: for a scene
// (.coabscene or its .json form), without --model, every instance at its level (chosen, the
// default: the level the co-abstraction chose; first, last or K: that level of every model, K
// clamped to each model's last level) in world coordinates, one named mesh per instance in one
// glTF scene (or one OBJ group per instance); with --model I (0-based, in input order) model I
// alone, in its own units, at the chosen level of its first instance, first, last or K.
//
// Levels count from 1 (the most abstract); first = 1, last = the finest (the default). The mesh is
// a closed, outward-oriented triangle mesh from marching cubes on a grid of N cells along the
// longest side of the level's bounds (default 128), in the model's own units (the spectrum's
// transform applied), with per-vertex normals from the implicit function's gradient. The format
// defaults to OUT's extension.
// Exit codes: 0 ok, 1 the input cannot be read or is invalid, or the mesh cannot be written;
// 2 usage (unknown format or level word, a level the spectrum does not have, a resolution
// outside 4..2048).
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "coab/mesh/mesh_io.h"
#include "coab/mesh/mesh_writer.h"
#include "commands.h"

namespace coab::host {

namespace {

struct ExportOptions {
  std::string input;
  std::string output;
  std::string level;  // default: last for a spectrum, chosen for a scene
  std::string format;
  int resolution = 128;
  int model = -1;  // scenes: -1 = every instance
};

// The level `word` (parseLevelWord) names in a spectrum of `count` levels whose chosen level is
// `chosen`; K is clamped to count when `clamp`.
int resolveLevel(int word, int count, int chosen, bool clamp) {
  if (word == kLevelFirst) return 1;
  if (word == kLevelLast) return count;
  if (word == kLevelChosen) return chosen;
  return clamp ? std::min(word, count) : word;
}

int runSceneExport(const ExportOptions& o, const implicit::Scene& scene, mesh::MeshFormat format,
                   int level_word) {
  using namespace coab::implicit;
  TessellationOptions options;
  options.resolution = o.resolution;
  if (o.model >= 0) {
    if (o.model >= static_cast<int>(scene.spectra.size())) {
      std::fprintf(stderr, "coabstract: %s: model %d does not exist (the scene has %zu)\n",
                   o.input.c_str(), o.model, scene.spectra.size());
      return kExitUsage;
    }
    const Spectrum& spectrum = scene.spectra[static_cast<std::size_t>(o.model)];
    int chosen = spectrum.levelCount();
    for (const SceneInstance& instance : scene.instances) {
      if (instance.spectrum == static_cast<std::uint32_t>(o.model)) {
        chosen = instance.level;
        break;
      }
    }
    const int level = resolveLevel(level_word, spectrum.levelCount(), chosen, false);
    if (level > spectrum.levelCount()) {
      std::fprintf(stderr, "coabstract: %s: model %d has %d levels, not %d\n", o.input.c_str(),
                   o.model, spectrum.levelCount(), level);
      return kExitUsage;
    }
    if (Status s = exportLevel(spectrum, level, options, format, o.output); !s.ok()) {
      std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), s.error().message.c_str());
      return kExitBadInput;
    }
    return kExitOk;
  }
  if (scene.instances.empty()) {
    std::fprintf(stderr, "coabstract: %s: the scene has no instance to export\n", o.input.c_str());
    return kExitBadInput;
  }
  // One tessellation per (spectrum, level), in model units, shared by its instances.
  std::map<std::pair<std::uint32_t, int>, Tessellation> tessellations;
  std::vector<Tessellation> placed;
  std::vector<mesh::NamedMeshView> views;
  placed.reserve(scene.instances.size());
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    const SceneInstance& instance = scene.instances[i];
    const Spectrum& spectrum = scene.spectra[instance.spectrum];
    const int level = resolveLevel(level_word, spectrum.levelCount(), instance.level, true);
    const auto key = std::make_pair(instance.spectrum, level);
    auto it = tessellations.find(key);
    if (it == tessellations.end()) {
      Result<AbstractionGeometry> g = geometryAtLevel(spectrum, level);
      Result<Tessellation> t = g.ok() ? tessellate(*g, options) : Result<Tessellation>(g.error());
      if (!t.ok()) {
        std::fprintf(stderr, "coabstract: %s: instance %zu (model %u, level %d): %s\n",
                     o.input.c_str(), i, instance.spectrum, level, t.error().message.c_str());
        return kExitBadInput;
      }
      applyTransform(spectrum.transform, *t);
      it = tessellations.emplace(key, std::move(*t)).first;
    }
    Tessellation world = it->second;
    for (glm::vec3& p : world.positions) {
      p = glm::vec3(instance.scale * (instance.rotation * glm::dvec3(p)) + instance.translation);
    }
    for (glm::vec3& n : world.normals)
      n = glm::vec3(instance.rotation * glm::dvec3(n));
    placed.push_back(std::move(world));
  }
  for (std::size_t i = 0; i < placed.size(); ++i) {
    const SceneInstance& instance = scene.instances[i];
    const Spectrum& spectrum = scene.spectra[instance.spectrum];
    mesh::NamedMeshView view;
    view.name =
        (spectrum.source.empty() ? "model " + std::to_string(instance.spectrum) : spectrum.source) +
        " #" + std::to_string(i);
    view.mesh.positions = placed[i].positions;
    view.mesh.triangles = placed[i].triangles;
    view.mesh.normals = placed[i].normals;
    views.push_back(std::move(view));
  }
  if (Status s = mesh::writeMeshScene(o.output, views, format); !s.ok()) {
    std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), s.error().message.c_str());
    return kExitBadInput;
  }
  return kExitOk;
}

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
  Result<std::string> bytes = readFile(o.input, kMaxImplicitFileBytes);
  if (!bytes.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", bytes.error().message.c_str());
    return kExitBadInput;
  }
  const bool is_scene = detectKind(*bytes) == kKindScene;
  const std::string level_text = o.level.empty() ? (is_scene ? "chosen" : "last") : o.level;
  const std::optional<int> level_word = parseLevelWord(level_text);
  if (!level_word || (!is_scene && *level_word == kLevelChosen)) {
    std::fprintf(stderr, "coabstract: export: level \"%s\" (a number from 1, first, last%s)\n",
                 level_text.c_str(), is_scene ? " or chosen" : "");
    return kExitUsage;
  }
  if (is_scene) {
    Result<Scene> scene = decodeScene(*bytes);
    if (!scene.ok()) {
      std::fprintf(stderr, "coabstract: %s: %s\n", o.input.c_str(), scene.error().message.c_str());
      return kExitBadInput;
    }
    return runSceneExport(o, *scene, *format, *level_word);
  }
  if (o.model >= 0) {
    std::fprintf(stderr, "coabstract: export: --model applies to scene files only\n");
    return kExitUsage;
  }
  Result<Spectrum> spectrum = readSpectrum(o.input);
  if (!spectrum.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", spectrum.error().message.c_str());
    return kExitBadInput;
  }
  const int level = resolveLevel(*level_word, spectrum->levelCount(), 0, false);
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

std::optional<int> parseLevelWord(const std::string& word) {
  if (word == "first") return kLevelFirst;
  if (word == "last") return kLevelLast;
  if (word == "chosen") return kLevelChosen;
  std::size_t used = 0;
  int level = 0;
  try {
    level = std::stoi(word, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != word.size() || level < 1) return std::nullopt;
  return level;
}

void addExportCommand(CLI::App& app, Action& run) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* cmd =
      app.add_subcommand("export", "Tessellate one level of a spectrum into a mesh file");
  cmd->add_option("input", options->input, "Spectrum or scene file (.coab, .coabscene or .json)")
      ->required();
  cmd->add_option("-o,--output", options->output, "Mesh file to write")->required();
  cmd->add_option(
      "--level", options->level,
      "Level: a number from 1, first, last (spectrum default) or chosen (scene default)");
  cmd->add_option("--model", options->model, "Scenes: export model I (0-based) alone");
  cmd->add_option("--format", options->format, "glb, gltf or obj (default: from the extension)");
  cmd->add_option("--resolution", options->resolution,
                  "Grid cells along the longest side (default 128)");
  cmd->callback([options, &run] { run = [options] { return runExport(*options); }; });
}

}  // namespace coab::host
