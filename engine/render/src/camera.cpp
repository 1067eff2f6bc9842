// Pinhole camera math (camera.h).
#include "coab/render/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/geometric.hpp>

namespace coab::render {

namespace {

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Error invalid(const char* message) {
  return makeError(ErrorCode::kInvalidArgument, std::string("camera: ") + message);
}

}  // namespace

Status validateCamera(const Camera& camera) {
  if (!finite3(camera.eye) || !finite3(camera.target) || !finite3(camera.up)) {
    return invalid("eye, target and up must be finite");
  }
  const glm::dvec3 view = camera.target - camera.eye;
  const double view_length = glm::length(view);
  if (!(view_length > 0.0) || !std::isfinite(view_length)) {
    return invalid("eye and target must differ");
  }
  const double up_length = glm::length(camera.up);
  if (!(up_length > 0.0) || !std::isfinite(up_length)) return invalid("up must be non-zero");
  const double sine = glm::length(glm::cross(view / view_length, camera.up / up_length));
  if (!(sine > 1e-9)) return invalid("up must not be parallel to the view direction");
  if (!std::isfinite(camera.fov_y_degrees) || !(camera.fov_y_degrees > 0.0) ||
      !(camera.fov_y_degrees < 170.0)) {
    return invalid("the field of view must be in (0, 170) degrees");
  }
  return Status();
}

Ray primaryRay(const Camera& camera, int x, int y, int width, int height) {
  const glm::dvec3 f = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 r = glm::normalize(glm::cross(f, camera.up));
  const glm::dvec3 u = glm::cross(r, f);
  const double t = std::tan(0.5 * camera.fov_y_degrees * std::numbers::pi / 180.0);
  const double a = static_cast<double>(width) / static_cast<double>(height);
  const double sx = 2.0 * (x + 0.5) / width - 1.0;
  const double sy = 1.0 - 2.0 * (y + 0.5) / height;
  Ray ray;
  ray.origin = camera.eye;
  ray.direction = glm::normalize(f + sx * t * a * r + sy * t * u);
  return ray;
}

Camera frameBounds(const mesh::Aabb& bounds, double aspect, double azimuth_degrees,
                   double elevation_degrees, double fov_y_degrees) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const glm::dvec3 center = bounds.center();
  const double radius = std::max(0.5 * glm::length(bounds.max - bounds.min), 1e-12);
  const double az = azimuth_degrees * kDeg;
  const double el = elevation_degrees * kDeg;
  const glm::dvec3 dir(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  // Half angles across the height and the width; the sphere must fit the smaller one.
  const double half_y = 0.5 * fov_y_degrees * kDeg;
  const double a = aspect > 0.0 && std::isfinite(aspect) ? aspect : 1.0;
  const double half_x = std::atan(std::tan(half_y) * a);
  const double half = std::min(half_y, half_x);
  const double distance = 1.05 * radius / std::sin(half);
  Camera camera;
  camera.target = center;
  camera.eye = center + distance * dir;
  // Looking straight down or up: any up not parallel to the view direction keeps the camera valid.
  camera.up = std::abs(std::sin(el)) > 0.999 ? glm::dvec3(0.0, 0.0, -1.0) : glm::dvec3(0, 1, 0);
  camera.fov_y_degrees = fov_y_degrees;
  return camera;
}

RenderBuffers missBuffers(int width, int height) {
  RenderBuffers out;
  out.width = width;
  out.height = height;
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  out.depth.assign(n, std::numeric_limits<float>::infinity());
  out.normal.assign(n, glm::vec3(0.0f));
  out.light.assign(n, 0.0f);
  out.instance.assign(n, kNoInstance);
  return out;
}

}  // namespace coab::render
