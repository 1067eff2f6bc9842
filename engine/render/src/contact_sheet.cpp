// Contact sheet renderer: a small deferred software rasterizer (contact_sheet.h).
//
// Per panel, on its own worker thread:
//  1. corner normals: each triangle corner averages the (area-weighted) normals of the triangles
//     around its vertex that lie within the crease angle of its own triangle;
//  2. vertices are projected by one perspective camera fitted to a bounding sphere;
//  3. triangles are scan-converted with integer edge functions on vertices snapped to 1/256 of a
//     sample and the top-left fill rule (J. Pineda, "A parallel algorithm for polygon
//     rasterization", SIGGRAPH 1988), so triangles sharing an edge leave no gap and cover no sample
//     twice; a depth buffer of inverse view depth keeps the nearest triangle per sample and its
//     perspective-correct barycentric coordinates;
//  4. each sample is shaded (Lambert key light plus hemisphere ambient, two-sided normals) and
//     marked as an outline where coverage changes, where the second difference of inverse depth
//     jumps (inverse depth is affine in screen space on a plane, so planes at any slope give none;
//     a depth discontinuity gives one of the size of the jump, see T. Saito, T. Takahashi,
//     "Comprehensible rendering of 3-D shapes", SIGGRAPH 1990), or, lighter, where neighbouring
//     normals differ by more than the crease angle;
//  5. supersamples are box-filtered into the sheet image.
// Captions are stb_easy_font quads rasterized with 4 x 4 coverage samples per pixel.
#include "coab/render/contact_sheet.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include <stb/stb_easy_font.h>
#include <stb/stb_image_write.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>

#include "coab/core/file_io.h"

namespace coab::render {

namespace {

constexpr int kMaxImageSide = 16384;
constexpr int kMaxSamplesPerSide = 8192;      // panel side x supersample
constexpr std::int64_t kSubpixel = 256;       // fixed-point steps per sample
constexpr float kDepthJump = 0.02f;           // relative second difference of inverse depth
constexpr float kCreaseStrength = 0.55f;      // crease line opacity (outlines: 1)
constexpr std::size_t kMaxSmoothDegree = 64;  // vertices of higher degree shade flat
constexpr std::size_t kThreadMemoryBudget = std::size_t{2} << 30;  // bytes of all workers' buffers

const glm::vec3 kSheetBackground(kSheetBackgroundGrey / 255.0f);
const glm::vec3 kPanelBackground(kPanelBackgroundGrey / 255.0f);
const glm::vec3 kFrameColor(kFrameGrey / 255.0f);
const glm::vec3 kOutlineColor{0.10f, 0.10f, 0.12f};
const glm::vec3 kCaptionColor{0.15f, 0.15f, 0.17f};
const glm::vec3 kTitleColor{0.05f, 0.05f, 0.07f};

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "contact sheet: " + message);
}

bool finite3(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool inRange(float v, float lo, float hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

float captionScale(const ContactSheetOptions& o) {
  if (o.caption_scale > 0.0f) return o.caption_scale;
  return std::clamp(static_cast<float>(o.panel_width / 80) * 0.5f, 1.0f, 3.0f);
}

Status validateOptions(const ContactSheetOptions& o) {
  if (o.panel_width < 32 || o.panel_width > 4096 || o.panel_height < 32 || o.panel_height > 4096) {
    return invalid("panel size " + std::to_string(o.panel_width) + " x " +
                   std::to_string(o.panel_height) + " is outside [32, 4096]");
  }
  if (o.columns < 0 || o.columns > 1024) {
    return invalid("columns " + std::to_string(o.columns) + " is outside [0, 1024]");
  }
  if (o.supersample < 1 || o.supersample > 4) {
    return invalid("supersample " + std::to_string(o.supersample) + " is outside [1, 4]");
  }
  if (std::max(o.panel_width, o.panel_height) * o.supersample > kMaxSamplesPerSide) {
    return invalid("panel side x supersample is over " + std::to_string(kMaxSamplesPerSide));
  }
  if (o.threads < 0 || o.threads > 256) return invalid("threads is outside [0, 256]");
  if (!finite3(o.up) || !finite3(o.front) || glm::length(o.up) == 0.0f ||
      glm::length(o.front) == 0.0f) {
    return invalid("up and front must be finite and non-zero");
  }
  if (glm::length(glm::cross(glm::normalize(o.up), glm::normalize(o.front))) < 1e-3f) {
    return invalid("up and front are parallel");
  }
  if (!inRange(o.azimuth_degrees, -180.0f, 180.0f) ||
      !inRange(o.elevation_degrees, -89.0f, 89.0f) ||
      !inRange(o.field_of_view_degrees, 5.0f, 120.0f)) {
    return invalid("azimuth, elevation or field of view out of range");
  }
  if (!finite3(o.key_light) || glm::length(o.key_light) == 0.0f) {
    return invalid("key_light must be finite and non-zero");
  }
  if (!inRange(o.key_intensity, 0.0f, 4.0f) || !inRange(o.sky_ambient, 0.0f, 4.0f) ||
      !inRange(o.ground_ambient, 0.0f, 4.0f)) {
    return invalid("light intensities must be in [0, 4]");
  }
  if (!inRange(o.crease_angle_degrees, 0.0f, 180.0f)) {
    return invalid("crease angle must be in [0, 180] degrees");
  }
  if (o.caption_scale != 0.0f && !inRange(o.caption_scale, 0.5f, 8.0f)) {
    return invalid("caption scale must be 0 or in [0.5, 8]");
  }
  return Status::Ok();
}

Status validatePanel(const SheetPanel& p, std::size_t index) {
  const std::string name = "panel " + std::to_string(index);
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    if (!finite3(p.positions[i])) {
      return invalid(name + ": position " + std::to_string(i) + " is not finite");
    }
  }
  const std::size_t n = p.positions.size();
  for (std::size_t t = 0; t < p.triangles.size(); ++t) {
    const glm::uvec3& tri = p.triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] >= n) {
        return invalid(name + ": triangle " + std::to_string(t) + " has index " +
                       std::to_string(tri[k]) + " >= " + std::to_string(n) + " positions");
      }
    }
  }
  if (!p.triangle_colors.empty() && p.triangle_colors.size() != p.triangles.size()) {
    return invalid(name + ": " + std::to_string(p.triangle_colors.size()) +
                   " triangle colours for " + std::to_string(p.triangles.size()) + " triangles");
  }
  if (!finite3(p.color)) return invalid(name + ": colour is not finite");
  for (const glm::vec3& c : p.triangle_colors) {
    if (!finite3(c)) return invalid(name + ": a triangle colour is not finite");
  }
  return Status::Ok();
}

