// The viewer's state and controls (viewer_controls.h): camera moves, levels, selection, styles,
// named views, and the script parser.
#include "coab/render/viewer_controls.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

namespace coab::render {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "viewer: " + message);
}

// v turned by `radians` about the unit axis k (Rodrigues' formula).
glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& k, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  return v * c + glm::cross(k, v) * s + k * glm::dot(k, v) * (1.0 - c);
}

std::string levelMessage(const ViewerState& s) {
  if (s.selected >= 0) {
    const auto i = static_cast<std::size_t>(s.selected);
    return "instance " + std::to_string(i) + ": level " + std::to_string(s.levels[i]) + " of " +
           std::to_string(s.level_counts[i]);
  }
  int lo = std::numeric_limits<int>::max(), hi = 0;
  for (int l : s.levels) {
    lo = std::min(lo, l);
    hi = std::max(hi, l);
  }
  return lo == hi ? "every instance: level " + std::to_string(lo)
                  : "every instance: levels " + std::to_string(lo) + ".." + std::to_string(hi);
}

}  // namespace

Camera cameraOfView(const implicit::SceneView& view) {
  Camera c;
  c.eye = view.eye;
  c.target = view.target;
  c.up = view.up;
  c.fov_y_degrees = view.fov_y_degrees;
  return c;
}

std::string listViews(const std::vector<implicit::SceneView>& views) {
  std::string names;
  for (const implicit::SceneView& v : views)
    names += "\"" + v.name + "\", ";
  return names + "auto";
}

Result<ViewerState> initialViewerState(const implicit::Scene& scene, const mesh::Aabb& bounds,
                                       double aspect, const LevelChoice& levels,
                                       std::string_view view, Style style) {
  ViewerState s;
  s.automatic = frameBounds(bounds, aspect);
  s.camera = s.automatic;
  if (view.empty() && !scene.views.empty()) view = scene.views.front().name;
  if (!view.empty() && view != "auto") {
    const int index = implicit::findSceneView(scene.views, view);
    if (index < 0) {
      return invalid("no view named \"" + std::string(view) +
                     "\" (the scene's views: " + listViews(scene.views) + ")");
    }
    s.camera = cameraOfView(scene.views[static_cast<std::size_t>(index)]);
    s.view_index = index;
  }
  s.home = s.camera;
  s.style = style;
  s.levels.reserve(scene.instances.size());
  s.level_counts.reserve(scene.instances.size());
  for (const implicit::SceneInstance& instance : scene.instances) {
    const int count = scene.spectra[instance.spectrum].levelCount();
    s.level_counts.push_back(count);
    s.levels.push_back(resolveLevel(levels, instance.level, count));
  }
  return s;
}

