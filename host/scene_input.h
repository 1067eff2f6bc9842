// The input of the commands that show scenes (render, view): a scene file (.coabscene or its
// JSON form) or one spectrum (.coab or its JSON form), the latter as a scene of one instance at
// the identity, at its last level; and the level and view words both commands take.
#pragma once

#include <string>

#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"
#include "coab/render/render_scene.h"

namespace coab::host {

struct SceneInput {
  std::string path;
  implicit::Scene scene;
  bool is_scene = false;  // false: a spectrum wrapped as one instance
};

// Errors: those of readFile (kIoError, kLimitExceeded over implicit::kMaxImplicitFileBytes) and
// of the decoders (kParseError, ...), with the path in the message.
Result<SceneInput> readSceneInput(const std::string& path);

// The default level word of the input: "chosen" for a scene, "last" for a spectrum.
std::string defaultLevelWord(const SceneInput& in);

// The levels a level word (parseLevelWord: chosen, first, last, K) names for the input.
// Errors: kInvalidArgument, a message for a usage line: an unknown word, chosen for a spectrum,
// a level K the spectrum does not have (in a scene K is clamped to each model's last level).
Result<render::LevelChoice> levelChoiceOf(const SceneInput& in, const std::string& word);

// The named view `name` of the input: "" is the scene's first view when it has views; "auto"
// (or "" without views) is nullptr, the automatic framing. Errors: kInvalidArgument naming the
// input's views (render::listViews).
Result<const implicit::SceneView*> viewOf(const SceneInput& in, const std::string& name);

}  // namespace coab::host