// ---- Text ---------------------------------------------------------------------------------------

std::string printable(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    if (c < 32 || c > 126) c = '?';
  }
  return out;
}

float textWidth(std::string text, float scale) {
  return static_cast<float>(stb_easy_font_width(text.data())) * scale;
}

// `text` (printable) cut to at most `width` pixels at `scale`, ending in "..." when cut.
std::string fitText(const std::string& text, float scale, float width) {
  if (textWidth(text, scale) <= width) return text;
  std::string cut = text;
  while (!cut.empty() && textWidth(cut + "...", scale) > width)
    cut.pop_back();
  if (cut.empty() && textWidth("...", scale) > width) return {};
  return cut + "...";
}

void blendPixel(Image& image, int x, int y, const glm::vec3& color, float alpha) {
  std::uint8_t* px = &image.rgb[(static_cast<std::size_t>(y) * image.width + x) * 3];
  for (int c = 0; c < 3; ++c) {
    const float v = static_cast<float>(px[c]) / 255.0f * (1.0f - alpha) + color[c] * alpha;
    px[c] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
  }
}

// Draws one line of printable text with its top-left corner at (x, y), clipped to `clip`: the
// union of the font's quads, covered at 4 x 4 samples per pixel.
void drawText(Image& image, const PixelRect& clip, float x, float y, float scale,
              const std::string& text, const glm::vec3& color) {
  if (text.empty()) return;
  std::string buffer_text = text;
  std::vector<char> vertices(text.size() * 1024 + 64);
  const int quads = stb_easy_font_print(0.0f, 0.0f, buffer_text.data(), nullptr, vertices.data(),
                                        static_cast<int>(vertices.size()));
  constexpr int kSub = 4;
  const int px0 = std::max(clip.x, static_cast<int>(std::floor(x)));
  const int py0 = std::max(clip.y, static_cast<int>(std::floor(y)));
  const int px1 =
      std::min(clip.x + clip.width, static_cast<int>(std::ceil(x + textWidth(text, scale))) + 1);
  const int py1 = std::min(clip.y + clip.height, static_cast<int>(std::ceil(y + 13.0f * scale)));
  if (px1 <= px0 || py1 <= py0) return;
  const int mw = (px1 - px0) * kSub;
  const int mh = (py1 - py0) * kSub;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(mw) * mh, 0);
  // Sample i (in mask units) has its centre at i + 0.5; a quad [a, b) covers i when
  // a <= i + 0.5 < b, i.e. ceil(a - 0.5) <= i < ceil(b - 0.5).
  auto first = [](float a) { return static_cast<int>(std::ceil(a - 0.5f)); };
  for (int q = 0; q < quads; ++q) {
    float v0[2];
    float v2[2];
    std::memcpy(v0, vertices.data() + q * 64, sizeof v0);       // vertex 0: (x0, y0)
    std::memcpy(v2, vertices.data() + q * 64 + 32, sizeof v2);  // vertex 2: (x1, y1)
    const float ax = (x + v0[0] * scale - static_cast<float>(px0)) * kSub;
    const float bx = (x + v2[0] * scale - static_cast<float>(px0)) * kSub;
    const float ay = (y + v0[1] * scale - static_cast<float>(py0)) * kSub;
    const float by = (y + v2[1] * scale - static_cast<float>(py0)) * kSub;
    const int i0 = std::max(0, first(ax));
    const int i1 = std::min(mw, first(bx));
    const int j0 = std::max(0, first(ay));
    const int j1 = std::min(mh, first(by));
    for (int j = j0; j < j1; ++j) {
      std::fill(mask.begin() + static_cast<std::ptrdiff_t>(j) * mw + i0,
                mask.begin() + static_cast<std::ptrdiff_t>(j) * mw + std::max(i0, i1), 1);
    }
  }
  for (int py = py0; py < py1; ++py) {
    for (int px = px0; px < px1; ++px) {
      int count = 0;
      for (int j = 0; j < kSub; ++j) {
        const std::uint8_t* row =
            &mask[static_cast<std::size_t>((py - py0) * kSub + j) * mw + (px - px0) * kSub];
        for (int i = 0; i < kSub; ++i)
          count += row[i];
      }
      if (count > 0) blendPixel(image, px, py, color, static_cast<float>(count) / (kSub * kSub));
    }
  }
}

