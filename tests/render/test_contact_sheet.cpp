// Tests of the CPU contact sheet renderer (engine/render/src/contact_sheet.cpp): layout, coverage
// and projection of hand-made squares, the depth test, shading terms, framing, errors, PNG.
//
// Most cases look straight at the front (azimuth 0, elevation 0) so that positions on screen follow
// from the documented camera fit by hand: a model whose bounding sphere (around the AABB centre,
// through the farthest vertex) has radius r is seen from distance d = kFitMargin r / sin(fov / 2),
// so a point at offset x from the centre in the plane through the centre lands at
// x / d / tan(fov / 2) = x cos(fov / 2) / (kFitMargin r) half-panels from the panel's centre.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <stb/stb_image.h>

#include "coab/core/file_io.h"
#include "coab/render/contact_sheet.h"

namespace coab::render {
namespace {

namespace fs = std::filesystem;

struct Rgb {
  int r, g, b;
};

Rgb pixel(const Image& im, int x, int y) {
  const std::size_t i = (static_cast<std::size_t>(y) * im.width + x) * 3;
  return {im.rgb[i], im.rgb[i + 1], im.rgb[i + 2]};
}

bool near(const Rgb& a, const Rgb& b, int tol = 1) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

std::string str(const Rgb& c) {
  return "(" + std::to_string(c.r) + ", " + std::to_string(c.g) + ", " + std::to_string(c.b) + ")";
}

Rgb toRgb(const glm::vec3& c) {
  return {static_cast<int>(std::lround(c.x * 255)), static_cast<int>(std::lround(c.y * 255)),
          static_cast<int>(std::lround(c.z * 255))};
}

const Rgb kPanelBg{kPanelBackgroundGrey, kPanelBackgroundGrey, kPanelBackgroundGrey};
const Rgb kSheetBg{kSheetBackgroundGrey, kSheetBackgroundGrey, kSheetBackgroundGrey};

// An axis-aligned square in the plane z = `z`, [cx - h, cx + h] x [cy - h, cy + h], two triangles
// wound counter-clockwise seen from +z (or clockwise when `flip`).
void addSquare(SheetPanel& p, float cx, float cy, float h, float z, bool flip = false) {
  const auto base = static_cast<unsigned>(p.positions.size());
  p.positions.push_back({cx - h, cy - h, z});
  p.positions.push_back({cx + h, cy - h, z});
  p.positions.push_back({cx + h, cy + h, z});
  p.positions.push_back({cx - h, cy + h, z});
  if (flip) {
    p.triangles.push_back({base, base + 2, base + 1});
    p.triangles.push_back({base, base + 3, base + 2});
  } else {
    p.triangles.push_back({base, base + 1, base + 2});
    p.triangles.push_back({base, base + 2, base + 3});
  }
}

ContactSheetOptions frontView(int size) {
  ContactSheetOptions o;
  o.panel_width = size;
  o.panel_height = size;
  o.azimuth_degrees = 0.0f;
  o.elevation_degrees = 0.0f;
  o.threads = 1;
  return o;
}

// The documented shading of a unit normal n: albedo * (key max(0, n.L) + mix(ground, sky,
// (1 + n.up) / 2)), with the options' frame equal to the world axes (up +Y, front +Z, right +X).
glm::vec3 shaded(const ContactSheetOptions& o, const glm::vec3& albedo, const glm::vec3& n) {
  const glm::vec3 l = glm::normalize(o.key_light);  // (right, up, front) = (x, y, z) here
  const float h = 0.5f * (1.0f + n.y);
  const float light = o.key_intensity * std::max(0.0f, glm::dot(n, l)) + o.ground_ambient +
                      (o.sky_ambient - o.ground_ambient) * h;
  return glm::clamp(albedo * light, 0.0f, 1.0f);
}

Image render(const std::vector<SheetPanel>& panels, const ContactSheetOptions& o) {
  Result<Image> r = renderContactSheet(panels, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : Image{};
}

// Pixels of row y within [x0, x1) of the panel that are not the panel background.
int coveredInRow(const Image& im, int y, int x0, int x1) {
  int n = 0;
  for (int x = x0; x < x1; ++x)
    n += near(pixel(im, x, y), kPanelBg, 0) ? 0 : 1;
  return n;
}

TEST(ContactSheetLayout, SizeFollowsTheDocumentedFormula) {
  // 5 panels of 256 x 256: ceil(sqrt(5)) = 3 columns, 2 rows. Caption scale
  // clamp(floor(256 / 80) / 2, 1, 3) = 1.5, band ceil(12 * 1.5) + 4 = 22; so
  // width 3 * (256 + 8) + 8 = 800 and height 8 + 2 * (256 + 22 + 8) = 580.
  ContactSheetOptions o;
  Result<SheetLayout> l = contactSheetLayout(5, o);
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->columns, 3);
  EXPECT_EQ(l->rows, 2);
  EXPECT_EQ(l->width, 800);
  EXPECT_EQ(l->height, 580);
  EXPECT_EQ(captionBandHeight(o), 22);
  // Panel 4 is row 1, column 1: x = 8 + 264, y = 8 + 286.
  EXPECT_EQ(l->panels[4].x, 272);
  EXPECT_EQ(l->panels[4].y, 294);
  EXPECT_EQ(l->captions[4].y, 294 + 256);
  // A title adds ceil(12 * 1.5 * 1.5) + 8 = 35 rows on top.
  o.title = "spectrum";
  l = contactSheetLayout(5, o);
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->height, 615);
  EXPECT_EQ(l->panels[0].y, 35 + 8);
  // Two columns: 3 rows. More columns than panels: one row of as many columns as panels.
  o.title.clear();
  o.columns = 2;
  l = contactSheetLayout(5, o);
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->rows, 3);
  EXPECT_EQ(l->width, 2 * 264 + 8);
  o.columns = 9;
  l = contactSheetLayout(5, o);
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->columns, 5);
  EXPECT_EQ(l->rows, 1);
}

