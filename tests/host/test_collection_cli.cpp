// `coabstract collection` and scene export end to end: the JSON contract of --json, the cache
// (a second run reads every spectrum back and writes the same scene bytes), the files written
// (scene, contact sheet, glTF scene, one model as OBJ), and exit codes for bad input and options.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/cli_runner.h"

namespace {

using coab::testing::runCli;
namespace fs = std::filesystem;

const std::string kPyramid = std::string(COAB_TEST_DATA_DIR) + "/good/cli/square_pyramid.obj";
const std::string kFast = " --pool 2000 --grid 24 --quiet";

using coab::testing::readAll;

fs::path tempDir(const std::string& name) {
  return coab::testing::freshTempDir("coab_collection_cli_", name);
}

// An axis-aligned box [0, sx] x [0, sy] x [0, sz] as OBJ text (outward-oriented quads).
void writeBox(const fs::path& path, double sx, double sy, double sz) {
  std::ofstream out(path);
  for (int i = 0; i < 8; ++i)
    out << "v " << (i & 1 ? sx : 0) << ' ' << (i & 2 ? sy : 0) << ' ' << (i & 4 ? sz : 0) << '\n';
  out << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
}

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

TEST(CollectionCli, JsonContractCacheAndExports) {
  const fs::path dir = tempDir("contract");
  writeBox(dir / "box.obj", 1.0, 0.5, 0.7);
  writeBox(dir / "slab.obj", 2.0, 0.2, 1.0);
  const fs::path cache = dir / "cache", scene = dir / "out.coabscene", sheet = dir / "sheet.png";
  const std::string args = "collection '" + kPyramid + "' " + q(dir / "box.obj") + " " +
                           q(dir / "slab.obj") + " -o " + q(scene) + " --cache " + q(cache) +
                           " --json" + kFast;
  const auto first = runCli(args + " --sheet " + q(sheet), false);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const nlohmann::json j = nlohmann::json::parse(first.lastLine());
  // The members the issue names, with consistent values.
  for (const char* key : {"models", "total_entropy", "identity_accuracy_coabstraction",
                          "identity_accuracy_full_abstraction", "consistency", "bytes_scene",
                          "bytes_meshes", "seconds"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  ASSERT_EQ(j["models"].size(), 3u);
  for (const nlohmann::json& m : j["models"]) {
    EXPECT_GE(m["chosen"].get<int>(), 1);
    EXPECT_LE(m["chosen"].get<int>(), m["levels"].get<int>());
    EXPECT_GE(m["chamfer"].get<double>(), 0.0);
    EXPECT_FALSE(m["from_cache"].get<bool>());
    EXPECT_TRUE(m.contains("file"));
  }
  EXPECT_EQ(j["bytes_scene"].get<std::uint64_t>(), fs::file_size(scene));
  EXPECT_EQ(
      j["bytes_meshes"].get<std::uint64_t>(),
      fs::file_size(kPyramid) + fs::file_size(dir / "box.obj") + fs::file_size(dir / "slab.obj"));
  const double accuracy = j["identity_accuracy_coabstraction"].get<double>();
  EXPECT_GE(accuracy, 0.0);
  EXPECT_LE(accuracy, 1.0);
  EXPECT_EQ(readAll(sheet).substr(1, 3), "PNG");
  const std::string scene_bytes = readAll(scene);

  // Second run: every spectrum from the cache, the same scene bytes.
  const auto second = runCli(args, false);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  const nlohmann::json j2 = nlohmann::json::parse(second.lastLine());
  for (const nlohmann::json& m : j2["models"])
    EXPECT_TRUE(m["from_cache"].get<bool>());
  EXPECT_EQ(readAll(scene), scene_bytes);

  // The scene as one glTF scene, and model 0 alone as OBJ; both read back as meshes.
  const fs::path glb = dir / "scene.glb", obj = dir / "model0.obj";
  const auto e1 = runCli("export " + q(scene) + " --level chosen --format glb -o " + q(glb));
  ASSERT_EQ(e1.exit_code, 0) << e1.output;
  const auto info = runCli("info " + q(glb) + " --json", false);
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_GT(nlohmann::json::parse(info.lastLine())["triangles"].get<int>(), 0);
  const auto e2 =
      runCli("export " + q(scene) + " --model 0 --level first --format obj -o " + q(obj));
  ASSERT_EQ(e2.exit_code, 0) << e2.output;
  EXPECT_EQ(runCli("info " + q(obj)).exit_code, 0);
  // A model the scene does not have, a level word it does not know: usage errors.
  EXPECT_EQ(runCli("export " + q(scene) + " --model 3 -o " + q(dir / "x.obj")).exit_code, 2);
  EXPECT_EQ(runCli("export " + q(scene) + " --level sometimes -o " + q(dir / "x.obj")).exit_code,
            2);
  EXPECT_FALSE(fs::exists(dir / "x.obj"));
  fs::remove_all(dir);
}

TEST(CollectionCli, SameInputSameBytesWithoutCache) {
  const fs::path dir = tempDir("determinism");
  writeBox(dir / "box.obj", 1.0, 0.5, 0.7);
  const std::string base =
      "collection '" + kPyramid + "' " + q(dir / "box.obj") + " --no-cache" + kFast + " -o ";
  ASSERT_EQ(runCli(base + q(dir / "a.coabscene")).exit_code, 0);
  ASSERT_EQ(runCli(base + q(dir / "b.coabscene")).exit_code, 0);
  EXPECT_EQ(readAll(dir / "a.coabscene"), readAll(dir / "b.coabscene"));
  fs::remove_all(dir);
}

TEST(CollectionCli, BadInputAndOptions) {
  const fs::path dir = tempDir("bad");
  const fs::path out = dir / "out.coabscene";
  const std::string tail = " --no-cache" + kFast + " -o " + q(out);
  // A missing mesh: exit 1, and the message names it.
  const auto missing = runCli("collection " + q(dir / "nope.obj") + tail);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("nope.obj"), std::string::npos) << missing.output;
  // A folder without meshes.
  fs::create_directories(dir / "empty");
  const auto empty = runCli("collection " + q(dir / "empty") + tail);
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.output.find("no mesh"), std::string::npos) << empty.output;
  // A placement file with an unknown member names the file and the member.
  {
    std::ofstream(dir / "place.json")
        << R"({"format": "coab-placement", "version": 1, "models": [{"file": "a.obj", "x": 1}]})";
  }
  const auto placement = runCli("collection " + q(dir / "place.json") + tail);
  EXPECT_EQ(placement.exit_code, 1);
  EXPECT_NE(placement.output.find("place.json"), std::string::npos) << placement.output;
  EXPECT_NE(placement.output.find("unknown member"), std::string::npos) << placement.output;
  // Options out of their domain.
  EXPECT_EQ(runCli("collection '" + kPyramid + "' --weights 1,2" + tail).exit_code, 2);
  EXPECT_EQ(runCli("collection '" + kPyramid + "' --weights 1,-1,1" + tail).exit_code, 2);
  EXPECT_EQ(runCli("collection '" + kPyramid + "' --relative other" + tail).exit_code, 2);
  EXPECT_EQ(runCli("collection '" + kPyramid + "' --normalize other" + tail).exit_code, 2);
  EXPECT_EQ(runCli("collection '" + kPyramid + "' --search other" + tail).exit_code, 2);
  EXPECT_FALSE(fs::exists(out));  // nothing written on failure
  fs::remove_all(dir);
}

}  // namespace