void fillRect(Image& image, const PixelRect& r, const glm::vec3& color) {
  std::array<std::uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k) {
    c[k] = static_cast<std::uint8_t>(std::lround(std::clamp(color[k], 0.0f, 1.0f) * 255.0f));
  }
  for (int y = std::max(0, r.y); y < std::min(image.height, r.y + r.height); ++y) {
    for (int x = std::max(0, r.x); x < std::min(image.width, r.x + r.width); ++x) {
      std::memcpy(&image.rgb[(static_cast<std::size_t>(y) * image.width + x) * 3], c.data(), 3);
    }
  }
}

// ---- Camera -------------------------------------------------------------------------------------

struct Sphere {
  glm::dvec3 center{0.0};
  double radius = 0.0;
  bool empty = true;
};

// The sphere around the AABB centre of the vertices the panels' triangles use, through the
// farthest of them.
Sphere boundingSphere(std::span<const SheetPanel* const> panels) {
  Sphere s;
  glm::dvec3 lo(std::numeric_limits<double>::infinity());
  glm::dvec3 hi(-std::numeric_limits<double>::infinity());
  for (const SheetPanel* p : panels) {
    for (const glm::uvec3& t : p->triangles) {
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 v(p->positions[t[k]]);
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
        s.empty = false;
      }
    }
  }
  if (s.empty) return s;
  s.center = 0.5 * (lo + hi);
  for (const SheetPanel* p : panels) {
    for (const glm::uvec3& t : p->triangles) {
      for (int k = 0; k < 3; ++k) {
        s.radius = std::max(s.radius, glm::length(glm::dvec3(p->positions[t[k]]) - s.center));
      }
    }
  }
  if (!(s.radius > 0.0)) s.radius = 1.0;  // a single point: any scale shows nothing
  return s;
}

struct Frame {  // the models' orthonormal frame
  glm::dvec3 right, up, front;
};

Frame modelFrame(const ContactSheetOptions& o) {
  Frame f;
  f.up = glm::normalize(glm::dvec3(o.up));
  f.front = glm::normalize(glm::dvec3(o.front) - glm::dot(glm::dvec3(o.front), f.up) * f.up);
  f.right = glm::cross(f.up, f.front);
  return f;
}

struct Camera {
  glm::dvec3 eye{0.0}, right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};
  double focal = 1.0;  // samples per unit of view-plane offset at depth 1
  double cx = 0.0;     // principal point, in samples
  double cy = 0.0;
  double ref_depth = 1.0;  // inverse depths are stored as ref_depth / depth (about 1)
};

Camera fitCamera(const Sphere& sphere, const ContactSheetOptions& o, int sw, int sh) {
  const Frame f = modelFrame(o);
  const double az = glm::radians(static_cast<double>(o.azimuth_degrees));
  const double el = glm::radians(static_cast<double>(o.elevation_degrees));
  const glm::dvec3 dir = glm::normalize(
      std::cos(el) * (std::cos(az) * f.front + std::sin(az) * f.right) + std::sin(el) * f.up);
  const double half_fov = glm::radians(static_cast<double>(o.field_of_view_degrees)) * 0.5;
  const double distance = sphere.radius * kFitMargin / std::sin(half_fov);
  Camera c;
  c.eye = sphere.center + distance * dir;
  c.forward = -dir;
  c.right = glm::normalize(glm::cross(c.forward, f.up));
  c.up = glm::cross(c.right, c.forward);
  c.focal = 0.5 * std::min(sw, sh) / std::tan(half_fov);
  c.cx = 0.5 * sw;
  c.cy = 0.5 * sh;
  c.ref_depth = distance;
  return c;
}

