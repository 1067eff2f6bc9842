// The Embree reference renderer (reference_renderer.h).
#include "coab/render/reference_renderer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "coab/implicit/tessellate.h"

namespace coab::render {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGoldenRatio = 1.61803398874989484820;
// cos(kCreaseDegrees), kCreaseDegrees = 30 (reference_renderer.h).
constexpr double kCreaseCos = 0.86602540378443864676;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "reference renderer: " + message);
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int threadCount(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

struct GeometryMesh {
  std::vector<glm::vec3> positions;  // frame coordinates
  std::vector<glm::vec3> normals;    // unit grad F directions, per vertex
  std::vector<glm::uvec3> triangles;
  double cell_size = 0.0;  // frame units
  RTCScene scene = nullptr;
};

struct PlacedInstance {
  std::uint32_t geometry = 0;
  glm::dmat3 normal_matrix{1.0};  // A^-T
  double half_cell = 0.0;         // half a tessellation cell, world units
  double diagonal = 0.0;          // of the world bounds
};

// Branchless orthonormal basis around a unit vector (T. Duff et al., "Building an orthonormal
// basis, revisited", JCGT 2017).
void basis(const glm::dvec3& n, glm::dvec3& b1, glm::dvec3& b2) {
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z);
  const double b = n.x * n.y * a;
  b1 = glm::dvec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
  b2 = glm::dvec3(b, sign + n.y * n.y * a, -n.y);
}

RTCRay makeRay(const glm::dvec3& origin, const glm::dvec3& direction, float tnear, float tfar) {
  RTCRay r{};
  r.org_x = static_cast<float>(origin.x);
  r.org_y = static_cast<float>(origin.y);
  r.org_z = static_cast<float>(origin.z);
  r.dir_x = static_cast<float>(direction.x);
  r.dir_y = static_cast<float>(direction.y);
  r.dir_z = static_cast<float>(direction.z);
  r.tnear = tnear;
  r.tfar = tfar;
  r.mask = 0xFFFFFFFFu;
  r.flags = 0;
  r.time = 0.0f;
  return r;
}

Status validateOptions(const ReferenceOptions& o) {
  if (o.width < 1 || o.width > 8192 || o.height < 1 || o.height > 8192) {
    return invalid("image of " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                   " pixels (must be 1..8192 on each side)");
  }
  if (o.ao_rays < 1 || o.ao_rays > 256) return invalid("ao_rays must be in [1, 256]");
  if (!std::isfinite(o.ao_radius) || o.ao_radius <= 0.0 || o.ao_radius > 10.0) {
    return invalid("ao_radius must be in (0, 10]");
  }
  if (o.threads < 0 || o.threads > 256) return invalid("threads must be in [0, 256]");
  return validateShadingOptions(o.shading);
}

}  // namespace

