// `coabstract info` for spectrum (.coab, .json) and scene (.coabscene) files.
//
// Spectrum: the encoding, version and size in bytes, the source name and transform, and for each
// level the elements and subvolumes it adds (a mirrored pair is two subvolumes), how many are
// positive and negative, the Lipschitz bound of the level's F, and the level's volume: in model
// units, and normalized by the source model's bounding-box volume (DESIGN.md section 3: an axis
// thinner than 1% of the box diagonal counts as 1%). Volumes are those of the marching-cubes mesh
// at resolution 64 (tessellate.h), within about 1% for the shapes of scenes/examples.
// Scene: the spectra (levels, source) and the instances (spectrum, level).
// With --json, one JSON object per file on one line:
//   {"file", "kind": "spectrum", "encoding": "binary"|"json", "version", "bytes", "source",
//    "transform": {"scale", "offset"}, "levels", "elements", "volume_resolution",
//    "level_info": [{"level", "elements", "subvolumes", "positive", "negative", "lipschitz",
//                    "volume", "normalized_volume"}]}
//   {"file", "kind": "scene", "encoding", "version", "bytes", "spectra": [{"source", "levels"}],
//    "instances": [{"spectrum", "level"}], "views": [names]} (version 2 when the scene has views)
// Returns 0, or 1 when the file cannot be read or is invalid (the message names it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "commands.h"

