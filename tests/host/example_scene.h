// The scene the render and view CLI tests draw: the two example spectra of scenes/examples
// (house.json and box_with_hole.json, 2 levels each) and three instances, as a scene JSON object.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "host/cli_runner.h"

namespace coab::testing {

inline const std::filesystem::path kExampleSpectra =
    std::filesystem::path(COAB_TEST_DATA_DIR) / ".." / ".." / "scenes" / "examples";

// Instances: the house at level 2 (scale 1, at the origin), the box with a hole at level 1
// (scale 0.5, x = 1.2) and at level 2 (scale 0.8, x = -1.2), all with `rotation` (columns: the
// images of x, y, z).
inline nlohmann::json exampleScene(const nlohmann::json& rotation) {
  nlohmann::json scene;
  scene["format"] = "coab-scene";
  scene["version"] = 1;
  scene["spectra"] = nlohmann::json::array();
  for (const char* name : {"house.json", "box_with_hole.json"}) {
    scene["spectra"].push_back(nlohmann::json::parse(readAll(kExampleSpectra / name)));
  }
  auto instance = [&](int spectrum, int level, double scale, double tx) {
    return nlohmann::json{{"spectrum", spectrum},
                          {"level", level},
                          {"scale", scale},
                          {"rotation", rotation},
                          {"translation", {tx, 0, 0}}};
  };
  scene["instances"] = {instance(0, 2, 1.0, 0.0), instance(1, 1, 0.5, 1.2),
                        instance(1, 2, 0.8, -1.2)};
  return scene;
}

}  // namespace coab::testing
