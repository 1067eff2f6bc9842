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

namespace {

using coab::testing::freshTempDir;
using coab::testing::readAll;
using coab::testing::runCli;

const std::filesystem::path kExamples =
    std::filesystem::path(COAB_TEST_DATA_DIR) / ".." / ".." / "scenes" / "examples";

std::string q(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

// A scene of two example spectra and three instances (rotated, scaled, translated), as JSON.
std::filesystem::path writeScene(const std::filesystem::path& dir) {
  nlohmann::json scene;
  scene["format"] = "coab-scene";
  scene["version"] = 1;
  scene["spectra"] = nlohmann::json::array();
  for (const char* name : {"house.json", "box_with_hole.json"}) {
    scene["spectra"].push_back(nlohmann::json::parse(readAll(kExamples / name)));
  }
  auto instance = [](int spectrum, int level, double scale, double tx) {
    // A quarter turn about y: columns (images of x, y, z) (0, 0, -1), (0, 1, 0), (1, 0, 0).
    return nlohmann::json{{"spectrum", spectrum},
                          {"level", level},
                          {"scale", scale},
                          {"rotation", {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}},
                          {"translation", {tx, 0, 0}}};
  };
  scene["instances"] = {instance(0, 2, 1.0, 0.0), instance(1, 1, 0.5, 1.2),
                        instance(1, 2, 0.8, -1.2)};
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
