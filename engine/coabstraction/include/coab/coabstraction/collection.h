// The co-abstraction of a collection, end to end (paper section 4; DESIGN.md sections 2, 6, 9):
// mesh files -> spectra and their level data (cached) -> the entropy objective -> one level per
// model -> an implicit scene and its quality metrics.
//
//   modelData        one model: spectrum (abstraction::buildSpectrum), per-level entropy and
//                    fidelity from the builder's report, AD histograms of every level and of the
//                    original (ad_histogram.h);
//   loadModels       every input through the cache (spectrum_cache.h) when one is given;
//   coabstract       the objective (entropy.h) and the search (optimizer.h), then the metrics
//                    (metrics.h) and the scene.
//
// Placement: instances come from a placement file (readPlacement) or are laid out on a grid
// (gridPlacement): each model scaled to a box diagonal of 1, standing on y = 0 (its box's lowest
// y), centred in cells of 1.25 along x and z, ceil(sqrt(k)) to a row, in input order.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "coab/abstraction/spectrum_builder.h"
#include "coab/coabstraction/ad_histogram.h"
#include "coab/coabstraction/entropy.h"
#include "coab/coabstraction/optimizer.h"
#include "coab/coabstraction/spectrum_cache.h"
#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"

namespace coab::gpu {
class Context;
}

namespace coab::coabstraction {

// world = scale * rotation * model + translation (model: the mesh's own units).
struct Placement {
  double scale = 1.0;
  glm::dmat3 rotation{1.0};
  glm::dvec3 translation{0.0};
};

// One model of a collection and where its instances go (empty: the grid decides).
struct CollectionInput {
  std::filesystem::path file;
  std::vector<Placement> instances;
};

// A placement file's content: the models with their instances, and the named cameras of the
// scene (implicit::SceneView, in file order; may be empty).
struct PlacementFile {
  std::vector<CollectionInput> models;
  std::vector<implicit::SceneView> views;
};

// Reads a placement file (docs/FORMAT.md, "Placement files"): JSON
//   {"format": "coab-placement", "version": 1,
//    "models": [{"file": "relative/or/absolute.obj",
//                "instances": [{"translation": [x, y, z], "scale": s,
//                               "rotation": {"axis": [x, y, z], "degrees": d}}]}],
//    "views": [{"name": "street", "eye": [x, y, z], "target": [x, y, z], "up": [x, y, z],
//               "fov_y_degrees": f}]}
// with "scale" (default 1, in (0, 1e6]) and "rotation" (default none) optional, at most 4096
// models and 10^6 instances in all. "views" is optional (at most implicit::kMaxSceneViews, world
// units), and in a view "up" (default +y) and "fov_y_degrees" (default 40) are; each view must
// pass implicit::validateSceneView (a unique name of 1..64 bytes, eye != target within 1e9, up
// not parallel to the view direction, a field of view in (0, 170) degrees). A file name is resolved
// against the placement file's folder, except one that starts with "data:", which is resolved
// against `data_dir` (the development collections' folder, scripts/fetch_data.sh; an error when
// `data_dir` is empty), so that the sample scenes of scenes/ can name those meshes without copying
// them. Errors (kParseError, naming the file and the member path): malformed JSON, unknown or
// duplicate members, wrong types, non-finite or out-of-range numbers, a zero rotation axis, a model
// without instances, a "data:" name without a data folder, a bad view ("placement.views[0].eye:
// ..."); kIoError / kLimitExceeded from reading.
Result<PlacementFile> readPlacementFile(const std::filesystem::path& path,
                                        const std::filesystem::path& data_dir = {});
// The models of readPlacementFile (its views dropped), with its errors.
Result<std::vector<CollectionInput>> readPlacement(const std::filesystem::path& path,
                                                   const std::filesystem::path& data_dir = {});

// Grid placement of `spectra` as described above.
std::vector<Placement> gridPlacement(std::span<const implicit::Spectrum> spectra);

struct CollectionOptions {
  abstraction::SpectrumOptions spectrum;
  AdOptions histograms;
  EntropyOptions entropy;
  OptimizerOptions optimizer;
  std::filesystem::path cache_dir;        // empty: no cache
  const gpu::Context* context = nullptr;  // for spectrum.backend == kGpu
};

// Builds one model's data from a mesh file's bytes (`name` for messages and the spectrum's source
// field). Errors: those of mesh::readMesh-like parsing (naming `name`), buildSpectrum and the
// histograms.
Result<ModelData> modelData(const std::filesystem::path& file, const CollectionOptions& options,
                            const abstraction::SpectrumProgress& progress = {});

struct LoadedModel {
  std::filesystem::path file;
  ModelData data;
  bool from_cache = false;
  double seconds = 0.0;     // building (0 when from the cache)
  std::string stop_reason;  // the spectrum's stop rule (empty when from the cache)
};

// Events of loadModels, for progress on the terminal.
struct LoadEvent {
  enum class Kind { kCacheHit, kBuilding, kBuilt, kCacheRebuilt, kCacheNotStored, kLevel };
  Kind kind = Kind::kBuilding;
  int model = 0;  // index in the inputs
  int models = 0;
  // kCacheRebuilt: why the entry was rejected; kCacheNotStored: why it could not be written (the
  // model is used all the same); kLevel: the level line.
  std::string message;
};
using LoadProgress = std::function<void(const LoadEvent&)>;

// Every input's data, in input order: from the cache when an entry exists and reads back intact,
// else built (and stored when a cache is given; a corrupted entry is rebuilt and replaced; a cache
// that cannot be written is reported as kCacheNotStored and does not stop the collection).
// Errors: the first model that cannot be built or read (the message names its file).
Result<std::vector<LoadedModel>> loadModels(std::span<const std::filesystem::path> files,
                                            const CollectionOptions& options,
                                            const LoadProgress& progress = {});

struct CollectionMetrics {
  double identity_accuracy_coabstraction = 0.0;
  double identity_accuracy_full_abstraction = 0.0;  // level 1 of every model
  double consistency = 0.0;                         // std. dev. of the chosen levels' H^n
  double consistency_full_abstraction = 0.0;        // the same for level 1 of every model
  double mean_chamfer = -1.0;                       // of the chosen levels (-1: not measured)
  double max_chamfer = -1.0;
  std::uint64_t bytes_scene = 0;   // the binary .coabscene
  std::uint64_t bytes_meshes = 0;  // the source mesh files
};

struct CollectionResult {
  std::vector<int> chosen;  // 1-based level per model
  OptimizerResult optimizer;
  EntropyTerms terms;  // of the chosen levels
  CollectionMetrics metrics;
  implicit::Scene scene;  // spectra in input order, instances at the chosen levels
};

// The co-abstraction of loaded models. `placements[i]` (may be empty, or empty per model) places
// model i; models without placements go on the grid. `views` (a placement file's, may be empty)
// become the scene's named cameras, in order. Errors: those of CoabstractionObjective::build and
// optimizeLevels; kInvalidArgument for a placement or view that fails validateScene.
Result<CollectionResult> coabstract(std::span<const ModelData> models,
                                    std::span<const std::vector<Placement>> placements,
                                    const CollectionOptions& options,
                                    std::span<const implicit::SceneView> views = {});

// The objective inputs of loaded models (histograms and entropies).
std::vector<ModelEntropyInput> entropyInputs(std::span<const ModelData> models);

}  // namespace coab::coabstraction