TEST(ContactSheet, RenderedImageHasTheLayoutSize) {
  // 4 empty panels of 40 x 48 in 3 columns: 2 rows; caption scale 1 (floor(40 / 80) / 2 = 0,
  // clamped to 1), band 12 + 4 = 16: width 3 * (40 + 8) + 8 = 152, height 8 + 2 * (48 + 16 + 8).
  std::vector<SheetPanel> panels(4);
  ContactSheetOptions o;
  o.panel_width = 40;
  o.panel_height = 48;
  o.columns = 3;
  const Image im = render(panels, o);
  EXPECT_EQ(im.width, 152);
  EXPECT_EQ(im.height, 8 + 2 * (48 + 16 + 8));
  EXPECT_EQ(im.rgb.size(), static_cast<std::size_t>(im.width) * im.height * 3);
}

TEST(ContactSheet, FrontFacingSquareFillsTheExpectedRegion) {
  // Square [-1, 1]^2 at z = 0 seen from the front: r = sqrt(2), so its edges land at
  // cos(15 deg) / (1.04 sqrt(2)) = 0.6567 half-panels from the centre: on a 128-pixel panel,
  // pixels 64 -+ 42.03, i.e. the square covers columns and rows [21.97, 106.03].
  for (bool flip : {false, true}) {  // two-sided: either winding shades the same
    SheetPanel p;
    addSquare(p, 0.0f, 0.0f, 1.0f, 0.0f, flip);
    const ContactSheetOptions o = frontView(128);
    const Image im = render({p}, o);
    const PixelRect r = contactSheetLayout(1, o)->panels[0];
    // The normal facing the camera is +z.
    const Rgb expected = toRgb(shaded(o, p.color, {0.0f, 0.0f, 1.0f}));
    EXPECT_TRUE(near(pixel(im, r.x + 64, r.y + 64), expected))
        << str(pixel(im, r.x + 64, r.y + 64)) << " vs " << str(expected);
    // Just inside each edge (2 pixels in, clear of the outline) the colour is the same; just
    // outside (3 pixels out) and at the corners of the panel it is the background.
    for (int d : {24, 104}) {
      EXPECT_TRUE(near(pixel(im, r.x + d, r.y + 64), expected)) << d;
      EXPECT_TRUE(near(pixel(im, r.x + 64, r.y + d), expected)) << d;
    }
    for (int d : {19, 109}) {
      EXPECT_TRUE(near(pixel(im, r.x + d, r.y + 64), kPanelBg, 0)) << d;
      EXPECT_TRUE(near(pixel(im, r.x + 64, r.y + d), kPanelBg, 0)) << d;
    }
    for (int c : {1, 126}) {
      EXPECT_TRUE(near(pixel(im, r.x + c, r.y + 1), kPanelBg, 0));
      EXPECT_TRUE(near(pixel(im, r.x + c, r.y + 126), kPanelBg, 0));
    }
    // The covered run of the middle row is 106.03 - 21.97 = 84 pixels, plus at most one pixel of
    // outline outside each edge.
    const int run = coveredInRow(im, r.y + 64, r.x, r.x + 128);
    EXPECT_GE(run, 83);
    EXPECT_LE(run, 86);
    // The outline along the square's left edge (pixels 21, 22) is darker than the face.
    const Rgb edge = pixel(im, r.x + 22, r.y + 64);
    EXPECT_LT(edge.r + edge.g + edge.b, expected.r + expected.g + expected.b - 30) << str(edge);
  }
}