// ---- Panel rasterizer ---------------------------------------------------------------------------

struct Sample {
  float iz;          // ref_depth / view depth; 0 where no triangle
  std::int32_t tri;  // -1 where no triangle
  float b1, b2;      // perspective-correct barycentric weights of corners 1 and 2
};

struct Shading {
  glm::vec3 light;  // unit, world
  glm::vec3 up;     // unit, world
  float key, sky, ground;
  float cos_crease;
};

class PanelRenderer {
 public:
  PanelRenderer(const ContactSheetOptions& o, const Shading& shading)
      : o_(o),
        shading_(shading),
        ss_(o.supersample),
        sw_(o.panel_width * o.supersample),
        sh_(o.panel_height * o.supersample) {}

  // Renders `panel` into image's `rect` (panel_width x panel_height pixels).
  void render(const SheetPanel& panel, const Camera& camera, Image& image, const PixelRect& rect) {
    const std::size_t n = static_cast<std::size_t>(sw_) * sh_;
    samples_.assign(n, Sample{0.0f, -1, 0.0f, 0.0f});
    if (!panel.triangles.empty()) {
      cornerNormals(panel, camera);
      project(panel, camera);
      for (std::size_t t = 0; t < panel.triangles.size(); ++t)
        rasterize(panel, t);
    }
    resolve(panel, image, rect);
  }

