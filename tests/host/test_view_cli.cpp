// End-to-end tests of `coabstract view` (host/cmd_view.cpp, render/viewer.h) on a virtual X
// display (scripts/with_xvfb.sh) with lavapipe: scripted sessions whose screenshots (the
// swapchain images read back) must be the very images `coabstract render` writes for the same
// camera, levels and style; real key and mouse events through xdotool; the GPU backend under
// Vulkan validation; errors without a display and for bad options.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <stb/stb_image.h>
#include <nlohmann/json.hpp>

#include "host/cli_runner.h"
#include "host/example_scene.h"

namespace {

using coab::testing::CliRun;
using coab::testing::freshTempDir;
using coab::testing::readAll;
using coab::testing::runCli;

const std::filesystem::path kTests = std::filesystem::path(COAB_TEST_DATA_DIR) / "..";
const std::filesystem::path kWithXvfb = kTests / ".." / "scripts" / "with_xvfb.sh";

std::string q(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

// Runs coabstract on a fresh virtual display.
CliRun runOnDisplay(const std::string& args, bool merge_stderr = true) {
  return runCli(args, merge_stderr, q(kWithXvfb));
}

// The example scene (example_scene.h) unrotated, with two named views looking from opposite
// sides, as a scene JSON file.
std::filesystem::path writeScene(const std::filesystem::path& dir) {
  nlohmann::json scene = coab::testing::exampleScene({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  scene["version"] = 2;  // scenes with named views
  scene["views"] = {
      {{"name", "front"}, {"eye", {0.5, 1.5, 4.0}}, {"target", {0, 0, 0}}, {"fov_y_degrees", 45}},
      {{"name", "back"}, {"eye", {-0.5, 2.0, -4.0}}, {"target", {0, 0.2, 0}}}};
  const std::filesystem::path p = dir / "scene.json";
  std::ofstream(p) << scene.dump(1);
  return p;
}

struct Rgb {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

Rgb decode(const std::filesystem::path& png) {
  Rgb out;
  int channels = 0;
  stbi_uc* data = stbi_load(png.string().c_str(), &out.width, &out.height, &channels, 3);
  if (data == nullptr) return out;
  out.pixels.assign(data, data + static_cast<std::size_t>(out.width) * out.height * 3);
  stbi_image_free(data);
  return out;
}

class ViewCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = freshTempDir("coab_view_cli_", info->name());
    scene_ = writeScene(dir_);
  }
  // `render` of the scene at 160 x 120 with extra options, to dir_/name.
  std::filesystem::path render(const std::string& name, const std::string& options) {
    const auto out = dir_ / name;
    const CliRun r = runCli("render " + q(scene_) + " -o " + q(out) +
                            " --width 160 --height 120 --backend march-cpu " + options);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return out;
  }
  CliRun view(const std::string& options, const std::string& script) {
    return runOnDisplay("view " + q(scene_) + " --width 160 --height 120 --quiet " + options +
                        " --script \"" + script + "\"");
  }
  std::filesystem::path dir_;
  std::filesystem::path scene_;
};

// The window's first frame is the scene's first named view ("front"), at the scene's chosen
// levels, shaded: exactly what render writes by default. Then "view back", "level 1" (every
// instance at level 1) and "style pen" give render --view back --level 1 --style pen. Byte
// equality holds because both march with the CPU twin (deterministic), compose the same image,
// and the swapchain copy moves the bytes unchanged (an 8-bit UNORM image read back).
TEST_F(ViewCli, ScriptedScreenshotsAreTheRenderedImages) {
  const auto a = dir_ / "a.png", b = dir_ / "b.png";
  const CliRun r = view("--backend march-cpu", "screenshot " + a.string() +
                                                   "; view back; level 1; style pen; screenshot " +
                                                   b.string() + "; quit");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("view: ready: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("view: screenshot " + b.string() + " (160 x 120)"), std::string::npos)
      << r.output;
  const auto ra = render("ra.png", "");
  const auto rb = render("rb.png", "--view back --level 1 --style pen");
  EXPECT_EQ(readAll(a), readAll(ra)) << "first frame differs from render's image";
  EXPECT_EQ(readAll(b), readAll(rb)) << "scripted frame differs from render's image";
  EXPECT_NE(readAll(a), readAll(b));
}

// --view auto and --level first start there: the automatic framing at level 1.
TEST_F(ViewCli, StartsAtTheRequestedViewAndLevel) {
  const auto a = dir_ / "a.png";
  const CliRun r =
      view("--backend march-cpu --view auto --level first", "screenshot " + a.string() + "; quit");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(readAll(a), readAll(render("ra.png", "--view auto --level first")));
}

// Selecting instance 1 tints exactly its pixels toward blue (0.6 of the colour + 0.4 of
// (61, 120, 255)): every changed pixel gets bluer, and some pixels change; levels of the others
// stay. Moving the camera (orbit, zoom) changes the image; home brings the first frame back.
TEST_F(ViewCli, SelectionTintsOnlyTheSelectedInstanceAndHomeRestores) {
  const auto a = dir_ / "a.png", b = dir_ / "b.png", c = dir_ / "c.png", d = dir_ / "d.png";
  const CliRun r = view("--backend march-cpu",
                        "screenshot " + a.string() + "; select 1; screenshot " + b.string() +
                            "; select none; orbit 30 10; zoom 0.8; screenshot " + c.string() +
                            "; home; screenshot " + d.string() + "; quit");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Rgb ia = decode(a), ib = decode(b);
  ASSERT_EQ(ia.width, 160);
  ASSERT_EQ(ib.pixels.size(), ia.pixels.size());
  int changed = 0;
  for (std::size_t p = 0; p < ia.pixels.size(); p += 3) {
    if (ia.pixels[p] == ib.pixels[p] && ia.pixels[p + 1] == ib.pixels[p + 1] &&
        ia.pixels[p + 2] == ib.pixels[p + 2]) {
      continue;
    }
    ++changed;
    // Blue rises relative to red: the tint's blue (255) is the largest channel.
    EXPECT_GE(ib.pixels[p + 2] - ib.pixels[p], ia.pixels[p + 2] - ia.pixels[p])
        << "pixel " << p / 3;
  }
  EXPECT_GT(changed, 20);
  EXPECT_LT(changed, 160 * 120 / 2);
  EXPECT_NE(readAll(c), readAll(a));
  EXPECT_EQ(readAll(d), readAll(a));
}

// Real input: S, P, a left-button drag, P, Escape sent by xdotool (XTEST) reach the viewer's
// GLFW callbacks: the first screenshot is render's pen image, the drag orbits (the second
// differs), Escape quits with status 0.
TEST_F(ViewCli, KeysAndMouseDriveTheWindow) {
  const std::string cmd = q(kWithXvfb) + " " + q(kTests / "host" / "view_keys.sh") + " '" +
                          COAB_CLI_PATH + "' " + q(scene_) + " " + q(dir_) + " 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string log = readAll(dir_ / "view.log");
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("view: style pen"), std::string::npos) << log;
  const auto s1 = dir_ / "coabstract-view-0001.png", s2 = dir_ / "coabstract-view-0002.png";
  EXPECT_EQ(readAll(s1), readAll(render("pen.png", "--style pen")));
  ASSERT_FALSE(readAll(s2).empty()) << log;
  EXPECT_NE(readAll(s2), readAll(s1)) << "the drag did not move the camera";
}

// The GPU backend on lavapipe with validation on: no validation message, and the image agrees
// with the CPU twin's (the marchers agree to float32 rounding: tests/render/test_raymarch_gpu.cpp;
// here at least 99% of the pixels within 8 of 255 per channel).
TEST_F(ViewCli, GpuBackendAgreesWithTheCpuTwinUnderValidation) {
  const auto g = dir_ / "gpu.png", c = dir_ / "cpu.png";
  const CliRun r = runCli("view " + q(scene_) +
                              " --width 160 --height 120 --quiet --backend gpu"
                              " --script \"screenshot " +
                              g.string() + "; quit\"",
                          true, "COAB_VULKAN_VALIDATION=1 " + q(kWithXvfb));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Validation messages and other warnings are printed as "coabstract: view: ...".
  EXPECT_EQ(r.output.find("coabstract: view:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(", gpu, 160 x 120"), std::string::npos) << r.output;
  ASSERT_EQ(view("--backend march-cpu", "screenshot " + c.string() + "; quit").exit_code, 0);
  const Rgb ig = decode(g), ic = decode(c);
  ASSERT_EQ(ig.pixels.size(), ic.pixels.size());
  ASSERT_FALSE(ig.pixels.empty());
  std::size_t close = 0;
  for (std::size_t p = 0; p < ig.pixels.size(); p += 3) {
    bool ok = true;
    for (int k = 0; k < 3; ++k)
      ok = ok && std::abs(ig.pixels[p + k] - ic.pixels[p + k]) <= 8;
    close += ok ? 1 : 0;
  }
  EXPECT_GE(close, ig.pixels.size() / 3 * 99 / 100);
}

// --max-frames bounds a session without a script: it shows one frame and exits 0.
TEST_F(ViewCli, MaxFramesEndsTheSession) {
  const CliRun r = runOnDisplay("view " + q(scene_) +
                                " --width 64 --height 48 --backend march-cpu --max-frames 1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("view: controls:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("view: ready: "), std::string::npos) << r.output;
}

// Without a display the viewer says so and how to get one; status 1, no crash.
TEST_F(ViewCli, NoDisplayIsAClearError) {
  const CliRun r = runCli("view " + q(scene_) + " --max-frames 1", true, "env -u DISPLAY");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no window system"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xvfb-run"), std::string::npos) << r.output;
}

// Usage errors are found before any window opens (no display needed): status 2 naming the
// problem; an unreadable input is status 1 naming the file.
TEST_F(ViewCli, UsageAndInputErrors) {
  const std::string s = "view " + q(scene_) + " ";
  const CliRun script = runCli(s + "--script \"orbit 1 2; zoom -1\"", true, "env -u DISPLAY");
  EXPECT_EQ(script.exit_code, 2) << script.output;
  EXPECT_NE(script.output.find("command 2"), std::string::npos) << script.output;
  const CliRun unknown = runCli(s + "--view side", true, "env -u DISPLAY");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("\"front\", \"back\", auto"), std::string::npos) << unknown.output;
  EXPECT_EQ(runCli(s + "--style ink", true, "env -u DISPLAY").exit_code, 2);
  EXPECT_EQ(runCli(s + "--backend cpu", true, "env -u DISPLAY").exit_code, 2);
  EXPECT_EQ(runCli(s + "--width 8", true, "env -u DISPLAY").exit_code, 2);
  EXPECT_EQ(runCli(s + "--level 0", true, "env -u DISPLAY").exit_code, 2);
  const CliRun missing = runCli("view " + q(dir_ / "nothing.coabscene"), true, "env -u DISPLAY");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("nothing.coabscene"), std::string::npos) << missing.output;
}

}  // namespace
