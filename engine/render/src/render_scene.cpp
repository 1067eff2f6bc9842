// Scenes prepared for ray marching, the BVH, the packed scene and the CPU twin of the GPU ray
// marcher (render_scene.h, raymarch_twin.h). The march's arithmetic here is float32, written as
// compute_shaders/raymarch.comp computes it.
#include "coab/render/render_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <new>
#include <numeric>
#include <string>
#include <thread>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "coab/core/float_cast.h"
#include "coab/implicit/gpu_eval.h"
#include "raymarch_twin.h"

namespace coab::render {

namespace sh = coab::shaders;

glm::dvec3 RenderInstance::toFrame(const glm::dvec3& world) const {
  const glm::dvec3 model = glm::transpose(rotation) * (world - translation) / (scale / model_scale);
  return (model - model_offset) / model_scale;
}

namespace {

constexpr std::uint32_t kLeafSize = 4;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "ray marching: " + message);
}

mesh::Aabb unite(const mesh::Aabb& a, const mesh::Aabb& b) {
  return {glm::min(a.min, b.min), glm::max(a.max, b.max)};
}

// Builds the subtree over order[begin, end) into nodes, depth-first.
void buildNode(const std::vector<RenderInstance>& instances, std::vector<std::uint32_t>& order,
               std::uint32_t begin, std::uint32_t end, std::vector<BvhNode>& nodes) {
  const std::uint32_t index = static_cast<std::uint32_t>(nodes.size());
  nodes.emplace_back();
  mesh::Aabb bounds = instances[order[begin]].world_bounds;
  mesh::Aabb centroids{bounds.center(), bounds.center()};
  for (std::uint32_t k = begin + 1; k < end; ++k) {
    const mesh::Aabb& b = instances[order[k]].world_bounds;
    bounds = unite(bounds, b);
    centroids = unite(centroids, {b.center(), b.center()});
  }
  nodes[index].bounds = bounds;
  if (end - begin <= kLeafSize) {
    nodes[index].first = begin;
    nodes[index].count = end - begin;
    nodes[index].skip = index + 1;
    return;
  }
  const glm::dvec3 extent = centroids.extent();
  int axis = 0;
  if (extent.y > extent[axis]) axis = 1;
  if (extent.z > extent[axis]) axis = 2;
  const std::uint32_t mid = begin + (end - begin) / 2;
  // Median split; ties by instance index so the tree does not depend on the sort.
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](std::uint32_t a, std::uint32_t b) {
                     const double ca = instances[a].world_bounds.center()[axis];
                     const double cb = instances[b].world_bounds.center()[axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  buildNode(instances, order, begin, mid, nodes);
  buildNode(instances, order, mid, end, nodes);
  nodes[index].count = 0;
  nodes[index].skip = static_cast<std::uint32_t>(nodes.size());
}

}  // namespace

int resolveLevel(const LevelChoice& choice, int instance_level, int level_count) {
  if (choice.chosen) return instance_level;
  return choice.level == -1 ? level_count : std::clamp(choice.level, 1, level_count);
}

Result<RenderScene> buildRenderScene(const implicit::Scene& scene, const LevelChoice& levels) {
  COAB_TRY(implicit::validateScene(scene));
  if (scene.instances.empty()) {
    return makeError(ErrorCode::kEmpty, "ray marching: the scene has no instance");
  }
  if (!levels.chosen && levels.level < -1) {
    return invalid("level " + std::to_string(levels.level) + " (must be >= -1)");
  }
  try {
    RenderScene out;
    std::map<std::pair<std::uint32_t, int>, std::uint32_t> geometry_of;
    out.instances.reserve(scene.instances.size());
    for (std::size_t i = 0; i < scene.instances.size(); ++i) {
      const implicit::SceneInstance& si = scene.instances[i];
      const implicit::Spectrum& spectrum = scene.spectra[si.spectrum];
      const int level = resolveLevel(levels, si.level, spectrum.levelCount());
      const auto key = std::make_pair(si.spectrum, level);
      auto found = geometry_of.find(key);
      if (found == geometry_of.end()) {
        Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(spectrum, level);
        if (!g.ok()) return g.error().withContext("instance " + std::to_string(i));
        found = geometry_of.emplace(key, static_cast<std::uint32_t>(out.geometries.size())).first;
        out.geometries.push_back(std::move(g).value());
      }
      RenderInstance r;
      r.geometry = found->second;
      r.model_scale = spectrum.transform.scale;
      r.model_offset = spectrum.transform.offset;
      r.scale = si.scale * spectrum.transform.scale;
      r.rotation = si.rotation;
      r.translation = si.translation;
      // World bounds: the 8 corners of the geometry's frame box, model then world.
      const mesh::Aabb& fb = out.geometries[r.geometry].bounds();
      for (int c = 0; c < 8; ++c) {
        const glm::dvec3 frame((c & 1) ? fb.max.x : fb.min.x, (c & 2) ? fb.max.y : fb.min.y,
                               (c & 4) ? fb.max.z : fb.min.z);
        const glm::dvec3 world =
            si.scale * (si.rotation * spectrum.transform.apply(frame)) + si.translation;
        if (c == 0) {
          r.world_bounds = {world, world};
        } else {
          r.world_bounds = unite(r.world_bounds, {world, world});
        }
      }
      out.bounds = i == 0 ? r.world_bounds : unite(out.bounds, r.world_bounds);
      out.instances.push_back(r);
    }
    out.order.resize(out.instances.size());
    std::iota(out.order.begin(), out.order.end(), 0u);
    buildNode(out.instances, out.order, 0, static_cast<std::uint32_t>(out.order.size()), out.nodes);
    return out;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "ray marching: out of memory");
  }
}