 private:
  void cornerNormals(const SheetPanel& p, const Camera& camera) {
    const std::size_t nt = p.triangles.size();
    const std::size_t nv = p.positions.size();
    face_.resize(nt);
    facing_.resize(nt);
    for (std::size_t t = 0; t < nt; ++t) {
      const glm::dvec3 a(p.positions[p.triangles[t][0]]);
      const glm::dvec3 b(p.positions[p.triangles[t][1]]);
      const glm::dvec3 c(p.positions[p.triangles[t][2]]);
      face_[t] = glm::cross(b - a, c - a);  // length: twice the area
      facing_[t] = glm::dot(face_[t], camera.eye - a) >= 0.0 ? 1.0f : -1.0f;
    }
    // Vertex -> incident triangles (CSR), in triangle order.
    offsets_.assign(nv + 1, 0);
    for (const glm::uvec3& tri : p.triangles) {
      for (int k = 0; k < 3; ++k)
        ++offsets_[tri[k] + 1];
    }
    for (std::size_t v = 0; v < nv; ++v)
      offsets_[v + 1] += offsets_[v];
    incident_.resize(nt * 3);
    cursor_.assign(offsets_.begin(), offsets_.end() - 1);
    for (std::size_t t = 0; t < nt; ++t) {
      for (int k = 0; k < 3; ++k)
        incident_[cursor_[p.triangles[t][k]]++] = static_cast<int>(t);
    }
    corner_.resize(nt * 3);
    const double cos_crease = shading_.cos_crease;
    for (std::size_t t = 0; t < nt; ++t) {
      const double len_t = glm::length(face_[t]);
      const glm::dvec3 unit_t = len_t > 0.0 ? face_[t] / len_t : glm::dvec3(0.0);
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = p.triangles[t][k];
        glm::dvec3 sum = face_[t];
        const std::size_t degree = offsets_[v + 1] - offsets_[v];
        if (len_t > 0.0 && degree <= kMaxSmoothDegree) {
          sum = glm::dvec3(0.0);
          for (std::size_t i = offsets_[v]; i < offsets_[v + 1]; ++i) {
            const glm::dvec3& g = face_[incident_[i]];
            const double len_g = glm::length(g);
            // The corner's own triangle always passes (dot = len_g); degenerate ones add nothing.
            if (len_g > 0.0 && glm::dot(unit_t, g) >= cos_crease * len_g - 1e-12 * len_g) sum += g;
          }
        }
        const double len = glm::length(sum);
        corner_[t * 3 + k] = len > 0.0 ? glm::vec3(sum / len) : glm::vec3(0.0f);
      }
    }
  }

  void project(const SheetPanel& p, const Camera& c) {
    const std::size_t nv = p.positions.size();
    screen_.resize(nv);
    iz_.resize(nv);
    valid_.resize(nv);
    const double limit = 4.0 * std::max(sw_, sh_) * kSubpixel;
    for (std::size_t v = 0; v < nv; ++v) {
      const glm::dvec3 d = glm::dvec3(p.positions[v]) - c.eye;
      const double w = glm::dot(d, c.forward);
      const double sx = c.cx + glm::dot(d, c.right) / w * c.focal;
      const double sy = c.cy - glm::dot(d, c.up) / w * c.focal;
      const double fx = sx * kSubpixel;
      const double fy = sy * kSubpixel;
      // The fitted sphere keeps every used vertex in front of the camera and inside the view.
      valid_[v] = w > 1e-9 * c.ref_depth && std::abs(fx) < limit && std::abs(fy) < limit;
      screen_[v] = valid_[v] ? glm::i64vec2(std::llround(fx), std::llround(fy)) : glm::i64vec2(0);
      iz_[v] = valid_[v] ? static_cast<float>(c.ref_depth / w) : 0.0f;
    }
  }

  static std::int64_t edge(const glm::i64vec2& a, const glm::i64vec2& b, const glm::i64vec2& p) {
    return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
  }
  // Top-left rule for triangles with edge(a, b, c) > 0 (clockwise on screen, y down): a sample on
  // an edge belongs to the triangle only if the edge is a top edge or a left edge.
  static std::int64_t bias(const glm::i64vec2& a, const glm::i64vec2& b) {
    const std::int64_t dy = b.y - a.y;
    const std::int64_t dx = b.x - a.x;
    return (dy < 0 || (dy == 0 && dx > 0)) ? 0 : -1;
  }
  static std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
    return a >= 0 ? a / b : -((-a + b - 1) / b);
  }

  void rasterize(const SheetPanel& p, std::size_t t) {
    std::array<std::uint32_t, 3> idx{p.triangles[t][0], p.triangles[t][1], p.triangles[t][2]};
    std::array<int, 3> corner{0, 1, 2};
    for (std::uint32_t v : idx) {
      if (!valid_[v]) return;
    }
    std::int64_t area = edge(screen_[idx[0]], screen_[idx[1]], screen_[idx[2]]);
    if (area == 0) return;
    if (area < 0) {
      std::swap(idx[1], idx[2]);
      std::swap(corner[1], corner[2]);
      area = -area;
    }
    const glm::i64vec2 a = screen_[idx[0]];
    const glm::i64vec2 b = screen_[idx[1]];
    const glm::i64vec2 c = screen_[idx[2]];
    const std::array<float, 3> iz{iz_[idx[0]], iz_[idx[1]], iz_[idx[2]]};
    // Samples x whose centre x * kSubpixel + kSubpixel / 2 lies in [min, max].
    const std::int64_t half = kSubpixel / 2;
    const std::int64_t x0 = std::max<std::int64_t>(
        0, floorDiv(std::min({a.x, b.x, c.x}) - half + kSubpixel - 1, kSubpixel));
    const std::int64_t x1 =
        std::min<std::int64_t>(sw_ - 1, floorDiv(std::max({a.x, b.x, c.x}) - half, kSubpixel));
    const std::int64_t y0 = std::max<std::int64_t>(
        0, floorDiv(std::min({a.y, b.y, c.y}) - half + kSubpixel - 1, kSubpixel));
    const std::int64_t y1 =
        std::min<std::int64_t>(sh_ - 1, floorDiv(std::max({a.y, b.y, c.y}) - half, kSubpixel));
    if (x0 > x1 || y0 > y1) return;
    // Edge k is opposite corner k; its function is corner k's unnormalized barycentric weight.
    const std::array<glm::i64vec2, 3> from{b, c, a};
    const std::array<glm::i64vec2, 3> to{c, a, b};
    std::array<std::int64_t, 3> row{};
    std::array<std::int64_t, 3> bias_k{};
    std::array<std::int64_t, 3> step_x{};
    std::array<std::int64_t, 3> step_y{};
    const glm::i64vec2 start(x0 * kSubpixel + half, y0 * kSubpixel + half);
    for (int k = 0; k < 3; ++k) {
      bias_k[k] = bias(from[k], to[k]);
      row[k] = edge(from[k], to[k], start) + bias_k[k];
      step_x[k] = -(to[k].y - from[k].y) * kSubpixel;
      step_y[k] = (to[k].x - from[k].x) * kSubpixel;
    }
    // Weight k at a sample is (e[k] - bias_k[k]) / area (the bias only decides ties on edges);
    // scaled by the corner's inverse depth, the weights sum to the sample's inverse depth.
    const float inv_area = 1.0f / static_cast<float>(area);
    const std::array<float, 3> scale{iz[0] * inv_area, iz[1] * inv_area, iz[2] * inv_area};
    const std::int32_t tri = static_cast<std::int32_t>(t);
    for (std::int64_t y = y0; y <= y1; ++y) {
      std::int64_t e0 = row[0];
      std::int64_t e1 = row[1];
      std::int64_t e2 = row[2];
      Sample* out = &samples_[static_cast<std::size_t>(y) * sw_];
      for (std::int64_t x = x0; x <= x1; ++x) {
        if ((e0 | e1 | e2) >= 0) {
          const std::array<float, 3> w{static_cast<float>(e0 - bias_k[0]) * scale[0],
                                       static_cast<float>(e1 - bias_k[1]) * scale[1],
                                       static_cast<float>(e2 - bias_k[2]) * scale[2]};
          const float z = w[0] + w[1] + w[2];
          Sample& s = out[x];
          if (z > s.iz) {
            std::array<float, 3> bary{};
            const float inv_z = 1.0f / z;
            for (int k = 0; k < 3; ++k) {
              bary[corner[k]] = w[k] * inv_z;
            }
            s = Sample{z, tri, bary[1], bary[2]};
          }
        }
        e0 += step_x[0];
        e1 += step_x[1];
        e2 += step_x[2];
      }
      for (int k = 0; k < 3; ++k)
        row[k] += step_y[k];
    }
  }

  glm::vec3 sampleNormal(const Sample& s) const {
    const std::size_t t = static_cast<std::size_t>(s.tri);
    const float b0 = 1.0f - s.b1 - s.b2;
    glm::vec3 n = b0 * corner_[t * 3] + s.b1 * corner_[t * 3 + 1] + s.b2 * corner_[t * 3 + 2];
    float len = glm::length(n);
    if (!(len > 1e-6f)) {
      n = glm::vec3(face_[t]);
      len = glm::length(n);
    }
    if (!(len > 0.0f) || !std::isfinite(len)) return {0.0f, 0.0f, 0.0f};
    return n * (facing_[t] / len);
  }

  glm::vec3 shade(const SheetPanel& p, const Sample& s, const glm::vec3& n) const {
    const std::size_t t = static_cast<std::size_t>(s.tri);
    const glm::vec3 albedo =
        glm::clamp(p.triangle_colors.empty() ? p.color : p.triangle_colors[t], 0.0f, 1.0f);
    const float lambert = std::max(0.0f, glm::dot(n, shading_.light));
    const float h = 0.5f * (1.0f + glm::dot(n, shading_.up));
    const float light =
        shading_.key * lambert + shading_.ground + (shading_.sky - shading_.ground) * h;
    return glm::clamp(albedo * light, 0.0f, 1.0f);
  }

  // Outline opacity of sample (x, y): 1 on silhouettes and depth jumps, kCreaseStrength on
  // creases, else 0.
  float edgeStrength(int x, int y) const {
    const std::size_t i = static_cast<std::size_t>(y) * sw_ + x;
    const Sample& s = samples_[i];
    const bool geom = s.tri >= 0;
    const int dx[4] = {-1, 1, 0, 0};
    const int dy[4] = {0, 0, -1, 1};
    if (o_.outlines) {
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k];
        const int ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= sw_ || ny >= sh_) continue;
        if ((samples_[static_cast<std::size_t>(ny) * sw_ + nx].tri >= 0) != geom) return 1.0f;
      }
      if (geom) {
        // Second difference of inverse depth along x and along y.
        for (int axis = 0; axis < 2; ++axis) {
          const int ax = axis == 0 ? 1 : 0;
          const int ay = axis == 0 ? 0 : 1;
          if (x - ax < 0 || y - ay < 0 || x + ax >= sw_ || y + ay >= sh_) continue;
          const Sample& l = samples_[static_cast<std::size_t>(y - ay) * sw_ + (x - ax)];
          const Sample& r = samples_[static_cast<std::size_t>(y + ay) * sw_ + (x + ax)];
          if (l.tri < 0 || r.tri < 0) continue;
          if (std::abs(l.iz + r.iz - 2.0f * s.iz) > kDepthJump * s.iz) return 1.0f;
        }
      }
    }
    if (o_.crease_lines && geom) {
      const glm::vec3& n = normals_[i];
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k];
        const int ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= sw_ || ny >= sh_) continue;
        const std::size_t j = static_cast<std::size_t>(ny) * sw_ + nx;
        if (samples_[j].tri < 0) continue;
        if (glm::dot(n, normals_[j]) < shading_.cos_crease - 1e-4f) return kCreaseStrength;
      }
    }
    return 0.0f;
  }

  void resolve(const SheetPanel& p, Image& image, const PixelRect& rect) {
    const std::size_t n = samples_.size();
    normals_.resize(n);
    colors_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Sample& s = samples_[i];
      if (s.tri < 0) {
        normals_[i] = glm::vec3(0.0f);
        colors_[i] = kPanelBackground;
      } else {
        normals_[i] = sampleNormal(s);
        colors_[i] = shade(p, s, normals_[i]);
      }
    }
    const float inv = 1.0f / static_cast<float>(ss_ * ss_);
    for (int py = 0; py < o_.panel_height; ++py) {
      for (int px = 0; px < o_.panel_width; ++px) {
        glm::vec3 sum(0.0f);
        for (int j = 0; j < ss_; ++j) {
          for (int i = 0; i < ss_; ++i) {
            const int x = px * ss_ + i;
            const int y = py * ss_ + j;
            const glm::vec3& c = colors_[static_cast<std::size_t>(y) * sw_ + x];
            const float e = edgeStrength(x, y);
            sum += c + (kOutlineColor - c) * e;
          }
        }
        std::uint8_t* out =
            &image.rgb[(static_cast<std::size_t>(rect.y + py) * image.width + rect.x + px) * 3];
        for (int k = 0; k < 3; ++k) {
          out[k] =
              static_cast<std::uint8_t>(std::lround(std::clamp(sum[k] * inv, 0.0f, 1.0f) * 255));
        }
      }
    }
  }

  const ContactSheetOptions& o_;
  const Shading& shading_;
  int ss_, sw_, sh_;
  std::vector<Sample> samples_;
  std::vector<glm::vec3> normals_, colors_;
  std::vector<glm::dvec3> face_;
  std::vector<float> facing_;
  std::vector<std::size_t> offsets_, cursor_;
  std::vector<int> incident_;
  std::vector<glm::vec3> corner_;
  std::vector<glm::i64vec2> screen_;
  std::vector<float> iz_;
  std::vector<std::uint8_t> valid_;
};

