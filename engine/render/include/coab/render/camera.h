// Cameras and the per-pixel outputs shared by every scene renderer (DESIGN.md section 8): the GPU
// ray marcher, its CPU twin, and the Embree reference on a tessellation.
//
// A pinhole camera at `eye` looking at `target`, `up` giving the roll, `fov_y_degrees` across the
// image's height. Pixel (x, y), x to the right and y down from the top-left corner, is sampled
// through its centre: with f = normalize(target - eye), r = normalize(f x up), u = r x f,
// t = tan(fov_y / 2) and a = width / height,
//   direction = normalize(f + (2 (x + 0.5) / width - 1) t a r + (1 - 2 (y + 0.5) / height) t u).
// Every renderer uses primaryRay, so their pixels see the same rays.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::render {

struct Camera {
  glm::dvec3 eye{0.0, 0.0, 3.0};
  glm::dvec3 target{0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fov_y_degrees = 40.0;  // (0, 170)
};

struct Ray {
  glm::dvec3 origin{0.0};
  glm::dvec3 direction{0.0, 0.0, -1.0};  // unit
};

// Ok when eye, target and up are finite, eye != target, up not parallel to the view direction and
// the field of view in (0, 170). Errors: kInvalidArgument naming the problem.
Status validateCamera(const Camera& camera);

// The ray through the centre of pixel (x, y) of a width x height image (see above).
Ray primaryRay(const Camera& camera, int x, int y, int width, int height);

// A camera that frames `bounds` (finite, min <= max): it looks at the box's centre from the
// direction cos(el) (cos(az) (+z) + sin(az) (+x)) + sin(el) (+y), far enough that the box's
// bounding sphere fits the smaller field of view with a 5% margin.
Camera frameBounds(const mesh::Aabb& bounds, double aspect, double azimuth_degrees = 35.0,
                   double elevation_degrees = 25.0, double fov_y_degrees = 40.0);

// What a renderer produces per pixel, row-major from the top-left corner.
struct RenderBuffers {
  int width = 0;
  int height = 0;
  // Distance along the primary ray to the first surface; +infinity where the ray hits nothing.
  std::vector<float> depth;
  // Unit world-space surface normal facing the camera (dot with the ray direction <= 0); zero
  // where nothing is hit.
  std::vector<glm::vec3> normal;
  // Lighting term in [0, 1] (shading.h); 0 where nothing is hit.
  std::vector<float> light;
  // Index of the instance hit; kNoInstance where nothing is hit.
  std::vector<std::uint32_t> instance;
};

inline constexpr std::uint32_t kNoInstance = 0xFFFFFFFFu;

// Buffers of width x height pixels where nothing is hit (depth +infinity, zero normal and light,
// kNoInstance). Throws std::bad_alloc when out of memory (callers turn it into kLimitExceeded).
RenderBuffers missBuffers(int width, int height);

}  // namespace coab::render
