// Lighting and the image styles (shading.h).
#include "coab/render/shading.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

namespace coab::render {

namespace {

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "shading: " + message);
}

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool inRange(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

std::uint8_t toByte(double v) {
  return static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)));
}

Status validateBuffers(const RenderBuffers& b) {
  if (b.width < 1 || b.height < 1 || b.width > 16384 || b.height > 16384) {
    return invalid("buffers of " + std::to_string(b.width) + " x " + std::to_string(b.height) +
                   " pixels (must be 1..16384 on each side)");
  }
  const std::size_t n = static_cast<std::size_t>(b.width) * static_cast<std::size_t>(b.height);
  if (b.depth.size() != n || b.normal.size() != n || b.light.size() != n ||
      b.instance.size() != n) {
    return invalid("buffers of inconsistent sizes (depth " + std::to_string(b.depth.size()) +
                   ", normal " + std::to_string(b.normal.size()) + ", light " +
                   std::to_string(b.light.size()) + ", instance " +
                   std::to_string(b.instance.size()) + "; want " + std::to_string(n) + ")");
  }
  return Status::Ok();
}

bool isHit(const RenderBuffers& b, std::size_t i) {
  return b.instance[i] != kNoInstance && std::isfinite(b.depth[i]);
}

// Whether 4-neighbours i and j form an edge (shading.h, kPen). `rays` holds each pixel's primary
// ray direction when the camera is known, else it is empty.
bool isEdge(const RenderBuffers& b, const std::vector<glm::dvec3>& rays, std::size_t i,
            std::size_t j, double depth_jump, double cos_crease) {
  const bool hi = isHit(b, i), hj = isHit(b, j);
  if (!hi && !hj) return false;
  if (hi != hj) return true;
  if (b.instance[i] != b.instance[j]) return true;
  const double di = b.depth[i], dj = b.depth[j];
  const double tolerance = depth_jump * std::min(di, dj);
  const glm::dvec3 ni(b.normal[i]), nj(b.normal[j]);
  if (std::fabs(di - dj) > tolerance) {
    if (rays.empty()) return true;
    // The depth of one pixel predicted from the other's tangent plane misses (or cannot be
    // predicted) both ways: an occluding edge, not a steep face.
    auto misses = [&](const glm::dvec3& n, double d_from, std::size_t from, double d_to,
                      std::size_t to) {
      const double toward = glm::dot(n, rays[to]);
      if (std::fabs(toward) < 1e-3) return true;
      return std::fabs(d_from * glm::dot(n, rays[from]) / toward - d_to) > tolerance;
    };
    if (misses(ni, di, i, dj, j) && misses(nj, dj, j, di, i)) return true;
  }
  const double li = glm::length(ni), lj = glm::length(nj);
  if (li <= 0.0 || lj <= 0.0) return false;
  return glm::dot(ni, nj) / (li * lj) < cos_crease;
}

// Positive modulo.
int wrap(int v, int m) {
  const int r = v % m;
  return r < 0 ? r + m : r;
}

}  // namespace

Status validateShadingOptions(const ShadingOptions& o) {
  if (!finite3(o.key_light) || glm::length(o.key_light) <= 0.0) {
    return invalid("key_light must be finite and non-zero");
  }
  if (!inRange(o.key_intensity, 0.0, 4.0)) return invalid("key_intensity must be in [0, 4]");
  if (!inRange(o.sky_ambient, 0.0, 4.0)) return invalid("sky_ambient must be in [0, 4]");
  if (!inRange(o.ground_ambient, 0.0, 4.0)) return invalid("ground_ambient must be in [0, 4]");
  if (!finite3(o.up) || glm::length(o.up) <= 0.0) return invalid("up must be finite and non-zero");
  for (int k = 0; k < 3; ++k) {
    if (!inRange(o.albedo[k], 0.0, 1.0)) return invalid("albedo must be in [0, 1]");
  }
  if (!std::isfinite(o.crease_degrees) || o.crease_degrees <= 0.0 || o.crease_degrees >= 180.0) {
    return invalid("crease_degrees must be in (0, 180)");
  }
  if (!std::isfinite(o.depth_jump) || o.depth_jump <= 0.0 || o.depth_jump > 1.0) {
    return invalid("depth_jump must be in (0, 1]");
  }
  if (o.hatch_spacing < 2 || o.hatch_spacing > 64) {
    return invalid("hatch_spacing must be in [2, 64]");
  }
  return Status::Ok();
}