void drawFrame(Image& image, const PixelRect& r) {
  fillRect(image, {r.x - 1, r.y - 1, r.width + 2, 1}, kFrameColor);
  fillRect(image, {r.x - 1, r.y + r.height, r.width + 2, 1}, kFrameColor);
  fillRect(image, {r.x - 1, r.y, 1, r.height}, kFrameColor);
  fillRect(image, {r.x + r.width, r.y, 1, r.height}, kFrameColor);
}

void drawCentredText(Image& image, const PixelRect& band, float top, float scale,
                     const std::string& text, const glm::vec3& color) {
  const std::string line = fitText(printable(text), scale, static_cast<float>(band.width - 4));
  if (line.empty()) return;
  // stb_easy_font's advance includes one unit of spacing after the last glyph.
  const float width = textWidth(line, scale) - scale;
  const float x = std::round(static_cast<float>(band.x) + 0.5f * (band.width - width));
  drawText(image, band, x, std::round(top), scale, line, color);
}

}  // namespace

int captionBandHeight(const ContactSheetOptions& options) {
  return static_cast<int>(std::ceil(12.0f * captionScale(options))) + 4;
}

int titleBandHeight(const ContactSheetOptions& options) {
  if (options.title.empty()) return 0;
  return static_cast<int>(std::ceil(12.0f * 1.5f * captionScale(options))) + kSheetGap;
}