namespace detail {

namespace {

using glm::vec3;

constexpr float kInf = std::numeric_limits<float>::infinity();

vec3 xyz(const glm::vec4& v) {
  return {v.x, v.y, v.z};
}

float dot3(const vec3& a, const vec3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
float length3(const vec3& a) {
  return std::sqrt(dot3(a, a));
}

// --- The float32 twin of implicit_eval.glsl, over a pointer to the geometry's elements. ---

float planar(const sh::ImplicitFace& face, float s, float t, float& ds, float& dt) {
  const float ps[5] = {1.0f, s, s * s, s * s * s, s * s * s * s};
  const float pt[5] = {1.0f, t, t * t, t * t * t, t * t * t * t};
  constexpr int kPowS[15] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0, 4, 3, 2, 1, 0};
  constexpr int kPowT[15] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 4};
  const std::uint32_t count = std::min(face.coefficient_count, 15u);
  float value = 0.0f;
  ds = 0.0f;
  dt = 0.0f;
  for (std::uint32_t k = 0; k < count; ++k) {
    const int i = kPowS[k];
    const int j = kPowT[k];
    const float c = face.c[k >> 2u][static_cast<int>(k & 3u)];
    value += c * ps[i] * pt[j];
    if (i > 0) ds += c * static_cast<float>(i) * ps[i - 1] * pt[j];
    if (j > 0) dt += c * static_cast<float>(j) * ps[i] * pt[j - 1];
  }
  return value;
}

float profile(const sh::ImplicitFace& face, float t, float& dt) {
  const std::uint32_t count = std::min(face.coefficient_count, 5u);
  float value = 0.0f;
  float p = 1.0f;
  float p_1 = 0.0f;
  dt = 0.0f;
  for (std::uint32_t i = 0; i < count; ++i) {
    const float c = face.c[i >> 2u][static_cast<int>(i & 3u)];
    value += c * p;
    if (i > 0u) dt += c * static_cast<float>(i) * p_1;
    p_1 = p;
    p *= t;
  }
  return value;
}

float subvolume(const sh::ImplicitElement& el, const vec3& x, vec3& grad) {
  const vec3 o = xyz(el.origin);
  const vec3 ax = xyz(el.axis_x);
  const vec3 ay = xyz(el.axis_y);
  const vec3 az = xyz(el.axis_z);
  const vec3 w = x - o;
  const vec3 p(dot3(ax, w), dot3(ay, w), dot3(az, w));
  const vec3 c = xyz(el.clip_center);
  const vec3 h = xyz(el.clip_half);
  const vec3 rel = p - c;
  const vec3 d = glm::abs(rel) - h;
  float best;
  vec3 best_grad(0.0f);
  if (d.x > 0.0f || d.y > 0.0f || d.z > 0.0f) {
    const vec3 pos = glm::max(d, vec3(0.0f));
    best = length3(pos);
    best_grad = vec3(rel.x < 0.0f ? -pos.x : pos.x, rel.y < 0.0f ? -pos.y : pos.y,
                     rel.z < 0.0f ? -pos.z : pos.z) /
                best;
  } else {
    int m = 0;
    if (d.y > d[m]) m = 1;
    if (d.z > d[m]) m = 2;
    best = d[m];
    best_grad[m] = rel[m] < 0.0f ? -1.0f : 1.0f;
  }
  const vec3 lo = c - h;
  const vec3 hi = c + h;
  const vec3 q = glm::min(glm::max(p, lo), hi);
  vec3 mask;
  for (int k = 0; k < 3; ++k)
    mask[k] = (p[k] >= lo[k] ? 1.0f : 0.0f) * (p[k] <= hi[k] ? 1.0f : 0.0f);
  const std::uint32_t faces = std::min(el.face_count, sh::kImplicitMaxFaces);
  for (std::uint32_t f = 0; f < faces; ++f) {
    const sh::ImplicitFace& face = el.faces[f];
    float g;
    vec3 fg;
    if (face.kind == sh::kImplicitFacePlanar) {
      const vec3 dd = q - xyz(face.origin);
      const float inv_u = face.origin.w;
      const float inv_v = face.u.w;
      const vec3 fu = xyz(face.u);
      const vec3 fv = xyz(face.v);
      const vec3 fn = xyz(face.n);
      const float s = dot3(fu, dd) * inv_u;
      const float t = dot3(fv, dd) * inv_v;
      float ds, dt;
      g = dot3(fn, dd) - planar(face, s, t, ds, dt);
      fg = fn - (ds * inv_u) * fu - (dt * inv_v) * fv;
    } else {
      const float rho = std::sqrt(q.x * q.x + q.y * q.y);
      const float inv_v = face.u.w;
      float dt;
      g = rho - profile(face, q.z * inv_v, dt);
      fg = vec3(rho > 0.0f ? q.x / rho : 0.0f, rho > 0.0f ? q.y / rho : 0.0f, -dt * inv_v);
    }
    if (g > best) {
      best = g;
      best_grad = fg * mask;
    }
  }
  grad = ax * best_grad.x + ay * best_grad.y + az * best_grad.z;
  return best;
}

float smoothMin(float a, float b, float k, float& wa) {
  const float diff = std::abs(a - b);
  if (!(k > 0.0f) || diff >= k) {
    wa = a <= b ? 1.0f : 0.0f;
    return a <= b ? a : b;
  }
  const float gap = k - diff;
  if (a <= b) {
    wa = (k + diff) / (2.0f * k);
    return a - gap * gap / (4.0f * k);
  }
  wa = (k - diff) / (2.0f * k);
  return b - gap * gap / (4.0f * k);
}

// Ray-box slab test over [tmin, tmax]; inv is 1 / the ray direction with zero components
// replaced by +-1e-20 (safeInverse), so no 0 * infinity arises.
bool rayBox(const vec3& o, const vec3& inv, const vec3& bmin, const vec3& bmax, float tmin,
            float tmax, float& t0, float& t1) {
  const vec3 ta = (bmin - o) * inv;
  const vec3 tb = (bmax - o) * inv;
  const vec3 tn = glm::min(ta, tb);
  const vec3 tf = glm::max(ta, tb);
  t0 = std::max(std::max(tn.x, tn.y), std::max(tn.z, tmin));
  t1 = std::min(std::min(tf.x, tf.y), std::min(tf.z, tmax));
  return t0 <= t1;
}

float safeInverse(float d) {
  const float s = std::abs(d) < 1e-20f ? (d < 0.0f ? -1e-20f : 1e-20f) : d;
  return 1.0f / s;
}

float boxDistance(const vec3& q, const vec3& bmin, const vec3& bmax) {
  const vec3 e = glm::max(glm::max(bmin - q, q - bmax), vec3(0.0f));
  return length3(e);
}

vec3 normalize3(const vec3& v) {
  return v / length3(v);
}

}  // namespace

