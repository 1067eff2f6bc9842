// The CPU reference renderer (DESIGN.md section 8): Embree ray casting of a fine tessellation of
// the same scene the ray marchers draw, with the same camera, pixels and lighting formula, for
// cross-checks of their depth and normal images.
//
// Building (ReferenceScene::build): every geometry of a RenderScene is tessellated
// (implicit::tessellate, marching cubes on `resolution` cells along the longest side of its
// bounds, per-vertex normals from grad F) in its normalized frame, once per geometry; each
// instance places its geometry's mesh in the world as an Embree instance with the affine map
// world = A frame + c that inverts RenderInstance::toFrame (A = S R, render_scene.h). A geometry
// whose tessellation finds no surface at this resolution is left out (counted in the stats).
//
// Rendering (ReferenceScene::render), per pixel (x, y), the ray primaryRay(camera, x, y, W, H):
//   depth     Embree's closest hit distance (float32 arithmetic; unit direction, so distance);
//   normal    the INTERPOLATED normal: the per-vertex grad F normals blended with the hit's
//             barycentric coordinates, mapped to the world by A^-T, normalized, flipped to face
//             the camera (the triangle's geometric normal where the blend degenerates). On a
//             triangle that spans a crease (two corner normals more than kCreaseDegrees apart,
//             e.g. at a box's edge) the nearest corner's normal instead, so that the crease stays
//             sharp to within a fraction of a cell instead of being smoothed over the cell. On a
//             fine tessellation this follows the implicit surface's gradient, which is what the
//             marchers return, more closely than the faceted geometric normal does;
//   instance  the index of the instance hit (its Embree instance ID);
//   light     lightAt(normal, shadow, ao, options.shading) (shading.h), where
//     shadow  is a HARD shadow: 1 when one occlusion ray from the hit toward the key light reaches
//             infinity unblocked, else 0 (the marchers' penumbrae are soft; they agree on fully
//             lit and fully shadowed regions only);
//     ao      the fraction of options.ao_rays rays that escape within a distance of
//             options.ao_radius times the hit instance's world diagonal, along a fixed set of
//             cosine-distributed directions about the normal (a Fibonacci spiral: direction i has
//             sin^2 of its polar angle (i + 0.5) / N and azimuth 2 pi (i / phi + r)), the whole
//             set turned about the normal by r = interleaved gradient noise of the pixel
//             (J. Jimenez 2014: frac(52.9829189 frac(0.06711056 x + 0.00583715 y))), so banding
//             becomes fine noise and the result stays a pure function of the pixel.
//   Secondary rays start at the hit moved off the surface along the geometric normal (the side
//   the primary ray came from) by half a world tessellation cell plus 1e-5 of the hit distance.
// Misses: depth +infinity, normal 0, light 0, instance kNoInstance.
// Rows are shared among worker threads; every pixel depends on its own ray only, so the result
// does not depend on the thread count.
#pragma once

#include <cstddef>
#include <memory>

#include "coab/core/result.h"
#include "coab/render/camera.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"

namespace coab::render {

inline constexpr int kDefaultReferenceResolution = 256;
inline constexpr double kCreaseDegrees = 30.0;  // see "normal" above

struct ReferenceBuildOptions {
  int resolution = kDefaultReferenceResolution;  // implicit::kMinResolution..kMaxResolution
  int threads = 0;  // tessellation threads (0: hardware concurrency); [0, 256]
};

struct ReferenceOptions {
  int width = 1280;  // [1, 8192]
  int height = 720;  // [1, 8192]
  bool shadows = true;
  bool ambient_occlusion = true;
  int ao_rays = 16;        // [1, 256]
  double ao_radius = 0.1;  // of the hit instance's world diagonal; (0, 10]
  ShadingOptions shading;
  int threads = 0;  // rendering threads (0: hardware concurrency); [0, 256]
};

struct ReferenceStats {
  std::size_t geometry_triangles = 0;  // over the tessellated geometries
  std::size_t scene_triangles = 0;     // over the instances (what the rays see)
  std::size_t instances = 0;           // instances placed (those of non-empty geometries)
  std::size_t empty_geometries = 0;    // geometries without a surface at this resolution
  double tessellate_ms = 0.0;          // wall time of the tessellations
  double build_ms = 0.0;               // wall time of the Embree scene commits
};

class ReferenceScene {
 public:
  // Errors: kInvalidArgument (options out of range), kEmpty (no instance has a surface at this
  // resolution), those of implicit::tessellate other than kEmpty, kInternal (Embree failed).
  static Result<ReferenceScene> build(const RenderScene& scene,
                                      const ReferenceBuildOptions& options = {});

  ReferenceScene(ReferenceScene&&) noexcept;
  ReferenceScene& operator=(ReferenceScene&&) noexcept;
  ReferenceScene(const ReferenceScene&) = delete;
  ReferenceScene& operator=(const ReferenceScene&) = delete;
  ~ReferenceScene();

  // The buffers described above. Errors: kInvalidArgument (options or camera out of range),
  // kLimitExceeded (out of memory).
  Result<RenderBuffers> render(const Camera& camera, const ReferenceOptions& options) const;

  const ReferenceStats& stats() const;

 private:
  struct Impl;
  explicit ReferenceScene(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// build, then render. Errors: those of both.
Result<RenderBuffers> renderReference(const RenderScene& scene, const Camera& camera,
                                      const ReferenceOptions& options,
                                      const ReferenceBuildOptions& build_options = {});

}  // namespace coab::render