struct ReferenceScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<GeometryMesh> meshes;
  std::vector<PlacedInstance> instances;  // indexed like RenderScene::instances
  ReferenceStats stats;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    for (GeometryMesh& m : meshes) {
      if (m.scene) rtcReleaseScene(m.scene);
    }
    if (device) rtcReleaseDevice(device);
  }

  Status embreeStatus(const char* what) const {
    const RTCError e = rtcGetDeviceError(device);
    if (e == RTC_ERROR_NONE) return Status::Ok();
    return makeError(ErrorCode::kInternal, std::string("reference renderer: Embree ") + what +
                                               " failed (error " +
                                               std::to_string(static_cast<int>(e)) + ")");
  }

  // Shades one pixel.
  void shade(const Camera& camera, const ReferenceOptions& o, int x, int y,
             RTCIntersectContext& context, float& depth, glm::vec3& normal, float& light,
             std::uint32_t& instance) const {
    const Ray ray = primaryRay(camera, x, y, o.width, o.height);
    RTCRayHit rh{};
    rh.ray = makeRay(ray.origin, ray.direction, 0.0f, std::numeric_limits<float>::infinity());
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID) {
      depth = std::numeric_limits<float>::infinity();
      normal = glm::vec3(0.0f);
      light = 0.0f;
      instance = kNoInstance;
      return;
    }
    const std::uint32_t id = rh.hit.instID[0];
    const PlacedInstance& inst = instances[id];
    const GeometryMesh& mesh = meshes[inst.geometry];
    const glm::uvec3 tri = mesh.triangles[rh.hit.primID];
    const glm::dvec3 p0(mesh.positions[tri.x]), p1(mesh.positions[tri.y]),
        p2(mesh.positions[tri.z]);
    glm::dvec3 ng = inst.normal_matrix * glm::cross(p1 - p0, p2 - p0);
    const double ng_len = glm::length(ng);
    ng = ng_len > 0.0 ? ng / ng_len : -ray.direction;
    if (glm::dot(ng, ray.direction) > 0.0) ng = -ng;
    const double u = rh.hit.u, v = rh.hit.v;
    const double weight[3] = {1.0 - u - v, u, v};
    const glm::dvec3 vn[3] = {glm::dvec3(mesh.normals[tri.x]), glm::dvec3(mesh.normals[tri.y]),
                              glm::dvec3(mesh.normals[tri.z])};
    glm::dvec3 ns = weight[0] * vn[0] + weight[1] * vn[1] + weight[2] * vn[2];
    // A triangle across a crease (its corner normals differ by more than kCreaseDegrees): the
    // normal of the nearest corner, so that the crease stays sharp to within the cell.
    if (glm::dot(vn[0], vn[1]) < kCreaseCos || glm::dot(vn[1], vn[2]) < kCreaseCos ||
        glm::dot(vn[0], vn[2]) < kCreaseCos) {
      const int k = weight[0] >= weight[1] ? (weight[0] >= weight[2] ? 0 : 2)
                                           : (weight[1] >= weight[2] ? 1 : 2);
      ns = vn[k];
    }
    ns = inst.normal_matrix * ns;
    const double ns_len = glm::length(ns);
    ns = ns_len > 1e-12 ? ns / ns_len : ng;
    if (glm::dot(ns, ray.direction) > 0.0) ns = -ns;

    const double t = rh.ray.tfar;
    const glm::dvec3 hit = ray.origin + t * ray.direction;
    const glm::dvec3 origin = hit + ng * (inst.half_cell + 1e-5 * t);

    double shadow = 1.0;
    const glm::dvec3 l = glm::normalize(o.shading.key_light);
    if (o.shadows && glm::dot(ns, l) > 0.0) {
      RTCRay sr = makeRay(origin, l, 0.0f, std::numeric_limits<float>::infinity());
      rtcOccluded1(scene, &context, &sr);
      if (sr.tfar < 0.0f) shadow = 0.0;  // Embree sets tfar to -inf on occlusion
    }
    double ao = 1.0;
    if (o.ambient_occlusion) {
      glm::dvec3 b1, b2;
      basis(ns, b1, b2);
      const double turn =
          std::fmod(52.9829189 * std::fmod(0.06711056 * x + 0.00583715 * y, 1.0), 1.0);
      const float reach = static_cast<float>(o.ao_radius * inst.diagonal);
      int open = 0;
      for (int i = 0; i < o.ao_rays; ++i) {
        const double s2 = (i + 0.5) / o.ao_rays;  // sin^2 of the polar angle
        const double r = std::sqrt(s2);
        const double phi = 2.0 * kPi * (i / kGoldenRatio + turn);
        const glm::dvec3 d = glm::normalize(r * std::cos(phi) * b1 + r * std::sin(phi) * b2 +
                                            std::sqrt(1.0 - s2) * ns);
        RTCRay ar = makeRay(origin, d, 0.0f, reach);
        rtcOccluded1(scene, &context, &ar);
        if (ar.tfar >= 0.0f) ++open;
      }
      ao = static_cast<double>(open) / o.ao_rays;
    }
    depth = static_cast<float>(t);
    normal = glm::vec3(ns);
    light = static_cast<float>(lightAt(ns, shadow, ao, o.shading));
    instance = id;
  }
};