TEST(ContactSheet, ImageIsNotMirrored) {
  // Front view with up +Y and front +Z: right is +X. A red square at +X must appear right of the
  // centre and a green one at +Y above it (rows run top to bottom).
  SheetPanel p;
  addSquare(p, 1.0f, 0.0f, 0.4f, 0.0f);
  addSquare(p, 0.0f, 1.0f, 0.4f, 0.0f);
  addSquare(p, -1.0f, -1.0f, 0.01f, 0.0f);  // makes the bounds symmetric about the origin
  p.triangle_colors = {{1, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}};
  const ContactSheetOptions o = frontView(128);
  const Image im = render({p}, o);
  const PixelRect r = contactSheetLayout(1, o)->panels[0];
  // Bounds [-1.01, 1.4]^2: centre 0.195; the squares' centres are 0.805 from it along one axis.
  const Rgb right = pixel(im, r.x + 100, r.y + 64 + 8);
  const Rgb top = pixel(im, r.x + 64 - 8, r.y + 28);
  EXPECT_GT(right.r, 100);
  EXPECT_LT(right.g, 20);
  EXPECT_GT(top.g, 100);
  EXPECT_LT(top.r, 20);
}

TEST(ContactSheet, NearerTriangleOccludesFartherOne) {
  // A red square [-1, 1]^2 at z = 0 and a green one [-0.5, 0.5]^2 at z = 0.5 (nearer the camera
  // on +z). Whatever the drawing order, the centre is green and a point covered only by the far
  // square is red; both face +z, so both have the same shading factor.
  for (bool near_first : {false, true}) {
    SheetPanel p;
    if (near_first) addSquare(p, 0.0f, 0.0f, 0.5f, 0.5f);
    addSquare(p, 0.0f, 0.0f, 1.0f, 0.0f);
    if (!near_first) addSquare(p, 0.0f, 0.0f, 0.5f, 0.5f);
    const glm::vec3 red{0.9f, 0.1f, 0.1f};
    const glm::vec3 green{0.1f, 0.9f, 0.1f};
    p.triangle_colors = near_first ? std::vector<glm::vec3>{green, green, red, red}
                                   : std::vector<glm::vec3>{red, red, green, green};
    const ContactSheetOptions o = frontView(128);
    const Image im = render({p}, o);
    const PixelRect r = contactSheetLayout(1, o)->panels[0];
    const glm::vec3 n{0.0f, 0.0f, 1.0f};
    const Rgb centre = pixel(im, r.x + 64, r.y + 64);
    EXPECT_TRUE(near(centre, toRgb(shaded(o, green, n)))) << str(centre);
    // Bounds [-1, 1]^2 x [0, 0.5]: centre z = 0.25, r = sqrt(2 + 0.25^2) = 1.436, d = 5.77; the
    // focal length is 64 / tan(15 deg) = 238.9 pixels. The far square's edge (depth d + 0.25) is
    // 238.9 / 6.02 = 39.7 pixels from the centre, the near one's (depth d - 0.25) 21.6: at 36
    // pixels left of the centre only the far square is seen.
    const Rgb side = pixel(im, r.x + 64 - 36, r.y + 64);
    EXPECT_TRUE(near(side, toRgb(shaded(o, red, n)))) << str(side);
    // Where the depth jumps, a dark outline: some pixel between the two is darker than both.
    int darkest = 3 * 255;
    for (int x = r.x + 64 - 34; x < r.x + 64 - 10; ++x) {
      const Rgb c = pixel(im, x, r.y + 64);
      darkest = std::min(darkest, c.r + c.g + c.b);
    }
    EXPECT_LT(darkest, 150);
  }
}