float evaluatePacked(const sh::ImplicitElement* elements, std::uint32_t count, const vec3& x,
                     vec3& grad) {
  grad = vec3(0.0f);
  if (count == 0u) return kInf;
  float F = 0.0f;
  bool first = true;
  for (std::uint32_t e = 0; e < count; ++e) {
    const sh::ImplicitElement& el = elements[e];
    const std::uint32_t halves = el.mirrored != 0u ? 2u : 1u;
    for (std::uint32_t half = 0; half < halves; ++half) {
      vec3 g;
      float v;
      if (half == 0u) {
        v = subvolume(el, x, g);
      } else {
        const vec3 n = xyz(el.mirror);
        const vec3 mx = x - 2.0f * (dot3(n, x) - el.mirror.w) * n;
        v = subvolume(el, mx, g);
        g = g - 2.0f * dot3(n, g) * n;
      }
      if (first) {
        F = v;
        grad = g;
        first = false;
        continue;
      }
      const float k = el.origin.w;
      float w;
      if (el.negative == 0u) {
        F = smoothMin(F, v, k, w);
        grad = w * grad + (1.0f - w) * g;
      } else {
        F = -smoothMin(-F, v, k, w);
        grad = w * grad - (1.0f - w) * g;
      }
    }
  }
  return F;
}