ReferenceScene::ReferenceScene(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ReferenceScene::ReferenceScene(ReferenceScene&&) noexcept = default;
ReferenceScene& ReferenceScene::operator=(ReferenceScene&&) noexcept = default;
ReferenceScene::~ReferenceScene() = default;

const ReferenceStats& ReferenceScene::stats() const {
  return impl_->stats;
}

Result<ReferenceScene> ReferenceScene::build(const RenderScene& scene,
                                             const ReferenceBuildOptions& options) {
  if (options.resolution < implicit::kMinResolution ||
      options.resolution > implicit::kMaxResolution) {
    return invalid("resolution " + std::to_string(options.resolution) + " (must be " +
                   std::to_string(implicit::kMinResolution) + ".." +
                   std::to_string(implicit::kMaxResolution) + ")");
  }
  if (options.threads < 0 || options.threads > 256) return invalid("threads must be in [0, 256]");
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    if (scene.instances[i].geometry >= scene.geometries.size()) {
      return invalid("instance " + std::to_string(i) + " names geometry " +
                     std::to_string(scene.instances[i].geometry) + " (the scene has " +
                     std::to_string(scene.geometries.size()) + ")");
    }
  }
  try {
    auto impl = std::make_unique<Impl>();
    impl->device = rtcNewDevice(nullptr);
    if (!impl->device) {
      return makeError(ErrorCode::kInternal, "reference renderer: rtcNewDevice failed");
    }

    // Tessellate every geometry in its frame.
    const auto t0 = std::chrono::steady_clock::now();
    impl->meshes.resize(scene.geometries.size());
    implicit::TessellationOptions to;
    to.resolution = options.resolution;
    to.threads = options.threads;
    to.optimize = false;
    to.normals = true;
    for (std::size_t g = 0; g < scene.geometries.size(); ++g) {
      Result<implicit::Tessellation> t = implicit::tessellate(scene.geometries[g], to);
      if (!t.ok()) {
        if (t.error().code == ErrorCode::kEmpty) {
          ++impl->stats.empty_geometries;
          continue;
        }
        return t.error().withContext("reference renderer: geometry " + std::to_string(g));
      }
      GeometryMesh& m = impl->meshes[g];
      m.positions = std::move(t->positions);
      m.normals = std::move(t->normals);
      m.triangles = std::move(t->triangles);
      m.cell_size = t->cell_size;
      impl->stats.geometry_triangles += m.triangles.size();
    }
    impl->stats.tessellate_ms = msSince(t0);

    // One Embree scene per geometry, one Embree instance per scene instance.
    const auto t1 = std::chrono::steady_clock::now();
    for (GeometryMesh& m : impl->meshes) {
      if (m.triangles.empty()) continue;
      m.scene = rtcNewScene(impl->device);
      RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            m.positions.size()));
      auto* idx = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(unsigned), m.triangles.size()));
      if (!v || !idx) {
        rtcReleaseGeometry(geom);
        return makeError(ErrorCode::kLimitExceeded, "reference renderer: out of memory");
      }
      for (std::size_t i = 0; i < m.positions.size(); ++i) {
        for (int k = 0; k < 3; ++k)
          v[3 * i + k] = m.positions[i][k];
      }
      for (std::size_t i = 0; i < m.triangles.size(); ++i) {
        for (int k = 0; k < 3; ++k)
          idx[3 * i + k] = m.triangles[i][k];
      }
      rtcCommitGeometry(geom);
      rtcAttachGeometry(m.scene, geom);
      rtcReleaseGeometry(geom);
      rtcCommitScene(m.scene);
      COAB_TRY(impl->embreeStatus("geometry scene commit"));
    }
    impl->scene = rtcNewScene(impl->device);
    impl->instances.resize(scene.instances.size());
    for (std::size_t i = 0; i < scene.instances.size(); ++i) {
      const RenderInstance& ri = scene.instances[i];
      PlacedInstance& pi = impl->instances[i];
      pi.geometry = ri.geometry;
      const GeometryMesh& m = impl->meshes[ri.geometry];
      if (!m.scene) continue;
      // toFrame is affine, frame = B world + b; its inverse places the mesh: world = A frame + c.
      const glm::dvec3 b = ri.toFrame(glm::dvec3(0.0));
      glm::dmat3 bm;
      for (int k = 0; k < 3; ++k) {
        glm::dvec3 e(0.0);
        e[k] = 1.0;
        bm[k] = ri.toFrame(e) - b;
      }
      if (std::fabs(glm::determinant(bm)) <= 0.0 || !std::isfinite(glm::determinant(bm))) {
        return invalid("instance " + std::to_string(i) + " has a singular transform");
      }
      const glm::dmat3 a = glm::inverse(bm);
      const glm::dvec3 c = -(a * b);
      pi.normal_matrix = glm::transpose(bm);  // A^-T = B^T
      pi.half_cell = 0.5 * m.cell_size * std::cbrt(std::fabs(glm::determinant(a)));
      pi.diagonal = glm::length(ri.world_bounds.max - ri.world_bounds.min);
      float xfm[12];
      for (int col = 0; col < 3; ++col) {
        for (int row = 0; row < 3; ++row)
          xfm[3 * col + row] = static_cast<float>(a[col][row]);
      }
      for (int row = 0; row < 3; ++row)
        xfm[9 + row] = static_cast<float>(c[row]);
      RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(geom, m.scene);
      rtcSetGeometryTransform(geom, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
      rtcCommitGeometry(geom);
      rtcAttachGeometryByID(impl->scene, geom, static_cast<unsigned>(i));
      rtcReleaseGeometry(geom);
      ++impl->stats.instances;
      impl->stats.scene_triangles += m.triangles.size();
    }
    if (impl->stats.instances == 0) {
      return makeError(ErrorCode::kEmpty,
                       "reference renderer: no instance has a surface at resolution " +
                           std::to_string(options.resolution));
    }
    rtcCommitScene(impl->scene);
    COAB_TRY(impl->embreeStatus("scene commit"));
    impl->stats.build_ms = msSince(t1);
    return ReferenceScene(std::move(impl));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "reference renderer: out of memory");
  }
}