TEST(ContactSheet, TessellatedSquareHasNoCracks) {
  // A square cut into an 8 x 8 grid with the interior vertices moved in the plane (a fixed
  // pattern): shared edges at every slope. With integer edge functions and the top-left rule every
  // sample inside is covered exactly once, so no background sample (which would draw an outline)
  // appears inside: every interior pixel has the face colour. Coplanar triangles share one normal,
  // so no crease line either.
  SheetPanel p;
  constexpr int kN = 8;
  for (int j = 0; j <= kN; ++j) {
    for (int i = 0; i <= kN; ++i) {
      float x = -1.0f + 2.0f * i / kN;
      float y = -1.0f + 2.0f * j / kN;
      if (i > 0 && i < kN && j > 0 && j < kN) {
        x += 0.07f * std::sin(1.7f * i + 2.3f * j);
        y += 0.07f * std::cos(2.9f * i - 1.1f * j);
      }
      p.positions.push_back({x, y, 0.0f});
    }
  }
  for (unsigned j = 0; j < kN; ++j) {
    for (unsigned i = 0; i < kN; ++i) {
      const unsigned a = j * (kN + 1) + i;
      const unsigned b = a + 1;
      const unsigned c = a + kN + 1;
      const unsigned d = c + 1;
      p.triangles.push_back({a, b, d});
      p.triangles.push_back({a, d, c});
    }
  }
  const ContactSheetOptions o = frontView(128);
  const Image im = render({p}, o);
  const PixelRect r = contactSheetLayout(1, o)->panels[0];
  const Rgb expected = toRgb(shaded(o, p.color, {0.0f, 0.0f, 1.0f}));
  int wrong = 0;
  for (int y = 25; y < 103; ++y) {
    for (int x = 25; x < 103; ++x)
      wrong += near(pixel(im, r.x + x, r.y + y), expected) ? 0 : 1;
  }
  EXPECT_EQ(wrong, 0);
}

TEST(ContactSheet, HemisphereAndKeyLightTerms) {
  // Key light off, sky 1, ground 0: a normal perpendicular to up gets (1 + 0) / 2 of the albedo.
  SheetPanel p;
  addSquare(p, 0.0f, 0.0f, 1.0f, 0.0f);
  p.color = {1.0f, 0.5f, 0.2f};
  ContactSheetOptions o = frontView(64);
  o.key_intensity = 0.0f;
  o.sky_ambient = 1.0f;
  o.ground_ambient = 0.0f;
  const PixelRect r = contactSheetLayout(1, o)->panels[0];
  Image im = render({p}, o);
  EXPECT_TRUE(near(pixel(im, r.x + 32, r.y + 32), {128, 64, 26}))
      << str(pixel(im, r.x + 32, r.y + 32));
  // Only a key light along the front axis (toward the viewer): n.L = 1, the full albedo.
  o.sky_ambient = 0.0f;
  o.key_intensity = 1.0f;
  o.key_light = {0.0f, 0.0f, 3.0f};  // normalized internally
  im = render({p}, o);
  EXPECT_TRUE(near(pixel(im, r.x + 32, r.y + 32), {255, 128, 51}));
  // A key light from straight above grazes the face, one from behind is clamped to 0: black.
  for (const glm::vec3 light : {glm::vec3(0.0f, 1.0f, 0.0f), glm::vec3(0.0f, 0.0f, -1.0f)}) {
    o.key_light = light;
    im = render({p}, o);
    EXPECT_TRUE(near(pixel(im, r.x + 32, r.y + 32), {0, 0, 0}));
  }
}