Result<ViewerChange> applyViewerAction(ViewerState& s, const ViewerAction& action,
                                       const std::vector<implicit::SceneView>& views) {
  ViewerChange change;
  Camera& c = s.camera;
  switch (action.kind) {
    case ViewerActionKind::kOrbit: {
      if (!std::isfinite(action.a) || !std::isfinite(action.b)) return invalid("orbit by NaN");
      const glm::dvec3 up(0.0, 1.0, 0.0);
      glm::dvec3 offset = rotate(c.eye - c.target, up, -action.a * kDeg);
      const double distance = glm::length(offset);
      // Elevation of the eye above the target, kept within 1 degree of the poles.
      const double elevation = std::asin(std::clamp(offset.y / distance, -1.0, 1.0));
      const double limit = (90.0 - 1.0) * kDeg;
      const double target_elevation = std::clamp(elevation + action.b * kDeg, -limit, limit);
      glm::dvec3 flat(offset.x, 0.0, offset.z);
      if (glm::length(flat) < 1e-12 * distance) {
        // Straight above or below (a named view may look so): turn from the view's up.
        flat = glm::dvec3(-c.up.x, 0.0, -c.up.z);
        if (glm::length(flat) < 1e-12) flat = glm::dvec3(0.0, 0.0, 1.0);
      }
      flat = glm::normalize(flat);
      offset = distance * (std::cos(target_elevation) * flat + std::sin(target_elevation) * up);
      c.eye = c.target + offset;
      c.up = up;
      s.view_index = -1;
      change.camera = true;
      break;
    }
    case ViewerActionKind::kPan: {
      if (!std::isfinite(action.a) || !std::isfinite(action.b)) return invalid("pan by NaN");
      const glm::dvec3 f = glm::normalize(c.target - c.eye);
      const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
      const glm::dvec3 u = glm::cross(r, f);
      const double h = 2.0 * glm::length(c.target - c.eye) * std::tan(0.5 * c.fov_y_degrees * kDeg);
      const glm::dvec3 shift = (-action.a * r + action.b * u) * h;
      c.eye += shift;
      c.target += shift;
      s.view_index = -1;
      change.camera = true;
      break;
    }
    case ViewerActionKind::kZoom: {
      if (!(action.a > 0.0) || !std::isfinite(action.a)) {
        return invalid("zoom factor " + std::to_string(action.a) + " (must be > 0)");
      }
      const double home = glm::length(s.home.eye - s.home.target);
      const double now = glm::length(c.eye - c.target);
      const double wanted = std::clamp(now * action.a, 1e-6 * home, 1e6 * home);
      c.eye = c.target + (c.eye - c.target) * (wanted / now);
      s.view_index = -1;
      change.camera = true;
      break;
    }
    case ViewerActionKind::kHome:
      c = s.home;
      change.camera = true;
      break;
    case ViewerActionKind::kLevelDelta:
    case ViewerActionKind::kLevelSet: {
      if (action.kind == ViewerActionKind::kLevelSet && action.n < 1) {
        return invalid("level " + std::to_string(action.n) + " (levels count from 1)");
      }
      auto apply = [&](std::size_t i) {
        const std::int64_t wanted =
            action.kind == ViewerActionKind::kLevelSet ? action.n : s.levels[i] + action.n;
        const int level = static_cast<int>(std::clamp<std::int64_t>(wanted, 1, s.level_counts[i]));
        if (level != s.levels[i]) change.levels = true;
        s.levels[i] = level;
      };
      if (s.selected >= 0) {
        apply(static_cast<std::size_t>(s.selected));
      } else {
        for (std::size_t i = 0; i < s.levels.size(); ++i)
          apply(i);
      }
      change.camera = change.levels;
      change.message = levelMessage(s);
      break;
    }
    case ViewerActionKind::kSelect: {
      const auto count = static_cast<std::int64_t>(s.levels.size());
      std::int64_t next = action.n;
      if (action.n == kSelectNext) {
        next = s.selected + 1 >= count ? kSelectNone : s.selected + 1;
      } else if (action.n == kSelectPrev) {
        next = s.selected == kSelectNone ? count - 1 : s.selected - 1;
      } else if (action.n != kSelectNone && (action.n < 0 || action.n >= count)) {
        return invalid("no instance " + std::to_string(action.n) + " (the scene has " +
                       std::to_string(count) + ")");
      }
      if (next < 0) next = kSelectNone;
      change.selection = next != s.selected;
      change.camera = change.selection;  // the highlight is drawn in the image
      s.selected = next;
      change.message = s.selected == kSelectNone ? "no instance selected" : levelMessage(s);
      break;
    }
    case ViewerActionKind::kStyleToggle:
    case ViewerActionKind::kStyleSet: {
      const Style next = action.kind == ViewerActionKind::kStyleToggle
                             ? (s.style == Style::kShaded ? Style::kPen : Style::kShaded)
                             : (action.n == 1 ? Style::kPen : Style::kShaded);
      change.style = next != s.style;
      s.style = next;
      change.message = s.style == Style::kShaded ? "style shaded" : "style pen";
      break;
    }
    case ViewerActionKind::kView:
    case ViewerActionKind::kViewNext: {
      int index = -1;
      if (action.kind == ViewerActionKind::kViewNext) {
        index = s.view_index + 1 < static_cast<int>(views.size()) ? s.view_index + 1 : -1;
      } else if (action.text != "auto") {
        index = implicit::findSceneView(views, action.text);
        if (index < 0) {
          return invalid("no view named \"" + action.text +
                         "\" (the scene's views: " + listViews(views) + ")");
        }
      }
      c = index < 0 ? s.automatic : cameraOfView(views[static_cast<std::size_t>(index)]);
      s.view_index = index;
      change.camera = true;
      change.message =
          index < 0 ? "view auto" : "view " + views[static_cast<std::size_t>(index)].name;
      break;
    }
    case ViewerActionKind::kScreenshot:
      break;
    case ViewerActionKind::kEscape: {
      if (s.selected == kSelectNone) {
        s.quit = true;
        break;
      }
      ViewerAction deselect;
      deselect.kind = ViewerActionKind::kSelect;
      deselect.n = kSelectNone;
      return applyViewerAction(s, deselect, views);
    }
    case ViewerActionKind::kQuit:
      s.quit = true;
      break;
  }
  return change;
}