std::uint32_t evaluationCost(const sh::ImplicitElement* elements, std::uint32_t count,
                             const EvaluationLoopCost& model) {
  std::uint64_t cost = model.base;
  for (std::uint32_t e = 0; e < count; ++e) {
    const sh::ImplicitElement& el = elements[e];
    const std::uint64_t halves = el.mirrored != 0u ? 2u : 1u;
    std::uint64_t per_half = model.per_half;
    const std::uint32_t faces = std::min(el.face_count, sh::kImplicitMaxFaces);
    for (std::uint32_t f = 0; f < faces; ++f) {
      const sh::ImplicitFace& face = el.faces[f];
      const std::uint32_t n = face.kind == sh::kImplicitFacePlanar
                                  ? std::min(face.coefficient_count, 15u)
                                  : std::min(face.coefficient_count, 5u);
      per_half += 2 + n;
    }
    cost += model.per_element + halves * per_half;
  }
  return static_cast<std::uint32_t>(std::min<std::uint64_t>(cost, 0xFFFFFFFFu));
}

Status validateMarch(const Camera& camera, const MarchOptions& o) {
  COAB_TRY(validateCamera(camera));
  if (o.width < 1 || o.width > 8192 || o.height < 1 || o.height > 8192) {
    return invalid("image of " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                   " pixels (must be 1..8192 on each side)");
  }
  if (o.max_steps < 1 || o.max_steps > 65535) return invalid("max_steps must be in [1, 65535]");
  if (!std::isfinite(o.hit_epsilon) || !(o.hit_epsilon > 0.0) || o.hit_epsilon > 0.01) {
    return invalid("hit_epsilon must be in (0, 0.01]");
  }
  if (!std::isfinite(o.shadow_softness) || o.shadow_softness < 1.0 || o.shadow_softness > 128.0) {
    return invalid("shadow_softness must be in [1, 128]");
  }
  if (!std::isfinite(o.ao_radius) || !(o.ao_radius > 0.0) || o.ao_radius > 1.0) {
    return invalid("ao_radius must be in (0, 1]");
  }
  if (o.threads < 0 || o.threads > 256) return invalid("threads must be in [0, 256]");
  const ShadingOptions& s = o.shading;
  const auto finite3 = [](const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  if (!finite3(s.key_light) || !(glm::length(s.key_light) > 0.0) || !finite3(s.up) ||
      !(glm::length(s.up) > 0.0)) {
    return invalid("the key light and up must be finite and non-zero");
  }
  for (double v : {s.key_intensity, s.sky_ambient, s.ground_ambient}) {
    if (!std::isfinite(v) || v < 0.0 || v > 4.0) return invalid("light intensities in [0, 4]");
  }
  return Status();
}

Result<PackedScene> packScene(const RenderScene& scene, const MarchOptions& options) {
  if (scene.instances.empty() || scene.nodes.empty()) {
    return makeError(ErrorCode::kEmpty, "ray marching: the scene has no instance");
  }
  try {
    PackedScene out;
    std::vector<std::uint32_t> offsets(scene.geometries.size());
    std::vector<std::uint32_t> counts(scene.geometries.size());
    std::vector<std::uint32_t> costs(scene.geometries.size());
    for (std::size_t g = 0; g < scene.geometries.size(); ++g) {
      Result<std::vector<sh::ImplicitElement>> packed = implicit::packGeometry(scene.geometries[g]);
      if (!packed.ok()) return packed.error();
      offsets[g] = static_cast<std::uint32_t>(out.elements.size());
      counts[g] = static_cast<std::uint32_t>(packed->size());
      costs[g] = evaluationCost(packed->data(), counts[g]);
      out.elements.insert(out.elements.end(), packed->begin(), packed->end());
    }
    const double eps = options.hit_epsilon * scene.bounds.diagonal();
    out.instances.resize(scene.order.size());
    for (std::size_t k = 0; k < scene.order.size(); ++k) {
      const std::uint32_t index = scene.order[k];
      const RenderInstance& r = scene.instances[index];
      const implicit::AbstractionGeometry& geometry = scene.geometries[r.geometry];
      // frame = M world + c with M = R^T / S, c = -(R^T t / scale_world + offset) / model_scale.
      const double s = r.scale;
      const glm::dmat3 rt = glm::transpose(r.rotation);
      const glm::dvec3 c =
          -(rt * r.translation / (s / r.model_scale) + r.model_offset) / r.model_scale;
      sh::RaymarchInstance& pi = out.instances[k];
      pi = sh::RaymarchInstance{};
      // Row j of M: column j of R over S.
      for (int j = 0; j < 3; ++j) {
        const glm::vec4 row(toFloat(r.rotation[j].x / s), toFloat(r.rotation[j].y / s),
                            toFloat(r.rotation[j].z / s), toFloat(c[j]));
        (j == 0 ? pi.m0 : j == 1 ? pi.m1 : pi.m2) = row;
      }
      const glm::dvec3 lo = r.world_bounds.min - glm::dvec3(eps);
      const glm::dvec3 hi = r.world_bounds.max + glm::dvec3(eps);
      pi.bounds_min = glm::vec4(toFloat(lo.x), toFloat(lo.y), toFloat(lo.z), 0.0f);
      pi.bounds_max = glm::vec4(toFloat(hi.x), toFloat(hi.y), toFloat(hi.z), 0.0f);
      pi.scales = glm::vec4(toFloat(s), toFloat(s / geometry.lipschitz()),
                            toFloat(options.ao_radius * r.world_bounds.diagonal()), 0.0f);
      pi.element_offset = offsets[r.geometry];
      pi.element_count = counts[r.geometry];
      pi.cost = costs[r.geometry];
      pi.index = index;
      out.max_cost = std::max(out.max_cost, pi.cost);
    }
    // Nodes: leaves bound their packed instance boxes; inner nodes their two children (the left
    // child follows its parent, the right child is where the left subtree ends).
    out.nodes.resize(scene.nodes.size());
    for (std::size_t n = scene.nodes.size(); n-- > 0;) {
      const BvhNode& node = scene.nodes[n];
      sh::RaymarchNode& pn = out.nodes[n];
      pn = sh::RaymarchNode{};
      pn.first = node.first;
      pn.count = node.count;
      pn.skip = node.skip;
      if (node.count > 0) {
        glm::vec4 lo = out.instances[node.first].bounds_min;
        glm::vec4 hi = out.instances[node.first].bounds_max;
        for (std::uint32_t k = 1; k < node.count; ++k) {
          lo = glm::min(lo, out.instances[node.first + k].bounds_min);
          hi = glm::max(hi, out.instances[node.first + k].bounds_max);
        }
        pn.bounds_min = lo;
        pn.bounds_max = hi;
      } else {
        const sh::RaymarchNode& left = out.nodes[n + 1];
        const sh::RaymarchNode& right = out.nodes[left.skip];
        pn.bounds_min = glm::min(left.bounds_min, right.bounds_min);
        pn.bounds_max = glm::max(left.bounds_max, right.bounds_max);
      }
    }
    return out;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "ray marching: out of memory");
  }
}