TEST(ContactSheet, SmoothNormalsInterpolateAcrossTheFace) {
  // A roof: ridge x = 0 at height h = 0.3 over y in [-1, 1], eaves at x = -+1, z = 0. Each face's
  // normal is tilted atan(0.3) = 16.7 deg; the dihedral (33.4 deg) is under the 40 deg crease
  // angle, so the ridge vertices get the average normal +z and the eave vertices their face's
  // normal nR = (0.3, 0, 1) / 1.044. Each half is split along the diagonal from ridge vertex 0, so
  // the ridge normals are symmetric. Lit only by a key light along +x, a point at x on the right
  // half has brightness max(0, n.x) with n = normalize((1 - x) (0, 0, 1) + x nR); with flat
  // shading (crease angle 0) it is nR.x = 0.287 everywhere on the face.
  // Bounds [-1, 1]^2 x [0, 0.3]: centre z = 0.15, r = sqrt(2 + 0.15^2) = 1.422, d = 5.714; the
  // points at z = 0.15 (x = 0.5) are at depth d, where a pixel is d / 238.85 world units
  // (focal length 64 / tan(15 deg) = 238.85 pixels on a 128 panel).
  for (bool flip : {false, true}) {  // both windings: corner order survives the rasterizer's swap
    SheetPanel p;
    p.color = {1.0f, 1.0f, 1.0f};
    p.positions = {{0, -1, 0.3f}, {0, 1, 0.3f}, {1, -1, 0}, {1, 1, 0}, {-1, -1, 0}, {-1, 1, 0}};
    p.triangles = {{0, 2, 3}, {0, 3, 1}, {0, 5, 4}, {0, 1, 5}};
    if (flip) {
      for (glm::uvec3& t : p.triangles)
        std::swap(t.y, t.z);
    }
    ContactSheetOptions o = frontView(128);
    o.key_light = {1.0f, 0.0f, 0.0f};
    o.key_intensity = 1.0f;
    o.sky_ambient = 0.0f;
    o.ground_ambient = 0.0f;
    const PixelRect r = contactSheetLayout(1, o)->panels[0];
    const double d = 1.04 * std::sqrt(2.0 + 0.15 * 0.15) / std::sin(15.0 * M_PI / 180.0);
    const double focal = 64.0 / std::tan(15.0 * M_PI / 180.0);
    const glm::vec3 nr = glm::normalize(glm::vec3(0.3f, 0.0f, 1.0f));
    auto expected = [&](double x) {
      const glm::vec3 n = glm::normalize(static_cast<float>(1.0 - x) * glm::vec3(0, 0, 1) +
                                         static_cast<float>(x) * nr);
      return static_cast<int>(std::lround(255.0 * std::max(0.0f, n.x)));
    };
    // Pixel 85's centre is 21.5 pixels right of the centre: x = 21.5 d / focal = 0.514 (at depth
    // close to d); rows 64 -+ 21 lie in the two triangles of the right half (off the diagonal).
    const double x85 = 21.5 * d / focal;
    Image im = render({p}, o);
    for (int row : {64 - 21, 64 + 21}) {
      const Rgb c = pixel(im, r.x + 85, r.y + row);
      EXPECT_NEAR(c.r, expected(x85), 3) << flip << " " << row;
      // 1.5 pixels right of the ridge (depth about d - 0.15): x = 0.035, n.x = 0.01.
      EXPECT_LE(pixel(im, r.x + 65, r.y + row).r, 6);
      // The left half faces away from the light.
      EXPECT_EQ(pixel(im, r.x + 43, r.y + row).r, 0);
    }
    o.crease_angle_degrees = 0.0f;
    im = render({p}, o);
    for (int row : {64 - 21, 64 + 21}) {
      EXPECT_NEAR(pixel(im, r.x + 85, r.y + row).r, 73, 1) << flip << " " << row;  // 255 * 0.287
    }
  }
}

