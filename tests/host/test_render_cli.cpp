// End-to-end tests of `coabstract render` (host/cmd_render.cpp): a tiny scene written as JSON
// from the example spectra, converted to a binary .coabscene, rendered by each CPU backend in both
// styles; the JSON report; PNG output; usage and input errors.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/cli_runner.h"
#include "host/example_scene.h"

namespace {

using coab::testing::freshTempDir;
using coab::testing::readAll;
using coab::testing::runCli;

const std::filesystem::path& kExamples = coab::testing::kExampleSpectra;

std::string q(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

// A scene of two example spectra and three instances (rotated, scaled, translated), as JSON.
std::filesystem::path writeScene(const std::filesystem::path& dir) {
  // A quarter turn about y: columns (images of x, y, z) (0, 0, -1), (0, 1, 0), (1, 0, 0).
  const nlohmann::json scene = coab::testing::exampleScene({{0, 0, -1}, {0, 1, 0}, {1, 0, 0}});
  const std::filesystem::path p = dir / "scene.json";
  std::ofstream(p) << scene.dump(1);
  return p;
}

// PNG signature and IHDR size (bytes 16..23, big endian).
bool isPng(const std::string& bytes, int w, int h) {
  if (bytes.size() < 24 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return false;
  auto be32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 2])) << 8) |
           static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 3]));
  };
  return be32(16) == static_cast<std::uint32_t>(w) && be32(20) == static_cast<std::uint32_t>(h);
}

// The converted binary scene renders with both CPU backends and both styles; the JSON line has
// the documented keys and says what was asked; the PNG has the asked size.
TEST(RenderCli, RendersASceneWithEachCpuBackendAndStyle) {
  const auto dir = freshTempDir("coab_render_cli_", "scene");
  const auto json = writeScene(dir);
  const auto bin = dir / "scene.coabscene";
  const auto conv = runCli("convert " + q(json) + " -o " + q(bin));
  ASSERT_EQ(conv.exit_code, 0) << conv.output;
  for (const std::string backend : {"march-cpu", "cpu"}) {
    for (const std::string style : {"shaded", "pen"}) {
      const auto out = dir / (backend + "_" + style + ".png");
      const auto r =
          runCli("render " + q(bin) + " -o " + q(out) + " --width 64 --height 48 --style " + style +
                     " --backend " + backend + " --resolution 48 --json",
                 false);
      ASSERT_EQ(r.exit_code, 0) << backend << " " << style << ": " << r.output;
      const nlohmann::json j = nlohmann::json::parse(r.lastLine(), nullptr, false);
      ASSERT_TRUE(j.is_object()) << r.lastLine();
      EXPECT_EQ(j["width"], 64);
      EXPECT_EQ(j["height"], 48);
      EXPECT_EQ(j["backend"], backend);
      EXPECT_EQ(j["style"], style);
      EXPECT_EQ(j["instances"], 3);
      EXPECT_EQ(j["output"], out.string());
      EXPECT_EQ(j["level"], "chosen");
      EXPECT_TRUE(j["device"].is_string());
      EXPECT_TRUE(j["ms"].is_number());
      EXPECT_GE(j["ms"].get<double>(), 0.0);
      if (backend == "cpu") {
        EXPECT_EQ(j["resolution"], 48);
        EXPECT_GT(j["triangles"].get<double>(), 0.0);
      }
      EXPECT_TRUE(isPng(readAll(out), 64, 48)) << out;
    }
  }
}

// A single spectrum renders as one instance (default level: last), with the plain-text summary.
TEST(RenderCli, RendersASpectrumAsOneInstance) {
  const auto dir = freshTempDir("coab_render_cli_", "spectrum");
  const auto out = dir / "box.png";
  const auto r = runCli("render " + q(kExamples / "box_with_hole.json") + " -o " + q(out) +
                        " --width 40 --height 30 --backend march-cpu --level first");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 instances"), std::string::npos) << r.output;
  EXPECT_TRUE(isPng(readAll(out), 40, 30));
}

// The scene of writeScene with two named views (version 2): from +x and from -x.
std::filesystem::path writeSceneWithViews(const std::filesystem::path& dir) {
  nlohmann::json scene = nlohmann::json::parse(readAll(writeScene(dir)));
  scene["version"] = 2;
  scene["views"] = {
      {{"name", "from_px"}, {"eye", {6, 1.5, 0.5}}, {"target", {0, 0.3, 0}}},
      {{"name", "from_nx"},
       {"eye", {-6, 1.5, 0.5}},
       {"target", {0, 0.3, 0}},
       {"fov_y_degrees", 30}},
  };
  const std::filesystem::path p = dir / "views.json";
  std::ofstream(p) << scene.dump(1);
  return p;
}

