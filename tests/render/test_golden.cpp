// Golden-image tests of the renderer (render/render_scene.h: marchCpu; render/shading.h:
// composeImage): small fixed implicit scenes, rendered at 96 x 72 in both styles, compared with
// committed PNGs in tests/data/golden/<name>.png. A change to the marcher, the lighting or the
// styles that moves more than a few pixels fails here; a person then looks at the images and, if
// the change is intended, refreshes them with scripts/update_golden.sh.
//
// Comparison: a pixel matches when each of its channels is within kChannelTolerance of the
// golden one; the test passes when at least kMinMatchingFraction of the pixels match. Not exact:
// the march runs in float32 with libm calls and compiler-dependent contraction (FMA), so another
// CPU or compiler may move a silhouette, shadow or hatching edge by one pixel, or a shade by a
// level or two; a real change of the renderer moves far more than 0.5% of the pixels.
//
// On failure, <name>.actual.png (the rendering) and <name>.diff.png (|actual - golden| per
// channel, times kDiffGain) are written to ::testing::TempDir() and their paths printed. With
// COAB_UPDATE_GOLDEN=1 in the environment the renderings are written over the goldens instead.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>
#include <glm/mat3x3.hpp>

#include <stb/stb_image.h>

#include "coab/render/camera.h"
#include "coab/render/contact_sheet.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"
#include "render/raymarch_test_support.h"

