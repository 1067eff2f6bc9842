// Abstraction spectra as deltas (DESIGN.md sections 5 and 7) and collection scenes.
//
// A spectrum is a sequence of levels. Level 1 (the most abstract form) holds one or more elements;
// every later level adds exactly one element, which may be a mirrored pair (geometry.h). Level k
// is the prefix of levels 1..k, so a file read in order can be rendered at any prefix.
//
// Geometry lives in the model's normalized frame (bounding-box centre at the origin, diagonal 1);
// `transform` maps it back to the model's own units and placement: model = scale * frame + offset.
//
// Stored precision: the files hold every real number as float32 (spectrum_file.h). A spectrum
// built in memory holds doubles; quantizeToFloat32 rounds them as the files will, and a builder
// should quantize each element before it evaluates or scores with it, so that what it measured
// is exactly what a reader of the file gets.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/core/utf8.h"
#include "coab/implicit/geometry.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::implicit {

inline constexpr std::size_t kMaxLevels = 4096;
inline constexpr std::size_t kMaxElements = 65536;  // over all levels of one spectrum
inline constexpr std::size_t kMaxLevelOneElements = 4096;
inline constexpr std::size_t kMaxSourceBytes = 1024;
inline constexpr double kMaxModelScale = 1e9;   // transform scale in (0, 1e9]
inline constexpr double kMaxModelOffset = 1e9;  // |offset component| <= 1e9

struct ModelTransform {
  double scale = 1.0;
  glm::dvec3 offset{0.0};
  glm::dvec3 apply(const glm::dvec3& frame_point) const { return scale * frame_point + offset; }
};

struct Level {
  std::vector<Element> elements;
};

struct Spectrum {
  std::string source;         // UTF-8 name of the source model (may be empty)
  ModelTransform transform;   // normalized frame -> model units
  mesh::Aabb bbox;            // the source model's bounding box in the normalized frame
  std::vector<Level> levels;  // levels[0] is level 1

  int levelCount() const { return static_cast<int>(levels.size()); }
  std::size_t elementCount() const;
  // Elements in levels 1..level (level clamped to [0, levelCount()]).
  std::size_t elementCountUpTo(int level) const;
};

// Ok when: 1..kMaxLevels levels; level 1 has 1..kMaxLevelOneElements elements and every later
// level exactly one; at most kMaxElements in all; the first element is positive; every element
// passes validateElement; source is valid UTF-8 without NUL of at most kMaxSourceBytes bytes;
// transform scale in (0, kMaxModelScale], offsets finite within kMaxModelOffset; bbox finite with
// min <= max and components within kMaxLength. Errors (kInvalidArgument) name the level and
// element ("level 3, element 0: ...", levels counted from 1, elements from 0 within the level).
Status validateSpectrum(const Spectrum& spectrum);

// Ok when `text` is valid UTF-8 (coab/core/utf8.h).
using coab::isValidUtf8;

// The elements of levels 1..level, in order. level must be in 1..levelCount().
std::vector<Element> elementsUpToLevel(const Spectrum& spectrum, int level);

// The geometry of level `level` (1..levelCount()). Errors: kInvalidArgument for a level out of
// range; those of AbstractionGeometry::build.
Result<AbstractionGeometry> geometryAtLevel(const Spectrum& spectrum, int level);

// Rounds every real number to the nearest float32 (what the files store). Values a float cannot
// hold (non-finite or beyond the float range) are left as they are, for validation to reject.
double roundToFloat32(double value);
void quantizeToFloat32(Element& element);
void quantizeToFloat32(Spectrum& spectrum);

// --- Collection scenes (.coabscene), filled by the co-abstraction stage ---

inline constexpr std::size_t kMaxSceneSpectra = 4096;
inline constexpr std::size_t kMaxSceneInstances = 1000000;

// One placed model: the chosen level of one spectrum under a similarity transform
// world = scale * rotation * model + translation (model: the spectrum's model units).
struct SceneInstance {
  std::uint32_t spectrum = 0;  // index into Scene::spectra
  int level = 1;               // 1..that spectrum's levelCount()
  double scale = 1.0;          // (0, kMaxModelScale]
  glm::dmat3 rotation{1.0};    // columns: the images of x, y, z; a rotation within kFrameTolerance
  glm::dvec3 translation{0.0};
};

// A named camera of a scene: a pinhole camera at `eye` looking at `target` (world units), `up`
// giving the roll, `fov_y_degrees` across the image height.
struct SceneView {
  std::string name;
  glm::dvec3 eye{0.0, 0.0, 3.0};
  glm::dvec3 target{0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fov_y_degrees = 40.0;
};
inline constexpr std::size_t kMaxSceneViews = 256;
inline constexpr std::size_t kMaxSceneViewNameBytes = 64;
inline constexpr double kMaxSceneViewFov = 170.0;  // fov_y_degrees in (0, 170)

struct Scene {
  std::vector<Spectrum> spectra;
  std::vector<SceneInstance> instances;
  // Named cameras (may be empty), in the order the scene lists them; the first is the default
  // view of a renderer (coabstract render --view).
  std::vector<SceneView> views;
};

// Ok when the view's name is non-empty valid UTF-8 without NUL of at most kMaxSceneViewNameBytes
// bytes; eye, target and up are finite within kMaxModelOffset; eye != target; up is not parallel
// to target - eye (|cross(unit view, unit up)| > 1e-9, as render::validateCamera); fov_y_degrees
// is in (0, kMaxSceneViewFov). Errors: kInvalidArgument naming the problem (not the view).
Status validateSceneView(const SceneView& view);

// The first rule of validateSceneView that `view` breaks, with the member it is about ("name",
// "eye", "target", "up" or "fov_y_degrees", for readers that name members in their errors) and
// validateSceneView's message; nullopt when the view is valid.
struct SceneViewProblem {
  const char* member = "";
  std::string message;
};
std::optional<SceneViewProblem> sceneViewProblem(const SceneView& view);

// The index of the view named `name` in `views`, or -1 (names are compared byte for byte).
int findSceneView(std::span<const SceneView> views, std::string_view name);

// Ok when: 1..kMaxSceneSpectra spectra, each valid; at most kMaxSceneInstances instances, each
// naming an existing spectrum and one of its levels, with a finite scale in (0, kMaxModelScale],
// a rotation (as for frames) and a finite translation within kMaxModelOffset; at most
// kMaxSceneViews views, each passing validateSceneView, with unique names. Errors: kLimitExceeded
// for the counts, kInvalidArgument otherwise ("instance 3: ...", "view 1 (street): ...", counted
// from 0).
Status validateScene(const Scene& scene);
// Spectra as above; instance and view numbers (scale, rotation, translation; eye, target, up,
// field of view) rounded the same way.
void quantizeToFloat32(Scene& scene);

}  // namespace coab::implicit