namespace coab::host {

namespace {

constexpr int kVolumeResolution = 64;

struct LevelInfo {
  int elements = 0;
  int subvolumes = 0;
  int positive = 0;
  int negative = 0;
  double lipschitz = 1.0;
  double volume = 0.0;             // model units
  double normalized_volume = 0.0;  // over the source bbox volume
};

// The source bbox volume with every axis at least 1% of the diagonal.
double boxVolume(const mesh::Aabb& box) {
  const glm::dvec3 e = box.extent();
  const double floor = 0.01 * glm::length(e);
  double v = 1.0;
  for (int k = 0; k < 3; ++k)
    v *= std::max(e[k], floor);
  return v;
}

Result<std::vector<LevelInfo>> levelInfo(const implicit::Spectrum& s) {
  std::vector<LevelInfo> out;
  const double box = boxVolume(s.bbox);
  for (int l = 1; l <= s.levelCount(); ++l) {
    LevelInfo info;
    for (const implicit::Element& e : s.levels[static_cast<std::size_t>(l - 1)].elements) {
      ++info.elements;
      const int n = e.mirrored ? 2 : 1;
      info.subvolumes += n;
      (e.sign == implicit::Sign::kPositive ? info.positive : info.negative) += n;
    }
    Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(s, l);
    if (!g.ok()) return g.error();
    info.lipschitz = g->lipschitz();
    implicit::TessellationOptions options;
    options.resolution = kVolumeResolution;
    options.normals = false;
    options.optimize = false;
    Result<implicit::Tessellation> t = implicit::tessellate(*g, options);
    const double v = t.ok() ? implicit::enclosedVolume(t->positions, t->triangles) : 0.0;
    info.normalized_volume = box > 0.0 ? v / box : 0.0;
    info.volume = v * s.transform.scale * s.transform.scale * s.transform.scale;
    out.push_back(info);
  }
  return out;
}

nlohmann::json vec3Json(const glm::dvec3& v) {
  return nlohmann::json::array({v.x, v.y, v.z});
}

int spectrumInfo(const std::string& path, const std::string& bytes, bool json) {
  using namespace coab::implicit;
  Result<Spectrum> s =
      lowerExtension(path) == "coab" ? decodeSpectrumBinary(bytes) : decodeSpectrum(bytes);
  if (!s.ok()) {
    std::fprintf(stderr, "coabstract: %s: %s\n", path.c_str(), s.error().message.c_str());
    return kExitBadInput;
  }
  Result<std::vector<LevelInfo>> levels = levelInfo(*s);
  if (!levels.ok()) {
    std::fprintf(stderr, "coabstract: %s: %s\n", path.c_str(), levels.error().message.c_str());
    return kExitBadInput;
  }
  const bool binary = detectEncoding(bytes) == Encoding::kBinary;
  if (json) {
    nlohmann::json j;
    j["file"] = path;
    j["kind"] = "spectrum";
    j["encoding"] = binary ? "binary" : "json";
    j["version"] = kFormatVersion;
    j["bytes"] = bytes.size();
    j["source"] = s->source;
    j["transform"] = {{"scale", s->transform.scale}, {"offset", vec3Json(s->transform.offset)}};
    j["levels"] = s->levelCount();
    j["elements"] = s->elementCount();
    j["volume_resolution"] = kVolumeResolution;
    j["level_info"] = nlohmann::json::array();
    for (std::size_t l = 0; l < levels->size(); ++l) {
      const LevelInfo& i = (*levels)[l];
      j["level_info"].push_back({{"level", l + 1},
                                 {"elements", i.elements},
                                 {"subvolumes", i.subvolumes},
                                 {"positive", i.positive},
                                 {"negative", i.negative},
                                 {"lipschitz", i.lipschitz},
                                 {"volume", i.volume},
                                 {"normalized_volume", i.normalized_volume}});
    }
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf("%s: spectrum (%s, version %u), %zu bytes, %d levels, %zu elements\n", path.c_str(),
              binary ? "binary" : "json", static_cast<unsigned>(kFormatVersion), bytes.size(),
              s->levelCount(), s->elementCount());
  if (!s->source.empty()) std::printf("  source: %s\n", s->source.c_str());
  std::printf("  transform: scale %g, offset [%g %g %g]\n", s->transform.scale,
              s->transform.offset.x, s->transform.offset.y, s->transform.offset.z);
  for (std::size_t l = 0; l < levels->size(); ++l) {
    const LevelInfo& i = (*levels)[l];
    std::printf(
        "  level %zu: %s%d element%s, %d subvolume%s (%d positive, %d negative), "
        "volume %.6g (normalized %.6g), Lipschitz bound %.6g\n",
        l + 1, l == 0 ? "" : "+", i.elements, i.elements == 1 ? "" : "s", i.subvolumes,
        i.subvolumes == 1 ? "" : "s", i.positive, i.negative, i.volume, i.normalized_volume,
        i.lipschitz);
  }
  std::printf("  volumes: marching-cubes mesh at resolution %d, model units\n", kVolumeResolution);
  return kExitOk;
}

int sceneInfo(const std::string& path, const std::string& bytes, bool json) {
  using namespace coab::implicit;
  Result<Scene> s =
      lowerExtension(path) == "coabscene" ? decodeSceneBinary(bytes) : decodeScene(bytes);
  if (!s.ok()) {
    std::fprintf(stderr, "coabstract: %s: %s\n", path.c_str(), s.error().message.c_str());
    return kExitBadInput;
  }
  const bool binary = detectEncoding(bytes) == Encoding::kBinary;
  const unsigned version = s->views.empty() ? kFormatVersion : kSceneViewsVersion;
  if (json) {
    nlohmann::json j;
    j["file"] = path;
    j["kind"] = "scene";
    j["encoding"] = binary ? "binary" : "json";
    j["version"] = version;
    j["bytes"] = bytes.size();
    j["spectra"] = nlohmann::json::array();
    for (const Spectrum& sp : s->spectra) {
      j["spectra"].push_back({{"source", sp.source}, {"levels", sp.levelCount()}});
    }
    j["instances"] = nlohmann::json::array();
    for (const SceneInstance& in : s->instances) {
      j["instances"].push_back({{"spectrum", in.spectrum}, {"level", in.level}});
    }
    j["views"] = nlohmann::json::array();
    for (const SceneView& v : s->views)
      j["views"].push_back(v.name);
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf("%s: scene (%s, version %u), %zu bytes, %zu spectra, %zu instances\n", path.c_str(),
              binary ? "binary" : "json", version, bytes.size(), s->spectra.size(),
              s->instances.size());
  if (!s->views.empty()) {
    std::string names;
    for (const SceneView& v : s->views)
      names += (names.empty() ? "" : ", ") + v.name;
    std::printf("  views: %s\n", names.c_str());
  }
  for (std::size_t i = 0; i < s->spectra.size(); ++i) {
    std::printf("  spectrum %zu: %d levels%s%s\n", i, s->spectra[i].levelCount(),
                s->spectra[i].source.empty() ? "" : ", source ", s->spectra[i].source.c_str());
  }
  for (std::size_t i = 0; i < s->instances.size(); ++i) {
    std::printf("  instance %zu: spectrum %u, level %d\n", i, s->instances[i].spectrum,
                s->instances[i].level);
  }
  return kExitOk;
}

}  // namespace

int runCoabInfo(const std::string& path, bool json) {
  Result<std::string> bytes = readFile(path, implicit::kMaxImplicitFileBytes);
  if (!bytes.ok()) {
    std::fprintf(stderr, "coabstract: %s\n", bytes.error().message.c_str());
    return kExitBadInput;
  }
  const std::string ext = lowerExtension(path);
  const std::uint16_t kind = ext == "coab"        ? implicit::kKindSpectrum
                             : ext == "coabscene" ? implicit::kKindScene
                                                  : implicit::detectKind(*bytes);
  int rc = kind == implicit::kKindScene ? sceneInfo(path, *bytes, json)
                                        : spectrumInfo(path, *bytes, json);
  std::cout.flush();
  return rc;
}

}  // namespace coab::host