// --view picks the camera: the default is the scene's first view, a named view renders from its
// own eye, auto frames the bounds exactly as for a scene without views; the JSON says which.
TEST(RenderCli, ViewPicksTheCamera) {
  const auto dir = freshTempDir("coab_render_cli_", "views");
  const auto plain = writeScene(dir);
  const auto views = writeSceneWithViews(dir);
  const auto bin = dir / "views.coabscene";
  const auto conv = runCli("convert " + q(views) + " -o " + q(bin));
  ASSERT_EQ(conv.exit_code, 0) << conv.output;
  auto render = [&](const std::filesystem::path& in, const std::string& view,
                    const std::string& name) {
    const auto out = dir / (name + ".png");
    const auto r = runCli("render " + q(in) + " -o " + q(out) +
                              " --width 48 --height 36 --backend march-cpu --threads 2 --json" +
                              (view.empty() ? "" : " --view " + view),
                          false);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(r.lastLine(), nullptr, false);
    EXPECT_TRUE(j.is_object()) << r.lastLine();
    return std::make_pair(j.is_object() ? j.value("view", "") : "", readAll(out));
  };
  const auto first = render(bin, "", "default");
  const auto px = render(bin, "from_px", "px");
  const auto nx = render(bin, "from_nx", "nx");
  const auto autoview = render(bin, "auto", "auto");
  const auto plain_auto = render(plain, "", "plain");
  EXPECT_EQ(first.first, "from_px");  // the first view is the default
  EXPECT_EQ(px.first, "from_px");
  EXPECT_EQ(nx.first, "from_nx");
  EXPECT_EQ(autoview.first, "auto");
  EXPECT_EQ(plain_auto.first, "auto");  // no views: the framing of the bounds
  // The renderer is deterministic, so the same camera gives the same PNG bytes and another
  // camera (the other side of the asymmetric scene) different ones.
  EXPECT_EQ(first.second, px.second);
  EXPECT_NE(px.second, nx.second);
  EXPECT_NE(px.second, autoview.second);
  EXPECT_EQ(autoview.second, plain_auto.second);
  EXPECT_TRUE(isPng(px.second, 48, 36));

  // An unknown name is a usage error listing the scene's views; a spectrum has only auto.
  const auto unknown =
      runCli("render " + q(bin) + " -o " + q(dir / "x.png") + " --backend march-cpu --view street");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("\"street\""), std::string::npos) << unknown.output;
  EXPECT_NE(unknown.output.find("\"from_px\", \"from_nx\", auto"), std::string::npos)
      << unknown.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
  const std::string spectrum = q(kExamples / "box_with_hole.json");
  const auto named = runCli("render " + spectrum + " -o " + q(dir / "y.png") +
                            " --backend march-cpu --view from_px");
  EXPECT_EQ(named.exit_code, 2) << named.output;
  EXPECT_NE(named.output.find("its views: auto"), std::string::npos) << named.output;
  const auto spectrum_auto = runCli("render " + spectrum + " -o " + q(dir / "y.png") +
                                    " --width 16 --height 12 --backend march-cpu --view auto");
  EXPECT_EQ(spectrum_auto.exit_code, 0) << spectrum_auto.output;
}

// Usage errors exit 2 and name the problem; an unreadable or invalid input exits 1; nothing is
// written in either case.
TEST(RenderCli, ReportsUsageAndInputErrors) {
  const auto dir = freshTempDir("coab_render_cli_", "errors");
  const auto out = dir / "x.png";
  const std::string spectrum = q(kExamples / "box_with_hole.json");
  struct Case {
    std::string args;
    int code;
    std::string needle;
  };
  const Case cases[] = {
      {"render " + spectrum + " -o " + q(out) + " --style watercolour", 2, "--style"},
      {"render " + spectrum + " -o " + q(out) + " --backend magic", 2, "--backend"},
      {"render " + spectrum + " -o " + q(out) + " --width 0", 2, "image size"},
      {"render " + spectrum + " -o " + q(out) + " --level chosen", 2, "--level"},
      {"render " + spectrum + " -o " + q(out) + " --level 9 --backend march-cpu", 2,
       "does not exist"},
      {"render " + spectrum + " -o " + q(out) + " --resolution 2 --backend cpu", 2, "--resolution"},
      {"render " + spectrum, 2, "output"},
      {"render " + q(dir / "missing.coabscene") + " -o " + q(out), 1, "missing.coabscene"},
  };
  for (const Case& c : cases) {
    const auto r = runCli(c.args);
    EXPECT_EQ(r.exit_code, c.code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.needle), std::string::npos) << c.args << "\n" << r.output;
  }
  std::ofstream(dir / "bad.json") << "{\"format\": \"coab-scene\", \"version\": 1}";
  const auto r = runCli("render " + q(dir / "bad.json") + " -o " + q(out) + " --backend cpu");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