sh::RaymarchPush makePush(const RenderScene& scene, const Camera& camera,
                          const MarchOptions& options, std::uint32_t node_count) {
  const glm::dvec3 f = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 r = glm::normalize(glm::cross(f, camera.up));
  const glm::dvec3 u = glm::cross(r, f);
  const double t = std::tan(0.5 * camera.fov_y_degrees * 3.14159265358979323846 / 180.0);
  const double a = static_cast<double>(options.width) / static_cast<double>(options.height);
  const ShadingOptions& s = options.shading;
  const glm::dvec3 l = glm::normalize(s.key_light);
  const glm::dvec3 up = glm::normalize(s.up);
  sh::RaymarchPush p{};
  p.eye = toFloat4(camera.eye, options.hit_epsilon * scene.bounds.diagonal());
  p.forward = toFloat4(f, options.shadow_softness);
  p.right = toFloat4(r * (t * a), options.width);
  p.up = toFloat4(u * t, options.height);
  p.light = toFloat4(l, s.key_intensity);
  p.sky_up = toFloat4(up, s.sky_ambient);
  p.ground_ambient = toFloat(s.ground_ambient);
  p.node_count = node_count;
  p.max_steps = static_cast<std::uint32_t>(options.max_steps);
  p.flags = (options.shadows ? sh::kRaymarchFlagShadows : 0u) |
            (options.ambient_occlusion ? sh::kRaymarchFlagAo : 0u);
  p.row_offset = 0;
  p.band_rows = static_cast<std::uint32_t>(options.height);
  p.loop_budget = sh::kRaymarchMaxLoopBudget;
  p.counter = 0;
  return p;
}

sh::RaymarchState initialState() {
  sh::RaymarchState s{};
  s.normal_depth = glm::vec4(0.0f, 0.0f, 0.0f, kInf);
  s.light = 0.0f;
  s.instance = sh::kNoIndex;
  s.phase = sh::kRaymarchPhasePrimary;
  s.node = 0;
  s.slot = 0;
  s.current = sh::kNoIndex;
  s.best_t = kInf;
  s.shadow = 1.0f;
  return s;
}