TEST(ContactSheet, UpAxisOptionMatchesRotatedModel) {
  // The same scene in a Z-up frame: (x, y, z) -> (x, -z, y), with up +Z and front -Y, is the
  // same view of the same shape, so the same image (all but a few edge samples, where rounding
  // differs in the order of the sums).
  SheetPanel yup;
  addSquare(yup, 0.0f, 0.0f, 1.0f, 0.0f);
  addSquare(yup, 0.3f, 0.2f, 0.4f, 0.6f);
  SheetPanel zup = yup;
  for (glm::vec3& v : zup.positions)
    v = {v.x, -v.z, v.y};
  ContactSheetOptions o;  // the default three-quarter view
  o.panel_width = o.panel_height = 96;
  o.threads = 1;
  const Image a = render({yup}, o);
  o.up = {0.0f, 0.0f, 1.0f};
  o.front = {0.0f, -1.0f, 0.0f};
  const Image b = render({zup}, o);
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  int differing = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i)
    differing += std::abs(a.rgb[i] - b.rgb[i]) > 2;
  EXPECT_LE(differing, 30);
  // And the view really is from above: the model differs from a view from below.
  o.elevation_degrees = -25.0f;
  const Image c = render({zup}, o);
  int changed = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i)
    changed += std::abs(a.rgb[i] - c.rgb[i]) > 2;
  EXPECT_GT(changed, 1000);
}

TEST(ContactSheet, SharedFramingKeepsTheScale) {
  // Squares of half-size 0.5 and 1: shared framing fits the union (r = sqrt(2)), so the small one
  // spans half as many pixels (0.6567 * 64 / 2 * 2 = 42 against 84 on a 128 panel); framed on
  // their own bounds, both span 84.
  std::vector<SheetPanel> panels(2);
  addSquare(panels[0], 0.0f, 0.0f, 0.5f, 0.0f);
  addSquare(panels[1], 0.0f, 0.0f, 1.0f, 0.0f);
  ContactSheetOptions o = frontView(128);
  const SheetLayout l = contactSheetLayout(2, o).value();
  Image im = render(panels, o);
  const int small_shared = coveredInRow(im, l.panels[0].y + 64, l.panels[0].x, l.panels[0].x + 128);
  const int big_shared = coveredInRow(im, l.panels[1].y + 64, l.panels[1].x, l.panels[1].x + 128);
  EXPECT_NEAR(small_shared, 43, 2);
  EXPECT_NEAR(big_shared, 85, 2);
  o.shared_framing = false;
  im = render(panels, o);
  EXPECT_NEAR(coveredInRow(im, l.panels[0].y + 64, l.panels[0].x, l.panels[0].x + 128), 85, 2);
}