namespace coab::render {
namespace {

using implicit::Element;
using implicit::Frame;
using implicit::Primitive;
using implicit::Scene;
using implicit::Sign;
using implicit::Spectrum;
using testing::instanceOf;
using testing::rotationAbout;

constexpr int kWidth = 96;
constexpr int kHeight = 72;
constexpr int kChannelTolerance = 8;            // levels of 255, per channel
constexpr double kMinMatchingFraction = 0.995;  // of the pixels
constexpr int kDiffGain = 4;

const std::filesystem::path kGoldenDir = std::filesystem::path(COAB_TEST_DATA_DIR) / "golden";

bool updateRequested() {
  const char* v = std::getenv("COAB_UPDATE_GOLDEN");
  return v != nullptr && std::strcmp(v, "1") == 0;
}

Element elementOf(const Primitive& p, Sign sign = Sign::kPositive) {
  Element e = implicit::testing::elementOf(p);
  e.sign = sign;
  return e;
}

// Local z along world +y (a frame whose axes are world x, -z, y: right-handed).
Frame upright(const glm::dvec3& origin) {
  Frame f;
  f.origin = origin;
  f.axes =
      glm::dmat3(glm::dvec3(1.0, 0.0, 0.0), glm::dvec3(0.0, 0.0, -1.0), glm::dvec3(0.0, 1.0, 0.0));
  return f;
}

Frame at(const glm::dvec3& origin) {
  Frame f;
  f.origin = origin;
  return f;
}

// A one-level spectrum of the given elements, in the frame [-0.5, 0.5]^3.
Spectrum spectrumOf(std::initializer_list<Element> elements) {
  Spectrum s;
  s.source = "golden";
  s.bbox.min = glm::dvec3(-0.5);
  s.bbox.max = glm::dvec3(0.5);
  s.levels.resize(1);
  s.levels[0].elements.assign(elements.begin(), elements.end());
  return s;
}

// A slab with a round hole through it (a negative cylinder along y) and a cylinder standing on
// it beside the hole: subtraction, a lateral surface and planar faces in one view.
Scene boxWithHole() {
  Scene scene;
  scene.spectra.push_back(spectrumOf({
      elementOf(Primitive::box(at(glm::dvec3(0.0, -0.1, 0.0)), glm::dvec3(0.4, 0.1, 0.3))),
      elementOf(Primitive::cylinder(upright(glm::dvec3(-0.15, -0.1, 0.0)), 0.12, 0.2),
                Sign::kNegative),
      elementOf(Primitive::cylinder(upright(glm::dvec3(0.22, 0.15, 0.0)), 0.1, 0.15)),
  }));
  scene.instances.push_back(instanceOf(0));
  return scene;
}

// A mirrored pair of tilted boxes (one element and its image in the plane x = 0) on a base
// plate, as two instances of one spectrum, the second turned 90 degrees and moved aside: the
// mirror, instance transforms and the BVH over more than one instance.
Scene mirroredPair() {
  Frame tilted;
  tilted.origin = glm::dvec3(0.2, 0.1, 0.0);
  tilted.axes = rotationAbout(glm::dvec3(0.0, 0.0, 1.0), 25.0);
  Element arm = elementOf(Primitive::box(tilted, glm::dvec3(0.06, 0.25, 0.1)));
  arm.mirrored = true;
  arm.mirror.normal = glm::dvec3(1.0, 0.0, 0.0);
  arm.mirror.offset = 0.0;
  Scene scene;
  scene.spectra.push_back(spectrumOf({
      elementOf(Primitive::box(at(glm::dvec3(0.0, -0.2, 0.0)), glm::dvec3(0.45, 0.05, 0.2))),
      arm,
  }));
  scene.instances.push_back(instanceOf(0));
  scene.instances.push_back(instanceOf(0, 0.7, rotationAbout(glm::dvec3(0.0, 1.0, 0.0), 90.0),
                                       glm::dvec3(0.0, -0.05, -0.8)));
  return scene;
}

// The scene marched with shadows and ambient occlusion on (the defaults), framed by frameBounds
// (the camera is returned in `camera`).
RenderBuffers render(const Scene& scene, Camera* camera_out) {
  Result<RenderScene> rs = buildRenderScene(scene, LevelChoice{});
  EXPECT_TRUE(rs.ok()) << (rs.ok() ? "" : rs.error().message);
  if (!rs.ok()) return {};
  MarchOptions o;
  o.width = kWidth;
  o.height = kHeight;
  o.threads = 2;
  const Camera camera = frameBounds(rs.value().bounds, double(kWidth) / kHeight);
  *camera_out = camera;
  Result<RenderBuffers> b = marchCpu(rs.value(), camera, o);
  EXPECT_TRUE(b.ok()) << (b.ok() ? "" : b.error().message);
  return b.ok() ? std::move(b).value() : RenderBuffers{};
}

// Writes `image` (when it is not empty) to TempDir()/<file> and returns the path.
std::string writeTemp(const std::string& file, const Image& image) {
  const std::filesystem::path path = std::filesystem::path(::testing::TempDir()) / file;
  const Status s = writePng(path, image);
  if (!s.ok()) return "(not written: " + s.error().message + ")";
  return path.string();
}

void checkGolden(const std::string& name, const Scene& scene, Style style) {
  Camera camera;
  const RenderBuffers buffers = render(scene, &camera);
  ASSERT_EQ(buffers.width, kWidth);
  Result<Image> composed = composeImage(buffers, style, {}, &camera);
  ASSERT_TRUE(composed.ok()) << composed.error().message;
  const Image& actual = composed.value();
  const std::filesystem::path golden = kGoldenDir / (name + ".png");

  if (updateRequested()) {
    std::error_code ec;
    std::filesystem::create_directories(kGoldenDir, ec);
    const Status s = writePng(golden, actual);
    ASSERT_TRUE(s.ok()) << s.error().message;
    std::printf("[golden] COAB_UPDATE_GOLDEN=1: wrote %s\n", golden.string().c_str());
    SUCCEED();
    return;
  }

  int w = 0, h = 0, channels = 0;
  stbi_uc* decoded = stbi_load(golden.string().c_str(), &w, &h, &channels, 3);
  if (decoded == nullptr) {
    ADD_FAILURE() << "cannot read golden " << golden << " (" << stbi_failure_reason()
                  << "); actual: " << writeTemp(name + ".actual.png", actual)
                  << "; create it with scripts/update_golden.sh";
    return;
  }
  Image expected;
  expected.width = w;
  expected.height = h;
  expected.rgb.assign(decoded, decoded + std::size_t(w) * std::size_t(h) * 3);
  stbi_image_free(decoded);
  if (w != actual.width || h != actual.height) {
    ADD_FAILURE() << golden << " is " << w << " x " << h << ", the rendering " << actual.width
                  << " x " << actual.height
                  << "; actual: " << writeTemp(name + ".actual.png", actual);
    return;
  }

  Image diff = expected;
  int matching = 0, worst = 0;
  const int pixels = w * h;
  for (int p = 0; p < pixels; ++p) {
    int pixel_worst = 0;
    for (int c = 0; c < 3; ++c) {
      const std::size_t i = std::size_t(p) * 3 + std::size_t(c);
      const int d = std::abs(int(actual.rgb[i]) - int(expected.rgb[i]));
      pixel_worst = std::max(pixel_worst, d);
      diff.rgb[i] = static_cast<std::uint8_t>(std::min(255, d * kDiffGain));
    }
    if (pixel_worst <= kChannelTolerance) ++matching;
    worst = std::max(worst, pixel_worst);
  }
  const double fraction = double(matching) / pixels;
  if (fraction < kMinMatchingFraction) {
    ADD_FAILURE() << name << ": " << (pixels - matching) << " of " << pixels
                  << " pixels differ by more than " << kChannelTolerance << " levels (worst "
                  << worst << "; at most "
                  << std::round((1.0 - kMinMatchingFraction) * 1000.0) / 10.0
                  << "% may)\n  golden: " << golden
                  << "\n  actual: " << writeTemp(name + ".actual.png", actual)
                  << "\n  diff:   " << writeTemp(name + ".diff.png", diff)
                  << "\n  if the change is intended, review the images and run "
                     "scripts/update_golden.sh";
  }
}

// Expected values: the committed goldens, each looked at by a person when it was made (the slab
// shows its hole and the standing cylinder with shadows; the pen images show outlines, creases
// and hatching of the same views). Any renderer change visible in them fails these tests.
TEST(Golden, BoxWithHoleShaded) {
  checkGolden("box_with_hole_shaded", boxWithHole(), Style::kShaded);
}
TEST(Golden, BoxWithHolePen) {
  checkGolden("box_with_hole_pen", boxWithHole(), Style::kPen);
}
TEST(Golden, MirroredPairShaded) {
  checkGolden("mirrored_pair_shaded", mirroredPair(), Style::kShaded);
}
TEST(Golden, MirroredPairPen) {
  checkGolden("mirrored_pair_pen", mirroredPair(), Style::kPen);
}

}  // namespace
}  // namespace coab::render
