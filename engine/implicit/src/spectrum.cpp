// Spectra as level deltas and collection scenes: validation of the whole content, level prefixes,
// and rounding to the stored float32 precision (DESIGN.md sections 5 and 7).
#include "coab/implicit/spectrum.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <glm/geometric.hpp>

namespace coab::implicit {

namespace {

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool within(const glm::dvec3& v, double bound) {
  return std::abs(v.x) <= bound && std::abs(v.y) <= bound && std::abs(v.z) <= bound;
}

void round3(glm::dvec3& v) {
  for (int k = 0; k < 3; ++k)
    v[k] = roundToFloat32(v[k]);
}

}  // namespace

std::size_t Spectrum::elementCount() const {
  return elementCountUpTo(levelCount());
}

std::size_t Spectrum::elementCountUpTo(int level) const {
  std::size_t n = 0;
  const int last = std::min(std::max(level, 0), levelCount());
  for (int i = 0; i < last; ++i)
    n += levels[static_cast<std::size_t>(i)].elements.size();
  return n;
}

Status validateSpectrum(const Spectrum& s) {
  if (s.levels.empty()) return invalid("a spectrum needs at least one level");
  if (s.levels.size() > kMaxLevels) {
    return makeError(
        ErrorCode::kLimitExceeded,
        std::to_string(s.levels.size()) + " levels (at most " + std::to_string(kMaxLevels) + ")");
  }
  if (s.source.size() > kMaxSourceBytes) {
    return makeError(ErrorCode::kLimitExceeded,
                     "source name is " + std::to_string(s.source.size()) + " bytes (at most " +
                         std::to_string(kMaxSourceBytes) + ")");
  }
  if (s.source.find('\0') != std::string::npos || !isValidUtf8(s.source)) {
    return invalid("source name is not valid UTF-8 text");
  }
  if (!std::isfinite(s.transform.scale) || !(s.transform.scale > 0.0) ||
      s.transform.scale > kMaxModelScale) {
    return invalid("transform scale must be finite and in (0, 1e9]");
  }
  if (!finite3(s.transform.offset) || !within(s.transform.offset, kMaxModelOffset)) {
    return invalid("transform offset must be finite and within 1e9");
  }
  if (!finite3(s.bbox.min) || !finite3(s.bbox.max) || !within(s.bbox.min, kMaxLength) ||
      !within(s.bbox.max, kMaxLength)) {
    return invalid("bbox must be finite and within 1e6");
  }
  if (s.bbox.min.x > s.bbox.max.x || s.bbox.min.y > s.bbox.max.y || s.bbox.min.z > s.bbox.max.z) {
    return invalid("bbox min exceeds max");
  }
  std::size_t total = 0;
  for (std::size_t l = 0; l < s.levels.size(); ++l) {
    const std::size_t n = s.levels[l].elements.size();
    const std::string where = "level " + std::to_string(l + 1);
    if (n == 0) return invalid(where + ": has no element");
    if (l == 0 && n > kMaxLevelOneElements) {
      return makeError(ErrorCode::kLimitExceeded, where + ": " + std::to_string(n) +
                                                      " elements (at most " +
                                                      std::to_string(kMaxLevelOneElements) + ")");
    }
    if (l > 0 && n != 1) {
      return invalid(where + ": " + std::to_string(n) +
                     " elements (every level after the first adds exactly one)");
    }
    total += n;
    if (total > kMaxElements) {
      return makeError(ErrorCode::kLimitExceeded,
                       "more than " + std::to_string(kMaxElements) + " elements");
    }
    for (std::size_t e = 0; e < n; ++e) {
      const Element& el = s.levels[l].elements[e];
      const std::string at = where + ", element " + std::to_string(e);
      if (Status st = validateElement(el); !st.ok()) return st.error().withContext(at);
      if (l == 0 && e == 0 && el.sign != Sign::kPositive) {
        return invalid(at + ": the first element must be positive");
      }
    }
  }
  return Status::Ok();
}

std::vector<Element> elementsUpToLevel(const Spectrum& spectrum, int level) {
  std::vector<Element> out;
  const int last = std::min(std::max(level, 0), spectrum.levelCount());
  out.reserve(spectrum.elementCountUpTo(last));
  for (int i = 0; i < last; ++i) {
    const Level& l = spectrum.levels[static_cast<std::size_t>(i)];
    out.insert(out.end(), l.elements.begin(), l.elements.end());
  }
  return out;
}

Result<AbstractionGeometry> geometryAtLevel(const Spectrum& spectrum, int level) {
  if (level < 1 || level > spectrum.levelCount()) {
    return invalid("level " + std::to_string(level) + " does not exist (the spectrum has " +
                   std::to_string(spectrum.levelCount()) + " levels)");
  }
  try {
    const std::vector<Element> elements = elementsUpToLevel(spectrum, level);
    return AbstractionGeometry::build(elements);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "level geometry: out of memory");
  }
}