Result<SheetLayout> contactSheetLayout(std::size_t panel_count,
                                       const ContactSheetOptions& options) {
  COAB_TRY(validateOptions(options));
  if (panel_count == 0) return invalid("no panel");
  if (panel_count > static_cast<std::size_t>(kMaxImageSide) * kMaxImageSide) {
    return invalid("too many panels");
  }
  SheetLayout l;
  std::int64_t columns = options.columns;
  if (columns == 0) {
    while (columns * columns < static_cast<std::int64_t>(panel_count))
      ++columns;
  }
  columns = std::min<std::int64_t>(columns, static_cast<std::int64_t>(panel_count));
  const std::int64_t rows = (static_cast<std::int64_t>(panel_count) + columns - 1) / columns;
  const std::int64_t caption = captionBandHeight(options);
  const std::int64_t title = titleBandHeight(options);
  const std::int64_t width = columns * (options.panel_width + kSheetGap) + kSheetGap;
  const std::int64_t height =
      title + kSheetGap + rows * (options.panel_height + caption + kSheetGap);
  if (width > kMaxImageSide || height > kMaxImageSide) {
    return invalid("image " + std::to_string(width) + " x " + std::to_string(height) + " is over " +
                   std::to_string(kMaxImageSide) + " x " + std::to_string(kMaxImageSide));
  }
  l.width = static_cast<int>(width);
  l.height = static_cast<int>(height);
  l.columns = static_cast<int>(columns);
  l.rows = static_cast<int>(rows);
  if (title > 0) l.title = {0, kSheetGap, l.width, static_cast<int>(title) - kSheetGap};
  l.panels.resize(panel_count);
  l.captions.resize(panel_count);
  for (std::size_t i = 0; i < panel_count; ++i) {
    const int r = static_cast<int>(i / static_cast<std::size_t>(columns));
    const int c = static_cast<int>(i % static_cast<std::size_t>(columns));
    const int x = kSheetGap + c * (options.panel_width + kSheetGap);
    const int y = static_cast<int>(title) + kSheetGap +
                  r * (options.panel_height + static_cast<int>(caption) + kSheetGap);
    l.panels[i] = {x, y, options.panel_width, options.panel_height};
    l.captions[i] = {x, y + options.panel_height, options.panel_width, static_cast<int>(caption)};
  }
  return l;
}