Result<RenderBuffers> ReferenceScene::render(const Camera& camera,
                                             const ReferenceOptions& options) const {
  COAB_TRY(validateOptions(options));
  COAB_TRY(validateCamera(camera));
  RenderBuffers out;
  try {
    out = missBuffers(options.width, options.height);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "reference renderer: out of memory");
  }
  std::atomic<int> next_row{0};
  auto work = [&] {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int y = next_row.fetch_add(1); y < options.height; y = next_row.fetch_add(1)) {
      for (int x = 0; x < options.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * options.width + x;
        impl_->shade(camera, options, x, y, context, out.depth[i], out.normal[i], out.light[i],
                     out.instance[i]);
      }
    }
  };
  const int threads = std::min(threadCount(options.threads), options.height);
  std::vector<std::thread> pool;
  try {
    for (int k = 1; k < threads; ++k)
      pool.emplace_back(work);
  } catch (const std::system_error&) {
    // Fewer threads: the rows are shared out all the same.
  }
  work();
  for (std::thread& t : pool)
    t.join();
  return out;
}

Result<RenderBuffers> renderReference(const RenderScene& scene, const Camera& camera,
                                      const ReferenceOptions& options,
                                      const ReferenceBuildOptions& build_options) {
  Result<ReferenceScene> reference = ReferenceScene::build(scene, build_options);
  if (!reference.ok()) return reference.error();
  return reference->render(camera, options);
}

}  // namespace coab::render