namespace {

// Where a pixel goes after its normal, or after its shadow: the next enabled phase.
void startShadowOrLater(sh::RaymarchState& s, const sh::RaymarchPush& p, bool after_shadow) {
  s.node = 0;
  s.slot = 0;
  s.steps = 0;
  if (!after_shadow && (p.flags & sh::kRaymarchFlagShadows) != 0u &&
      dot3(xyz(s.normal_depth), xyz(p.light)) > 0.0f) {
    s.phase = sh::kRaymarchPhaseShadow;
    return;
  }
  if ((p.flags & sh::kRaymarchFlagAo) != 0u) {
    s.phase = sh::kRaymarchPhaseAo;
    s.occlusion = 0.0f;
    s.dmin = kInf;  // set from the hit instance's radius on the first AO step
    return;
  }
  s.phase = sh::kRaymarchPhaseLight;
}

// Where a pixel goes once the walk of its primary ray is over with a hit: no evaluation, the
// march kept d at the hit (best_dist). F <= 0 there: the crossing lies in the last march step,
// from best_prev (where d was the step, best_t - best_prev > 0) to best_t; F > 0: steps ahead
// look for F <= 0; no step before the hit (the ray started within eps): the hit itself.
void startRefinement(sh::RaymarchState& s) {
  s.steps = 0;
  s.slot = 0;
  s.t = s.best_t;
  if (s.best_dist > 0.0f) {
    s.t_end = s.best_dist;
    s.phase = sh::kRaymarchPhaseRefineAhead;
  } else if (s.best_prev < s.best_t) {
    s.t_prev = s.best_prev;
    s.t_end = s.best_t - s.best_prev;
    s.best_prev = s.best_dist;
    s.phase = sh::kRaymarchPhaseRoot;
  } else {
    s.phase = sh::kRaymarchPhaseNormal;
  }
}

// The regula falsi point of the bracket [t_prev, t] with d = t_end > 0 at t_prev and
// d = best_prev <= 0 at t (raymarch.h), kept within the bracket.
float rootPoint(const sh::RaymarchState& s) {
  const float denom = s.t_end - s.best_prev;
  const float m =
      denom > 0.0f ? s.t_prev + (s.t - s.t_prev) * (s.t_end / denom) : 0.5f * (s.t_prev + s.t);
  return std::min(std::max(m, s.t_prev), s.t);
}

}  // namespace