namespace {

bool parseNumber(std::string_view word, double* out) {
  // from_chars for double: locale-independent, no leading '+' (allowed here by skipping it).
  if (!word.empty() && word.front() == '+') word.remove_prefix(1);
  const char* end = word.data() + word.size();
  const auto [ptr, ec] = std::from_chars(word.data(), end, *out);
  return ec == std::errc() && ptr == end && std::isfinite(*out);
}

bool parseInteger(std::string_view word, std::int64_t* out) {
  if (!word.empty() && word.front() == '+') word.remove_prefix(1);
  const char* end = word.data() + word.size();
  const auto [ptr, ec] = std::from_chars(word.data(), end, *out);
  return ec == std::errc() && ptr == end && !word.empty();
}

}  // namespace

Result<std::vector<ViewerAction>> parseViewerScript(std::string_view script) {
  std::vector<ViewerAction> actions;
  std::size_t number = 0;
  std::size_t start = 0;
  while (start <= script.size()) {
    std::size_t stop = script.find_first_of(";\n", start);
    if (stop == std::string_view::npos) stop = script.size();
    const std::string_view command = script.substr(start, stop - start);
    start = stop + 1;
    std::vector<std::string_view> words;
    for (std::size_t i = 0; i < command.size();) {
      while (i < command.size() && (command[i] == ' ' || command[i] == '\t' || command[i] == '\r'))
        ++i;
      std::size_t j = i;
      while (j < command.size() && command[j] != ' ' && command[j] != '\t' && command[j] != '\r')
        ++j;
      if (j > i) words.push_back(command.substr(i, j - i));
      i = j;
    }
    if (words.empty()) continue;
    ++number;
    const std::string name(words[0]);
    auto fail = [&](const std::string& why) {
      return makeError(ErrorCode::kParseError, "viewer script: command " + std::to_string(number) +
                                                   " (\"" + std::string(command) + "\"): " + why);
    };
    auto arity = [&](std::size_t lo, std::size_t hi) {
      return words.size() - 1 >= lo && words.size() - 1 <= hi;
    };
    ViewerAction a;
    if (name == "orbit" || name == "pan") {
      if (!arity(2, 2) || !parseNumber(words[1], &a.a) || !parseNumber(words[2], &a.b)) {
        return fail("takes two numbers");
      }
      a.kind = name == "orbit" ? ViewerActionKind::kOrbit : ViewerActionKind::kPan;
    } else if (name == "zoom") {
      if (!arity(1, 1) || !parseNumber(words[1], &a.a) || !(a.a > 0.0)) {
        return fail("takes one number > 0");
      }
      a.kind = ViewerActionKind::kZoom;
    } else if (name == "home" || name == "quit") {
      if (!arity(0, 0)) return fail("takes no argument");
      a.kind = name == "home" ? ViewerActionKind::kHome : ViewerActionKind::kQuit;
    } else if (name == "level") {
      if (!arity(1, 1) || !parseInteger(words[1], &a.n)) {
        return fail("takes +N, -N or a level K");
      }
      const char sign = words[1].front();
      if (sign == '+' || sign == '-') {
        a.kind = ViewerActionKind::kLevelDelta;
      } else if (a.n >= 1) {
        a.kind = ViewerActionKind::kLevelSet;
      } else {
        return fail("levels count from 1");
      }
    } else if (name == "select") {
      if (!arity(1, 1)) return fail("takes an instance index, next, prev or none");
      a.kind = ViewerActionKind::kSelect;
      if (words[1] == "next") {
        a.n = kSelectNext;
      } else if (words[1] == "prev") {
        a.n = kSelectPrev;
      } else if (words[1] == "none") {
        a.n = kSelectNone;
      } else if (!parseInteger(words[1], &a.n) || a.n < 0 || words[1].front() == '+') {
        return fail("takes an instance index, next, prev or none");
      }
    } else if (name == "style") {
      if (!arity(0, 1)) return fail("takes nothing, shaded or pen");
      if (words.size() == 1) {
        a.kind = ViewerActionKind::kStyleToggle;
      } else if (words[1] == "shaded" || words[1] == "pen") {
        a.kind = ViewerActionKind::kStyleSet;
        a.n = words[1] == "pen" ? 1 : 0;
      } else {
        return fail("takes nothing, shaded or pen");
      }
    } else if (name == "view") {
      if (!arity(1, 1)) return fail("takes a view name, next or auto");
      a.kind = words[1] == "next" ? ViewerActionKind::kViewNext : ViewerActionKind::kView;
      a.text = std::string(words[1]);
    } else if (name == "screenshot") {
      if (!arity(0, 1)) return fail("takes at most one path");
      a.kind = ViewerActionKind::kScreenshot;
      if (words.size() == 2) a.text = std::string(words[1]);
    } else {
      return fail(
          "unknown command (orbit, pan, zoom, home, level, select, style, view, "
          "screenshot, quit)");
    }
    actions.push_back(std::move(a));
  }
  return actions;
}

}  // namespace coab::render
