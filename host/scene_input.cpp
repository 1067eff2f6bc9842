// Scene or spectrum input of render and view, and their level and view words (scene_input.h).
#include "scene_input.h"

#include <optional>
#include <utility>

#include "coab/core/file_io.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/render/viewer_controls.h"
#include "commands.h"

namespace coab::host {

Result<SceneInput> readSceneInput(const std::string& path) {
  Result<std::string> bytes = readFile(path, implicit::kMaxImplicitFileBytes);
  if (!bytes.ok()) return bytes.error();
  SceneInput in;
  in.path = path;
  in.is_scene = implicit::detectKind(*bytes) == implicit::kKindScene;
  if (in.is_scene) {
    Result<implicit::Scene> s = implicit::decodeScene(*bytes);
    if (!s.ok()) return s.error().withContext(path);
    in.scene = std::move(s).value();
    return in;
  }
  Result<implicit::Spectrum> s = implicit::decodeSpectrum(*bytes);
  if (!s.ok()) return s.error().withContext(path);
  implicit::SceneInstance instance;
  instance.level = s->levelCount();
  in.scene.spectra.push_back(std::move(s).value());
  in.scene.instances.push_back(instance);
  return in;
}

std::string defaultLevelWord(const SceneInput& in) {
  return in.is_scene ? "chosen" : "last";
}

Result<render::LevelChoice> levelChoiceOf(const SceneInput& in, const std::string& word) {
  const std::optional<int> level = parseLevelWord(word);
  if (!level || (!in.is_scene && *level == kLevelChosen)) {
    return makeError(ErrorCode::kInvalidArgument,
                     "--level \"" + word + "\" (a number from 1, first, last" +
                         (in.is_scene ? ", or chosen)" : "; chosen applies to scenes)"));
  }
  if (*level == kLevelChosen) return render::LevelChoice{true, 0};
  if (*level == kLevelFirst) return render::LevelChoice{false, 0};
  if (*level == kLevelLast) return render::LevelChoice{false, -1};
  if (!in.is_scene && *level > in.scene.spectra.front().levelCount()) {
    return makeError(ErrorCode::kInvalidArgument,
                     "level " + std::to_string(*level) + " does not exist (" + in.path + " has " +
                         std::to_string(in.scene.spectra.front().levelCount()) + " levels)");
  }
  return render::LevelChoice{false, *level};
}

Result<const implicit::SceneView*> viewOf(const SceneInput& in, const std::string& name) {
  const std::vector<implicit::SceneView>& views = in.scene.views;
  if (name.empty()) return views.empty() ? nullptr : &views.front();
  if (name == "auto") return nullptr;
  const int index = implicit::findSceneView(views, name);
  if (index < 0) {
    return makeError(ErrorCode::kInvalidArgument,
                     "--view \"" + name + "\": " + in.path +
                         " has no such view (its views: " + render::listViews(views) + ")");
  }
  return &views[static_cast<std::size_t>(index)];
}

}  // namespace coab::host