bool marchPixel(const PackedScene& scene, const sh::RaymarchPush& p, const ShadingOptions& shading,
                std::uint32_t x, std::uint32_t y, std::uint32_t budget, sh::RaymarchState& s) {
  const float width = p.right.w;
  const float height = p.up.w;
  const float sx = 2.0f * (static_cast<float>(x) + 0.5f) / width - 1.0f;
  const float sy = 1.0f - 2.0f * (static_cast<float>(y) + 0.5f) / height;
  const vec3 o = xyz(p.eye);
  const vec3 d = normalize3(xyz(p.forward) + sx * xyz(p.right) + sy * xyz(p.up));
  const vec3 inv_d(safeInverse(d.x), safeInverse(d.y), safeInverse(d.z));
  const float eps = p.eye.w;
  const vec3 l = xyz(p.light);
  const vec3 inv_l(safeInverse(l.x), safeInverse(l.y), safeInverse(l.z));
  const float ao_count = static_cast<float>(sh::kRaymarchAoSamples);

  std::uint32_t used = 0;
  while (s.phase != sh::kRaymarchPhaseDone) {
    if (used + 1u > budget) return false;
    used += 1u;
    const std::uint32_t phase = s.phase;
    if (phase == sh::kRaymarchPhasePrimary || phase == sh::kRaymarchPhaseShadow ||
        phase == sh::kRaymarchPhaseAo) {
      // One step of a stackless BVH traversal: the primary ray over [0, best_t], the shadow ray
      // from just above the hit, or the boxes within the AO sample's current distance.
      const bool primary = phase == sh::kRaymarchPhasePrimary;
      const bool shadow = phase == sh::kRaymarchPhaseShadow;
      const vec3 hit_n = xyz(s.normal_depth);
      const vec3 hit_p = o + s.normal_depth.w * d;
      const vec3 so = hit_p + (10.0f * eps) * hit_n;
      float ao_h = 0.0f;
      vec3 q(0.0f);
      if (phase == sh::kRaymarchPhaseAo) {
        ao_h =
            scene.instances[s.instance].scales.z * (static_cast<float>(s.steps) + 1.0f) / ao_count;
        if (!(s.dmin <= ao_h)) s.dmin = ao_h;
        q = hit_p + ao_h * hit_n;
      }
      if (s.node >= p.node_count) {
        if (primary) {
          if (s.instance == sh::kNoIndex) {
            s.phase = sh::kRaymarchPhaseDone;
          } else {
            startRefinement(s);
          }
        } else if (shadow) {
          startShadowOrLater(s, p, true);
        } else {
          s.occlusion += std::clamp((ao_h - s.dmin) / ao_h, 0.0f, 1.0f);
          s.steps += 1u;
          s.node = 0;
          s.slot = 0;
          s.dmin = kInf;
          if (s.steps >= sh::kRaymarchAoSamples) s.phase = sh::kRaymarchPhaseLight;
        }
        continue;
      }
      const sh::RaymarchNode& node = scene.nodes[s.node];
      vec3 bmin, bmax;
      if (s.slot == 0u) {
        bmin = xyz(node.bounds_min);
        bmax = xyz(node.bounds_max);
      } else {
        const std::uint32_t k = s.slot - 1u;
        if (k >= node.count) {
          s.node = node.skip;
          s.slot = 0;
          continue;
        }
        bmin = xyz(scene.instances[node.first + k].bounds_min);
        bmax = xyz(scene.instances[node.first + k].bounds_max);
      }
      float t0 = 0.0f, t1 = 0.0f;
      bool pass;
      if (primary) {
        pass = rayBox(o, inv_d, bmin, bmax, 0.0f, s.best_t, t0, t1);
      } else if (shadow) {
        pass = rayBox(so, inv_l, bmin, bmax, 0.0f, kInf, t0, t1);
      } else {
        pass = boxDistance(q, bmin, bmax) < s.dmin;
      }
      if (s.slot == 0u) {
        if (!pass) {
          s.node = node.skip;
        } else if (node.count == 0u) {
          s.node += 1u;
        } else {
          s.slot = 1u;
        }
        continue;
      }
      const std::uint32_t candidate = node.first + s.slot - 1u;
      s.slot += 1u;
      if (pass) {
        s.current = candidate;
        s.t = t0;
        s.t_end = t1;
        s.t_prev = t0;
        if (primary || shadow) s.steps = 0;
        s.phase = primary  ? sh::kRaymarchPhasePrimaryMarch
                  : shadow ? sh::kRaymarchPhaseShadowMarch
                           : sh::kRaymarchPhaseAoEval;
      }
      continue;
    }
    if (phase == sh::kRaymarchPhaseLight) {
      const glm::dvec3 n(s.normal_depth.x, s.normal_depth.y, s.normal_depth.z);
      const double ao = (p.flags & sh::kRaymarchFlagAo) != 0u
                            ? 1.0 - static_cast<double>(s.occlusion) / ao_count
                            : 1.0;
      s.light = static_cast<float>(lightAt(n, static_cast<double>(s.shadow), ao, shading));
      if (dot3(xyz(s.normal_depth), d) > 0.0f) {
        s.normal_depth = glm::vec4(-xyz(s.normal_depth), s.normal_depth.w);
      }
      s.instance = scene.instances[s.instance].index;
      s.phase = sh::kRaymarchPhaseDone;
      continue;
    }
    // Every other phase evaluates one instance once.
    const std::uint32_t which =
        (phase == sh::kRaymarchPhasePrimaryMarch || phase == sh::kRaymarchPhaseShadowMarch ||
         phase == sh::kRaymarchPhaseAoEval)
            ? s.current
            : s.instance;
    const sh::RaymarchInstance& inst = scene.instances[which];
    if (used + inst.cost > budget) return false;
    used += inst.cost;
    const float ahead = s.t + std::max(s.t_end, eps);
    const float root = rootPoint(s);
    vec3 point;
    if (phase == sh::kRaymarchPhasePrimaryMarch) {
      point = o + s.t * d;
    } else if (phase == sh::kRaymarchPhaseRefineAhead) {
      point = o + ahead * d;
    } else if (phase == sh::kRaymarchPhaseRoot) {
      point = o + root * d;
    } else if (phase == sh::kRaymarchPhaseNormal) {
      point = o + s.t * d;
    } else if (phase == sh::kRaymarchPhaseShadowMarch) {
      point = o + s.normal_depth.w * d + (10.0f * eps) * xyz(s.normal_depth) + s.t * l;
    } else {
      const float h =
          scene.instances[s.instance].scales.z * (static_cast<float>(s.steps) + 1.0f) / ao_count;
      point = o + s.normal_depth.w * d + h * xyz(s.normal_depth);
    }
    const vec3 frame(dot3(xyz(inst.m0), point) + inst.m0.w, dot3(xyz(inst.m1), point) + inst.m1.w,
                     dot3(xyz(inst.m2), point) + inst.m2.w);
    vec3 g;
    const float F =
        evaluatePacked(scene.elements.data() + inst.element_offset, inst.element_count, frame, g);
    const float dist = F * inst.scales.y;
    // The refinement ends at the crossing: a point whose |d| is within the root tolerance, or
    // where it gives up; the gradient there gives the normal.
    const float tolerance = sh::kRaymarchRootTolerance * eps;
    bool crossing = false;
    float crossing_t = 0.0f;
    if (phase == sh::kRaymarchPhasePrimaryMarch) {
      if (dist <= eps) {
        s.best_t = s.t;
        s.best_prev = s.t_prev;
        s.best_dist = dist;
        s.instance = s.current;
        s.phase = sh::kRaymarchPhasePrimary;
      } else {
        s.t_prev = s.t;
        s.t += dist;
        s.steps += 1u;
        if (s.t > s.t_end || s.steps >= p.max_steps) s.phase = sh::kRaymarchPhasePrimary;
      }
    } else if (phase == sh::kRaymarchPhaseRefineAhead) {
      if (std::abs(dist) <= tolerance) {
        crossing = true;
        crossing_t = ahead;
      } else if (F <= 0.0f) {
        // The bracket [t, ahead]; t_end keeps d at t.
        s.t_prev = s.t;
        s.t = ahead;
        s.best_prev = dist;
        s.steps = 0;
        s.slot = 0;
        s.phase = sh::kRaymarchPhaseRoot;
      } else {
        s.t = ahead;
        s.t_end = dist;
        s.steps += 1u;
        if (s.steps >= sh::kRaymarchRefineSteps) {
          // No crossing ahead (a grazing near miss): the hit itself.
          s.t = s.best_t;
          s.phase = sh::kRaymarchPhaseNormal;
        }
      }
    } else if (phase == sh::kRaymarchPhaseRoot) {
      s.steps += 1u;
      if (std::abs(dist) <= tolerance || s.steps >= sh::kRaymarchRootSteps) {
        crossing = true;
        crossing_t = root;
      } else if (F <= 0.0f) {
        // The upper end moves; Illinois: when it moves twice in a row, the lower end's d halves.
        s.t = root;
        s.best_prev = dist;
        if (s.slot == 2u) s.t_end *= 0.5f;
        s.slot = 2u;
      } else {
        s.t_prev = root;
        s.t_end = dist;
        if (s.slot == 1u) s.best_prev *= 0.5f;
        s.slot = 1u;
      }
    } else if (phase == sh::kRaymarchPhaseNormal) {
      crossing = true;
      crossing_t = s.t;
    } else if (phase == sh::kRaymarchPhaseShadowMarch) {
      s.shadow = std::min(s.shadow, p.forward.w * dist / std::max(s.t, eps));
      if (dist <= eps || s.shadow <= 0.0f) {
        s.shadow = 0.0f;
        startShadowOrLater(s, p, true);
      } else {
        s.t += dist;
        s.steps += 1u;
        if (s.t > s.t_end || s.steps >= p.max_steps) s.phase = sh::kRaymarchPhaseShadow;
      }
    } else {
      // AO: the world distance estimate F / |grad F| (F / L where the gradient vanishes).
      const vec3 gw = g.x * xyz(inst.m0) + g.y * xyz(inst.m1) + g.z * xyz(inst.m2);
      const float glen = length3(gw) * inst.scales.x;
      const float ad = glen > 0.0f ? F * inst.scales.x / glen : dist;
      s.dmin = std::min(s.dmin, ad);
      s.phase = sh::kRaymarchPhaseAo;
    }
    if (crossing) {
      vec3 n = g.x * xyz(inst.m0) + g.y * xyz(inst.m1) + g.z * xyz(inst.m2);
      const float len = length3(n);
      // The outward normal: shadows, AO and light start from it (a normal flipped toward the
      // camera points into the solid at a grazing hit on a silhouette); the output faces the
      // camera (phase kRaymarchPhaseLight).
      n = len > 0.0f ? n / len : -d;
      s.normal_depth = glm::vec4(n, crossing_t);
      startShadowOrLater(s, p, false);
    }
  }
  return true;
}

}  // namespace detail

