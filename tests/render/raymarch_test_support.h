// Scenes for the ray marcher's tests (test_raymarch.cpp, test_raymarch_gpu.cpp): single
// primitives with known surfaces, and seeded random collections of random spectra.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

// implicit_test_support.h names the examples directory in a helper these tests do not call.
#ifndef COAB_EXAMPLES_DIR
#define COAB_EXAMPLES_DIR "/nonexistent"
#endif
#include "coab/implicit/spectrum.h"
#include "coab/render/camera.h"
#include "coab/render/render_scene.h"
#include "implicit/implicit_test_support.h"

namespace coab::render::testing {

using implicit::Element;
using implicit::Frame;
using implicit::Primitive;
using implicit::Scene;
using implicit::SceneInstance;
using implicit::Spectrum;

// A one-level spectrum of one element (model = scale * frame + offset).
inline Spectrum spectrumOf(const Primitive& p, double model_scale = 1.0,
                           const glm::dvec3& offset = glm::dvec3(0.0)) {
  Spectrum s;
  s.source = "test";
  s.transform.scale = model_scale;
  s.transform.offset = offset;
  s.bbox.min = glm::dvec3(-0.5);
  s.bbox.max = glm::dvec3(0.5);
  s.levels.resize(1);
  s.levels[0].elements.push_back(implicit::testing::elementOf(p));
  return s;
}

inline SceneInstance instanceOf(std::uint32_t spectrum, double scale = 1.0,
                                const glm::dmat3& rotation = glm::dmat3(1.0),
                                const glm::dvec3& translation = glm::dvec3(0.0), int level = 1) {
  SceneInstance i;
  i.spectrum = spectrum;
  i.level = level;
  i.scale = scale;
  i.rotation = rotation;
  i.translation = translation;
  return i;
}

inline Scene sceneOf(const Primitive& p) {
  Scene scene;
  scene.spectra.push_back(spectrumOf(p));
  scene.instances.push_back(instanceOf(0));
  return scene;
}

// `spectra` random spectra of 1..3 levels (implicit_test_support.h: random primitives, faces,
// blends, negative and mirrored elements) and `instances` instances of them at random levels,
// scales in [0.5, 1.5], random rotations and translations within `spread`.
inline Scene randomScene(std::uint32_t seed, int spectra, int instances, double spread) {
  implicit::testing::Rng rng(seed);
  Scene scene;
  for (int s = 0; s < spectra; ++s) {
    Spectrum sp = implicit::testing::randomSpectrum(rng, rng.integer(1, 3), rng.integer(1, 3));
    sp.transform.scale = 1.0;
    sp.transform.offset = glm::dvec3(0.0);
    scene.spectra.push_back(std::move(sp));
  }
  for (int i = 0; i < instances; ++i) {
    const auto s = static_cast<std::uint32_t>(rng.integer(0, spectra - 1));
    SceneInstance in = instanceOf(s, rng.uniform(0.5, 1.5), rng.rotation(),
                                  rng.inBox(glm::dvec3(-spread), glm::dvec3(spread)));
    in.level = rng.integer(1, scene.spectra[s].levelCount());
    scene.instances.push_back(in);
  }
  implicit::quantizeToFloat32(scene);
  return scene;
}

// Rotation by `degrees` about a unit axis.
inline glm::dmat3 rotationAbout(const glm::dvec3& axis, double degrees) {
  const double a = degrees * 3.14159265358979323846 / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  const glm::dvec3 u = glm::normalize(axis);
  glm::dmat3 r;
  for (int j = 0; j < 3; ++j) {
    glm::dvec3 e(0.0);
    e[j] = 1.0;
    r[j] = e * c + glm::cross(u, e) * s + u * glm::dot(u, e) * (1.0 - c);
  }
  return r;
}

// Ray / axis-aligned box intersection (slabs): the entry distance and the entry face's outward
// normal; false on a miss. `margin` receives how far the entry point is from the face's border
// (in world units) so tests can keep away from the box's edges.
inline bool hitBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, double& t,
                   glm::dvec3& normal, double& margin) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = -t0;
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (ray.direction[k] == 0.0) {
      if (ray.origin[k] < lo[k] || ray.origin[k] > hi[k]) return false;
      continue;
    }
    double a = (lo[k] - ray.origin[k]) / ray.direction[k];
    double b = (hi[k] - ray.origin[k]) / ray.direction[k];
    if (a > b) std::swap(a, b);
    if (a > t0) {
      t0 = a;
      axis = k;
    }
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t0 <= 0.0 || axis < 0) return false;
  t = t0;
  normal = glm::dvec3(0.0);
  normal[axis] = ray.direction[axis] > 0.0 ? -1.0 : 1.0;
  const glm::dvec3 p = ray.origin + t * ray.direction;
  margin = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (k != axis) margin = std::min({margin, p[k] - lo[k], hi[k] - p[k]});
  }
  return true;
}

}  // namespace coab::render::testing