Result<Image> renderContactSheet(std::span<const SheetPanel> panels,
                                 const ContactSheetOptions& options) {
  Result<SheetLayout> layout_or = contactSheetLayout(panels.size(), options);
  if (!layout_or.ok()) return layout_or.error();
  const SheetLayout& layout = layout_or.value();
  for (std::size_t i = 0; i < panels.size(); ++i) {
    COAB_TRY(validatePanel(panels[i], i));
  }

  const int sw = options.panel_width * options.supersample;
  const int sh = options.panel_height * options.supersample;
  std::vector<Camera> cameras(panels.size());
  if (options.shared_framing) {
    std::vector<const SheetPanel*> all(panels.size());
    for (std::size_t i = 0; i < panels.size(); ++i) {
      all[i] = &panels[i];
    }
    const Camera shared = fitCamera(boundingSphere(all), options, sw, sh);
    std::fill(cameras.begin(), cameras.end(), shared);
  } else {
    for (std::size_t i = 0; i < panels.size(); ++i) {
      const SheetPanel* one = &panels[i];
      cameras[i] = fitCamera(boundingSphere({&one, 1}), options, sw, sh);
    }
  }
  const Frame frame = modelFrame(options);
  const glm::dvec3 key = glm::dvec3(options.key_light);
  Shading shading;
  shading.light =
      glm::vec3(glm::normalize(key.x * frame.right + key.y * frame.up + key.z * frame.front));
  shading.up = glm::vec3(frame.up);
  shading.key = options.key_intensity;
  shading.sky = options.sky_ambient;
  shading.ground = options.ground_ambient;
  shading.cos_crease =
      static_cast<float>(std::cos(glm::radians(static_cast<double>(options.crease_angle_degrees))));

  Image image;
  std::size_t threads = 0;
  try {
    image.width = layout.width;
    image.height = layout.height;
    image.rgb.assign(static_cast<std::size_t>(image.width) * image.height * 3, 255);
    fillRect(image, {0, 0, image.width, image.height}, kSheetBackground);

    threads = options.threads > 0 ? static_cast<std::size_t>(options.threads)
                                  : std::max(1u, std::thread::hardware_concurrency());
    const std::size_t per_thread =
        static_cast<std::size_t>(sw) * sh * (sizeof(Sample) + 2 * sizeof(glm::vec3));
    threads = std::min(
        {threads, panels.size(), std::max<std::size_t>(1, kThreadMemoryBudget / per_thread)});
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "contact sheet: out of memory");
  }

  std::atomic<std::size_t> next{0};
  std::atomic<bool> out_of_memory{false};
  const float scale = captionScale(options);
  auto worker = [&] {
    try {
      PanelRenderer renderer(options, shading);
      for (std::size_t i = next++; i < panels.size() && !out_of_memory; i = next++) {
        renderer.render(panels[i], cameras[i], image, layout.panels[i]);
        drawFrame(image, layout.panels[i]);
        drawCentredText(image, layout.captions[i], static_cast<float>(layout.captions[i].y) + 3.0f,
                        scale, panels[i].caption, kCaptionColor);
      }
    } catch (const std::bad_alloc&) {
      out_of_memory = true;
    }
  };
  if (threads <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    try {
      pool.reserve(threads);
      for (std::size_t k = 0; k < threads; ++k) {
        pool.emplace_back(worker);
      }
    } catch (const std::exception&) {  // std::system_error: no more threads
      // Fewer threads than asked: the ones started (or this one) finish the work.
      if (pool.empty()) worker();
    }
    for (std::thread& th : pool)
      th.join();
  }
  if (out_of_memory) return makeError(ErrorCode::kLimitExceeded, "contact sheet: out of memory");
  if (!options.title.empty()) {
    drawCentredText(image, layout.title, static_cast<float>(layout.title.y), 1.5f * scale,
                    options.title, kTitleColor);
  }
  return image;
}

Result<std::string> encodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    return makeError(ErrorCode::kInvalidArgument,
                     "png: image is empty or its pixel count does not match its size");
  }
  if (image.width > (std::numeric_limits<int>::max() / 3)) {
    return makeError(ErrorCode::kInvalidArgument, "png: image too wide");
  }
  struct Sink {
    std::string bytes;
    bool failed = false;
  } sink;
  // Called from C: must not throw.
  auto append = [](void* context, void* data, int size) {
    Sink* out = static_cast<Sink*>(context);
    if (out->failed || size < 0) return;
    try {
      out->bytes.append(static_cast<const char*>(data), static_cast<std::size_t>(size));
    } catch (...) {
      out->failed = true;
    }
  };
  if (stbi_write_png_to_func(append, &sink, image.width, image.height, 3, image.rgb.data(),
                             image.width * 3) == 0) {
    return makeError(ErrorCode::kInternal, "png: the encoder failed");
  }
  if (sink.failed) return makeError(ErrorCode::kLimitExceeded, "png: out of memory");
  return std::move(sink.bytes);
}

Status writePng(const std::filesystem::path& path, const Image& image) {
  Result<std::string> bytes = encodePng(image);
  if (!bytes.ok()) return bytes.error().withContext(path.string());
  return writeFileAtomic(path, bytes.value());
}

}  // namespace coab::render