Result<RenderBuffers> marchCpu(const RenderScene& scene, const Camera& camera,
                               const MarchOptions& options) {
  COAB_TRY(detail::validateMarch(camera, options));
  Result<detail::PackedScene> packed = detail::packScene(scene, options);
  if (!packed.ok()) return packed.error();
  const sh::RaymarchPush push =
      detail::makePush(scene, camera, options, static_cast<std::uint32_t>(packed->nodes.size()));
  try {
    RenderBuffers out = missBuffers(options.width, options.height);
    unsigned threads = options.threads > 0 ? static_cast<unsigned>(options.threads)
                                           : std::max(1u, std::thread::hardware_concurrency());
    threads = std::min<unsigned>(threads, static_cast<unsigned>(options.height));
    const auto rows = [&](unsigned first) {
      for (int y = static_cast<int>(first); y < options.height; y += static_cast<int>(threads)) {
        for (int x = 0; x < options.width; ++x) {
          sh::RaymarchState s = detail::initialState();
          detail::marchPixel(*packed, push, options.shading, static_cast<std::uint32_t>(x),
                             static_cast<std::uint32_t>(y), ~0u, s);
          const std::size_t i = static_cast<std::size_t>(y) * options.width + x;
          out.depth[i] = s.normal_depth.w;
          out.normal[i] = glm::vec3(s.normal_depth);
          out.light[i] = s.light;
          out.instance[i] = s.instance;
        }
      }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t)
      pool.emplace_back(rows, t);
    rows(0);
    for (std::thread& t : pool)
      t.join();
    return out;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "ray marching: out of memory");
  } catch (const std::system_error&) {
    return makeError(ErrorCode::kInternal, "ray marching: cannot start threads");
  }
}

}  // namespace coab::render