double lightAt(const glm::dvec3& normal, double shadow, double ao, const ShadingOptions& options) {
  const glm::dvec3 l = glm::normalize(options.key_light);
  const glm::dvec3 up = glm::normalize(options.up);
  const double hemisphere = 0.5 * (1.0 + glm::dot(normal, up));
  const double ambient =
      options.ground_ambient + (options.sky_ambient - options.ground_ambient) * hemisphere;
  const double key = options.key_intensity * std::max(0.0, glm::dot(normal, l)) * shadow;
  return std::clamp(key + ao * ambient, 0.0, 1.0);
}

Result<Image> composeImage(const RenderBuffers& buffers, Style style, const ShadingOptions& options,
                           const Camera* camera) {
  COAB_TRY(validateBuffers(buffers));
  COAB_TRY(validateShadingOptions(options));
  if (camera != nullptr) COAB_TRY(validateCamera(*camera));
  if (style != Style::kShaded && style != Style::kPen) return invalid("unknown style");
  const int w = buffers.width, h = buffers.height;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  Image image;
  image.width = w;
  image.height = h;
  image.rgb.assign(3 * n, 255);
  if (style == Style::kShaded) {
    for (int y = 0; y < h; ++y) {
      const float t = (static_cast<float>(y) + 0.5f) / static_cast<float>(h);
      const glm::vec3 sky = kSkyTop + (kSkyBottom - kSkyTop) * t;
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        const glm::vec3 c =
            isHit(buffers, i) ? options.albedo * std::clamp(buffers.light[i], 0.0f, 1.0f) : sky;
        for (int k = 0; k < 3; ++k)
          image.rgb[3 * i + k] = toByte(c[k]);
      }
    }
    return image;
  }

  // Pen and ink: mark edges (each inks its nearer pixel), then hatch what is left.
  const double cos_crease = std::cos(options.crease_degrees * 3.14159265358979323846 / 180.0);
  std::vector<std::uint8_t> ink(n, 0);
  std::vector<glm::dvec3> rays;
  if (camera != nullptr) {
    rays.resize(n);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        rays[static_cast<std::size_t>(y) * w + x] = primaryRay(*camera, x, y, w, h).direction;
      }
    }
  }
  auto nearer = [&](std::size_t i, std::size_t j) {
    const float di = isHit(buffers, i) ? buffers.depth[i] : std::numeric_limits<float>::infinity();
    const float dj = isHit(buffers, j) ? buffers.depth[j] : std::numeric_limits<float>::infinity();
    return dj < di ? j : i;  // i precedes j in row-major order: ties go to i
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      if (x + 1 < w && isEdge(buffers, rays, i, i + 1, options.depth_jump, cos_crease)) {
        ink[nearer(i, i + 1)] = 1;
      }
      if (y + 1 < h && isEdge(buffers, rays, i, i + w, options.depth_jump, cos_crease)) {
        ink[nearer(i, i + w)] = 1;
      }
    }
  }
  const int s = options.hatch_spacing;
  const int half = s / 2;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      std::uint8_t v = 255;
      if (ink[i]) {
        v = kInk;
      } else if (isHit(buffers, i)) {
        const double tone = 1.0 - std::clamp(static_cast<double>(buffers.light[i]), 0.0, 1.0);
        const int a = wrap(x + y, s), b = wrap(x - y, s);
        const bool stroke =
            (tone > kHatchTones[0] && a == 0) || (tone > kHatchTones[1] && a == half) ||
            (tone > kHatchTones[2] && b == 0) || (tone > kHatchTones[3] && b == half);
        if (stroke) v = kHatchInk;
      }
      image.rgb[3 * i] = image.rgb[3 * i + 1] = image.rgb[3 * i + 2] = v;
    }
  }
  return image;
}

}  // namespace coab::render