TEST(ContactSheet, EmptyPanelIsBackgroundFrameAndCaption) {
  // Two panels without triangles: the panel area is all panel background, the frame is the frame
  // grey, and the caption band is sheet background except where a caption is written.
  std::vector<SheetPanel> panels(2);
  panels[1].caption = "level 3";
  panels[1].positions = {{0, 0, 0}, {1, 1, 1}};  // vertices without triangles: still empty
  ContactSheetOptions o = frontView(64);
  const SheetLayout l = contactSheetLayout(2, o).value();
  const Image im = render(panels, o);
  for (int i = 0; i < 2; ++i) {
    const PixelRect& r = l.panels[i];
    int not_bg = 0;
    for (int y = r.y; y < r.y + r.height; ++y) {
      for (int x = r.x; x < r.x + r.width; ++x)
        not_bg += near(pixel(im, x, y), kPanelBg, 0) ? 0 : 1;
    }
    EXPECT_EQ(not_bg, 0) << i;
    EXPECT_TRUE(near(pixel(im, r.x - 1, r.y + 10), {kFrameGrey, kFrameGrey, kFrameGrey}, 0));
    EXPECT_TRUE(near(pixel(im, r.x + r.width, r.y + 10), {kFrameGrey, kFrameGrey, kFrameGrey}, 0));
    const PixelRect& c = l.captions[i];
    int dark = 0;
    int other = 0;
    for (int y = c.y + 1; y < c.y + c.height; ++y) {  // below the frame's bottom line
      for (int x = c.x; x < c.x + c.width; ++x) {
        const Rgb p = pixel(im, x, y);
        if (p.r < 100) ++dark;
        if (!near(p, kSheetBg, 0)) ++other;
      }
    }
    if (i == 0) {
      EXPECT_EQ(other, 0);
    } else {
      EXPECT_GT(dark, 20);  // "level 3": several strokes of a near-black font
    }
  }
}

TEST(ContactSheet, LongCaptionStaysInItsBand) {
  // A caption far wider than the panel (and with bytes that are not printable ASCII) is cut to
  // fit: the gap columns beside the band stay sheet background.
  std::vector<SheetPanel> panels(2);
  panels[0].caption = std::string(200, 'W') + "\x01\xff";
  panels[1].caption = "\t\n\x80";
  ContactSheetOptions o = frontView(48);
  const SheetLayout l = contactSheetLayout(2, o).value();
  const Image im = render(panels, o);
  const PixelRect& c = l.captions[0];
  for (int y = c.y + 1; y < c.y + c.height; ++y) {
    for (int x = 0; x < c.x - 1; ++x)
      EXPECT_TRUE(near(pixel(im, x, y), kSheetBg, 0));
    for (int x = c.x + c.width + 1; x < l.captions[1].x - 1; ++x) {
      EXPECT_TRUE(near(pixel(im, x, y), kSheetBg, 0)) << x << "," << y;
    }
  }
}

TEST(ContactSheet, RejectsBadInput) {
  SheetPanel good;
  addSquare(good, 0.0f, 0.0f, 1.0f, 0.0f);
  auto code = [](const std::vector<SheetPanel>& panels, const ContactSheetOptions& o) {
    Result<Image> r = renderContactSheet(panels, o);
    return r.ok() ? std::string("ok") : std::string(errorCodeName(r.error().code));
  };
  const std::string bad = errorCodeName(ErrorCode::kInvalidArgument);
  const ContactSheetOptions o = frontView(32);
  EXPECT_EQ(code({good}, o), "ok");
  EXPECT_EQ(code({}, o), bad);  // no panel
  SheetPanel p = good;
  p.triangles.push_back({0, 1, 4});  // index 4 of 4 positions
  EXPECT_EQ(code({good, p}, o), bad);
  p = good;
  p.positions[2].y = std::nanf("");
  EXPECT_EQ(code({p}, o), bad);
  p.positions[2].y = INFINITY;
  EXPECT_EQ(code({p}, o), bad);
  p = good;
  p.triangle_colors = {{1, 0, 0}};  // one colour for two triangles
  EXPECT_EQ(code({p}, o), bad);
  p = good;
  p.color.x = std::nanf("");
  EXPECT_EQ(code({p}, o), bad);
  for (int size : {31, 4097}) {
    ContactSheetOptions q = o;
    q.panel_width = size;
    EXPECT_EQ(code({good}, q), bad) << size;
    q = o;
    q.panel_height = size;
    EXPECT_EQ(code({good}, q), bad) << size;
  }
  ContactSheetOptions q = o;
  q.columns = -1;
  EXPECT_EQ(code({good}, q), bad);
  q.columns = 1025;
  EXPECT_EQ(code({good}, q), bad);
  q = o;
  q.supersample = 5;
  EXPECT_EQ(code({good}, q), bad);
  q = o;
  q.up = q.front;
  EXPECT_EQ(code({good}, q), bad);
  q = o;
  q.elevation_degrees = 90.0f;
  EXPECT_EQ(code({good}, q), bad);
  q = o;
  q.key_light = {0.0f, 0.0f, 0.0f};
  EXPECT_EQ(code({good}, q), bad);
  // Five 4096-pixel panels in a row: 5 * 4104 + 8 = 20528 > 16384 pixels wide. Checked before
  // anything is allocated.
  q = o;
  q.panel_width = 4096;
  q.columns = 5;
  EXPECT_EQ(code(std::vector<SheetPanel>(5), q), bad);
}