double roundToFloat32(double value) {
  if (!std::isfinite(value) || std::abs(value) > static_cast<double>(FLT_MAX)) return value;
  return static_cast<double>(static_cast<float>(value));
}

void quantizeToFloat32(Element& e) {
  Primitive& p = e.subvolume.primitive;
  round3(p.frame.origin);
  for (int c = 0; c < 3; ++c)
    round3(p.frame.axes[c]);
  for (double& v : p.params)
    v = roundToFloat32(v);
  for (FacePolynomial& f : e.subvolume.faces) {
    for (double& c : f.coefficients)
      c = roundToFloat32(c);
  }
  e.blend_radius = roundToFloat32(e.blend_radius);
  round3(e.mirror.normal);
  e.mirror.offset = roundToFloat32(e.mirror.offset);
}

void quantizeToFloat32(Spectrum& s) {
  s.transform.scale = roundToFloat32(s.transform.scale);
  round3(s.transform.offset);
  round3(s.bbox.min);
  round3(s.bbox.max);
  for (Level& l : s.levels) {
    for (Element& e : l.elements)
      quantizeToFloat32(e);
  }
}

int findSceneView(std::span<const SceneView> views, std::string_view name) {
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (views[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::optional<SceneViewProblem> sceneViewProblem(const SceneView& v) {
  auto problem = [](const char* member, std::string message) {
    return std::optional<SceneViewProblem>(SceneViewProblem{member, std::move(message)});
  };
  if (v.name.empty()) return problem("name", "the name is empty");
  if (v.name.size() > kMaxSceneViewNameBytes) {
    return problem("name", "the name has " + std::to_string(v.name.size()) + " bytes (at most " +
                               std::to_string(kMaxSceneViewNameBytes) + ")");
  }
  if (v.name.find('\0') != std::string::npos || !isValidUtf8(v.name)) {
    return problem("name", "the name is not valid UTF-8 text");
  }
  const std::pair<const char*, const glm::dvec3*> points[] = {
      {"eye", &v.eye}, {"target", &v.target}, {"up", &v.up}};
  for (const auto& [member, point] : points) {
    if (!finite3(*point)) return problem(member, "eye, target and up must be finite");
  }
  for (const auto& [member, point] : points) {
    if (!within(*point, kMaxModelOffset)) {
      return problem(member, "eye, target and up must be within 1e9");
    }
  }
  const glm::dvec3 view = v.target - v.eye;
  const double view_length = glm::length(view);
  if (!(view_length > 0.0)) return problem("target", "eye and target must differ");
  const double up_length = glm::length(v.up);
  if (!(up_length > 0.0)) return problem("up", "up must not be zero");
  if (!(glm::length(glm::cross(view / view_length, v.up / up_length)) > 1e-9)) {
    return problem("up", "up must not be parallel to the view direction");
  }
  if (!std::isfinite(v.fov_y_degrees) || !(v.fov_y_degrees > 0.0) ||
      !(v.fov_y_degrees < kMaxSceneViewFov)) {
    return problem("fov_y_degrees", "the field of view must be in (0, 170) degrees");
  }
  return std::nullopt;
}

Status validateSceneView(const SceneView& v) {
  if (std::optional<SceneViewProblem> p = sceneViewProblem(v)) return invalid(p->message);
  return Status::Ok();
}

Status validateScene(const Scene& scene) {
  if (scene.spectra.empty()) return invalid("a scene needs at least one spectrum");
  if (scene.spectra.size() > kMaxSceneSpectra) {
    return makeError(ErrorCode::kLimitExceeded, std::to_string(scene.spectra.size()) +
                                                    " spectra (at most " +
                                                    std::to_string(kMaxSceneSpectra) + ")");
  }
  if (scene.instances.size() > kMaxSceneInstances) {
    return makeError(ErrorCode::kLimitExceeded, std::to_string(scene.instances.size()) +
                                                    " instances (at most " +
                                                    std::to_string(kMaxSceneInstances) + ")");
  }
  for (std::size_t i = 0; i < scene.spectra.size(); ++i) {
    if (Status s = validateSpectrum(scene.spectra[i]); !s.ok()) {
      return s.error().withContext("spectrum " + std::to_string(i));
    }
  }
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    const SceneInstance& in = scene.instances[i];
    const std::string where = "instance " + std::to_string(i) + ": ";
    if (in.spectrum >= scene.spectra.size()) {
      return invalid(where + "spectrum " + std::to_string(in.spectrum) + " does not exist (" +
                     std::to_string(scene.spectra.size()) + " spectra)");
    }
    const int levels = scene.spectra[in.spectrum].levelCount();
    if (in.level < 1 || in.level > levels) {
      return invalid(where + "level " + std::to_string(in.level) + " does not exist (spectrum " +
                     std::to_string(in.spectrum) + " has " + std::to_string(levels) + " levels)");
    }
    if (!std::isfinite(in.scale) || !(in.scale > 0.0) || in.scale > kMaxModelScale) {
      return invalid(where + "scale must be finite and in (0, 1e9]");
    }
    Frame f;
    f.axes = in.rotation;
    if (Status s = validateFrame(f); !s.ok()) {
      return invalid(where + "rotation: " + s.error().message);
    }
    if (!finite3(in.translation) || !within(in.translation, kMaxModelOffset)) {
      return invalid(where + "translation must be finite and within 1e9");
    }
  }
  if (scene.views.size() > kMaxSceneViews) {
    return makeError(ErrorCode::kLimitExceeded, std::to_string(scene.views.size()) +
                                                    " views (at most " +
                                                    std::to_string(kMaxSceneViews) + ")");
  }
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    const SceneView& v = scene.views[i];
    if (Status s = validateSceneView(v); !s.ok()) {
      const bool named = !v.name.empty() && v.name.size() <= kMaxSceneViewNameBytes &&
                         v.name.find('\0') == std::string::npos && isValidUtf8(v.name);
      return invalid("view " + std::to_string(i) + (named ? " (" + v.name + ")" : "") + ": " +
                     s.error().message);
    }
    const int first = findSceneView(std::span(scene.views).first(i), v.name);
    if (first >= 0) {
      return invalid("view " + std::to_string(i) + " (" + v.name +
                     "): the name is used twice (view " + std::to_string(first) + " has it too)");
    }
  }
  return Status::Ok();
}

void quantizeToFloat32(Scene& scene) {
  for (Spectrum& s : scene.spectra)
    quantizeToFloat32(s);
  for (SceneInstance& in : scene.instances) {
    in.scale = roundToFloat32(in.scale);
    for (int c = 0; c < 3; ++c)
      round3(in.rotation[c]);
    round3(in.translation);
  }
  for (SceneView& v : scene.views) {
    round3(v.eye);
    round3(v.target);
    round3(v.up);
    v.fov_y_degrees = roundToFloat32(v.fov_y_degrees);
  }
}

}  // namespace coab::implicit
