// The interactive viewer's state and controls (coab/render/viewer.h), free of any window
// library so that they are tested on their own: the camera under orbit, pan and zoom, the level
// shown by each instance, the selected instance, the style and the named view, changed by
// actions that come from keys and the mouse or from a script.
//
// Camera moves keep the camera's own vectors (a named view renders exactly as
// `coabstract render --view NAME` until it is moved):
//   orbit(a, b)  the eye turns about the target: a degrees about the world up axis (+y), then b
//                degrees about the camera's right axis, stopping 1 degree short of straight up
//                or down; the up vector becomes +y.
//   pan(x, y)    eye and target move by (-x right + y up) * h, with h the height of the view at
//                the target's distance (2 d tan(fov / 2)): x, y are fractions of the image height,
//                so a drag of the mouse moves the scene with it.
//   zoom(f)      the eye moves to target + f (eye - target), keeping 1e-6 .. 1e6 times the
//                distance of the home view.
// Levels count from 1 as in SceneInstance; a level action applies to the selected instance, or
// to every instance when none is selected, clamped to each instance's own level count.
//
// Script syntax (`coabstract view --script`): commands separated by ';' or newlines, words by
// spaces:
//   orbit A B | pan X Y | zoom F | home
//   level +N | level -N | level K        (N >= 0, K >= 1)
//   select I | select next | select prev | select none
//   style | style shaded | style pen     (no word: toggle)
//   view NAME | view next | view auto    (auto: the automatic framing)
//   screenshot | screenshot PATH         (no path: the viewer's next numbered file)
//   quit
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"
#include "coab/render/camera.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"

namespace coab::render {

enum class ViewerActionKind {
  kOrbit,        // a = degrees about +y, b = degrees about the camera's right axis
  kPan,          // a, b = fractions of the image height (right, up)
  kZoom,         // a = distance factor (> 0)
  kHome,         // back to the initial view
  kLevelDelta,   // n = levels to add (negative: coarser)
  kLevelSet,     // n = the level (>= 1)
  kSelect,       // n = instance index, or kSelectNone / kSelectNext / kSelectPrev
  kStyleToggle,  //
  kStyleSet,     // n = 0 shaded, 1 pen
  kView,         // text = the view's name; "auto" the automatic framing
  kViewNext,     // the next named view (after the last: the automatic framing)
  kScreenshot,   // text = path, empty for the viewer's numbered file
  kEscape,       // deselect; with nothing selected, quit (the Escape key)
  kQuit,
};

struct ViewerAction {
  ViewerActionKind kind = ViewerActionKind::kQuit;
  double a = 0.0;
  double b = 0.0;
  std::int64_t n = 0;
  std::string text;
};

inline constexpr std::int64_t kSelectNone = -1;
inline constexpr std::int64_t kSelectNext = -2;
inline constexpr std::int64_t kSelectPrev = -3;

// What an action changed, so the viewer knows what to redo.
struct ViewerChange {
  bool camera = false;  // re-render
  bool levels = false;  // rebuild the render scene, then re-render
  bool style = false;   // re-compose (and re-render: the buffers are not kept)
  bool selection = false;
  std::string message;  // for the terminal (e.g. "level 3 of 7 on instance 2"); may be empty
};

struct ViewerState {
  Camera camera;
  Camera home;                    // the initial camera (kHome returns to it)
  Camera automatic;               // the automatic framing of the scene's bounds
  std::vector<int> levels;        // per instance, the level shown
  std::vector<int> level_counts;  // per instance, its spectrum's level count
  std::int64_t selected = kSelectNone;
  Style style = Style::kShaded;
  int view_index = -1;  // the named view shown (-1: automatic or moved)
  bool quit = false;
};

// The state for `scene` (valid: validateScene) on an image of the given aspect: every instance
// at the level resolveLevel gives, the automatic framing of `bounds` (frameBounds: the scene's
// world bounds, RenderScene::bounds), the camera at the named view `view` (empty: the scene's
// first view if any, else the automatic framing; "auto": the automatic framing).
// Errors: kInvalidArgument (an unknown view name, the message listing the scene's views).
Result<ViewerState> initialViewerState(const implicit::Scene& scene, const mesh::Aabb& bounds,
                                       double aspect, const LevelChoice& levels,
                                       std::string_view view, Style style);

// The views' names quoted, then auto, for messages: "front", "back", auto.
std::string listViews(const std::vector<implicit::SceneView>& views);

// Applies one action (kScreenshot and kQuit only set quit or report: the viewer takes the
// screenshot). Errors: kInvalidArgument (an instance index out of range, an unknown view name,
// a zoom factor not in (0, inf)); the state is unchanged then.
Result<ViewerChange> applyViewerAction(ViewerState& state, const ViewerAction& action,
                                       const std::vector<implicit::SceneView>& views);

// The actions of a script (syntax above). Errors: kParseError naming the command (1-based) and
// what is wrong with it.
Result<std::vector<ViewerAction>> parseViewerScript(std::string_view script);

// The camera of a named view (its eye, target, up and field of view).
Camera cameraOfView(const implicit::SceneView& view);

}  // namespace coab::render