TEST(ContactSheet, OutputDoesNotDependOnThreads) {
  // Each panel is rendered on its own into its own rectangle: the bytes are the same for any
  // number of threads and on every run.
  std::vector<SheetPanel> panels(5);
  for (int i = 0; i < 5; ++i) {
    addSquare(panels[i], 0.1f * i, 0.0f, 0.5f + 0.1f * i, 0.0f);
    addSquare(panels[i], 0.0f, 0.2f, 0.3f, 0.4f);
    panels[i].caption = "panel " + std::to_string(i);
  }
  ContactSheetOptions o;
  o.panel_width = o.panel_height = 64;
  o.title = "threads";
  o.threads = 1;
  const Image one = render(panels, o);
  o.threads = 3;
  const Image three = render(panels, o);
  const Image again = render(panels, o);
  EXPECT_EQ(one.rgb, three.rgb);
  EXPECT_EQ(three.rgb, again.rgb);
  Result<std::string> a = encodePng(one);
  Result<std::string> b = encodePng(three);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.value(), b.value());
}

class ContactSheetPng : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("coab_contact_sheet_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ContactSheetPng, RoundTripsThroughStbImage) {
  // PNG is lossless: decoding the file gives back every byte of the image.
  std::vector<SheetPanel> panels(2);
  addSquare(panels[0], 0.0f, 0.0f, 1.0f, 0.0f);
  panels[0].caption = "square";
  ContactSheetOptions o;
  o.panel_width = 48;
  o.panel_height = 40;
  const Image im = render(panels, o);
  const fs::path path = dir_ / "sheet.png";
  ASSERT_TRUE(writePng(path, im).ok());
  Result<std::string> bytes = readFile(path);
  ASSERT_TRUE(bytes.ok());
  int w = 0;
  int h = 0;
  int channels = 0;
  stbi_uc* decoded = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes->data()),
                                           static_cast<int>(bytes->size()), &w, &h, &channels, 3);
  ASSERT_NE(decoded, nullptr);
  EXPECT_EQ(w, im.width);
  EXPECT_EQ(h, im.height);
  EXPECT_EQ(channels, 3);
  const std::vector<std::uint8_t> back(decoded, decoded + static_cast<std::size_t>(w) * h * 3);
  stbi_image_free(decoded);
  EXPECT_EQ(back, im.rgb);
}

TEST_F(ContactSheetPng, Errors) {
  Image empty;
  Status s = writePng(dir_ / "empty.png", empty);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  Image wrong{2, 2, std::vector<std::uint8_t>(11)};  // 2 x 2 x 3 = 12 bytes expected
  EXPECT_FALSE(encodePng(wrong).ok());
  Image tiny{1, 1, {1, 2, 3}};
  const fs::path missing = dir_ / "no" / "such" / "dir" / "x.png";
  s = writePng(missing, tiny);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kIoError);
  EXPECT_NE(s.error().message.find(missing.string()), std::string::npos) << s.error().message;
  EXPECT_FALSE(fs::exists(missing));
}

}  // namespace
}  // namespace coab::render
