// End-to-end tests of the spectrum commands of the coabstract program: `convert` (binary <-> JSON,
// byte-for-byte round trips), `export` (levels, formats, exit codes) and `info` on spectrum
// files (the --json contract). Exit codes: 0 ok, 1 bad input, 2 usage.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "coab/core/file_io.h"
#include "coab/mesh/mesh_io.h"
#include "host/cli_runner.h"
#include "implicit/implicit_test_support.h"

namespace {

namespace fs = std::filesystem;

using coab::testing::CliRun;
using coab::testing::runCli;

class ImplicitCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("coab_implicit_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string tmp(const std::string& name) const { return "'" + (dir_ / name).string() + "'"; }
  std::string bytes(const std::string& name) const { return *coab::readFile(dir_ / name); }
  static std::string example(const std::string& name) {
    return "'" + (coab::implicit::testing::examplesDir() / name).string() + "'";
  }
  fs::path dir_;
};

TEST_F(ImplicitCli, ConvertRoundTripsByteForByte) {
  for (const char* name : {"box_with_hole.json", "mirrored_pair.json", "house.json"}) {
    ASSERT_EQ(runCli("convert " + example(name) + " -o " + tmp("a.coab")).exit_code, 0) << name;
    ASSERT_EQ(runCli("convert " + tmp("a.coab") + " -o " + tmp("a.json")).exit_code, 0);
    ASSERT_EQ(runCli("convert " + tmp("a.json") + " -o " + tmp("b.coab")).exit_code, 0);
    ASSERT_EQ(runCli("convert " + tmp("b.coab") + " -o " + tmp("b.json")).exit_code, 0);
    EXPECT_EQ(bytes("a.coab"), bytes("b.coab")) << name;
    EXPECT_EQ(bytes("a.json"), bytes("b.json")) << name;
    EXPECT_EQ(bytes("a.coab").substr(0, 4), "COAB");
  }
}

TEST_F(ImplicitCli, ConvertExitCodes) {
  // A bad input file is exit 1 with a message naming it and the rule; a wrong output extension
  // is a usage error.
  const std::string bad =
      "'" + (coab::implicit::testing::badCorpusDir() / "degree_five.coab").string() + "'";
  const CliRun r = runCli("convert " + bad + " -o " + tmp("x.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("degree_five.coab"));
  EXPECT_THAT(r.output, ::testing::HasSubstr("degree 5 (must be 1..4)"));
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
  EXPECT_EQ(runCli("convert " + example("house.json") + " -o " + tmp("x.obj")).exit_code, 2);
  EXPECT_EQ(runCli("convert " + example("house.json")).exit_code, 2);  // no -o
  EXPECT_EQ(runCli("convert /nonexistent.coab -o " + tmp("y.json")).exit_code, 1);
}

TEST_F(ImplicitCli, ExportWritesEachLevelInEachFormat) {
  ASSERT_EQ(runCli("convert " + example("box_with_hole.json") + " -o " + tmp("h.coab")).exit_code,
            0);
  struct Case {
    std::string level, format, file;
  };
  for (const Case& c : {Case{"1", "obj", "l1.obj"}, Case{"first", "glb", "first.glb"},
                        Case{"last", "gltf", "last.gltf"}, Case{"2", "", "two.glb"}}) {
    const std::string fmt = c.format.empty() ? "" : " --format " + c.format;
    const CliRun r = runCli("export " + tmp("h.coab") + " --level " + c.level + fmt +
                            " --resolution 24 -o " + tmp(c.file));
    ASSERT_EQ(r.exit_code, 0) << c.file << ": " << r.output;
    auto mesh = coab::mesh::loadMesh(dir_ / c.file);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    EXPECT_EQ(coab::implicit::testing::closednessProblem(mesh->mesh.triangles), "") << c.file;
  }
  // Level 1 is the plain cube (surface area about 6); level 2 has the hole (more area).
  auto first = coab::mesh::loadMesh(dir_ / "first.glb");
  auto last = coab::mesh::loadMesh(dir_ / "last.gltf");
  ASSERT_TRUE(first.ok() && last.ok());
  EXPECT_NEAR(first->mesh.surface_area, 6.0, 0.3);
  EXPECT_GT(last->mesh.surface_area, first->mesh.surface_area + 0.5);
}

TEST_F(ImplicitCli, ExportExitCodes) {
  const std::string in = example("box_with_hole.json");
  EXPECT_EQ(runCli("export " + in + " --level 3 -o " + tmp("x.obj")).exit_code, 2);
  EXPECT_EQ(runCli("export " + in + " --level zero -o " + tmp("x.obj")).exit_code, 2);
  EXPECT_EQ(runCli("export " + in + " --format stl -o " + tmp("x.stl")).exit_code, 2);
  EXPECT_EQ(runCli("export " + in + " --resolution 3 -o " + tmp("x.obj")).exit_code, 2);
  EXPECT_EQ(runCli("export " + in + " -o " + tmp("x.unknown")).exit_code, 2);
  const std::string bad =
      "'" + (coab::implicit::testing::badCorpusDir() / "not_orthonormal.json").string() + "'";
  EXPECT_EQ(runCli("export " + bad + " -o " + tmp("x.obj")).exit_code, 1);
  EXPECT_FALSE(fs::exists(dir_ / "x.obj"));
}

TEST_F(ImplicitCli, InfoJsonContractOnASpectrum) {
  ASSERT_EQ(runCli("convert " + example("mirrored_pair.json") + " -o " + tmp("m.coab")).exit_code,
            0);
  const CliRun r = runCli("info --json " + tmp("m.coab"), /*merge_stderr=*/false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.lastLine());
  EXPECT_EQ(j["kind"], "spectrum");
  EXPECT_EQ(j["encoding"], "binary");
  EXPECT_EQ(j["bytes"], bytes("m.coab").size());
  EXPECT_EQ(j["levels"], 2);
  ASSERT_EQ(j["level_info"].size(), 2u);
  // Level 2 is one element, a mirrored pair: two positive subvolumes.
  EXPECT_EQ(j["level_info"][1]["elements"], 1);
  EXPECT_EQ(j["level_info"][1]["subvolumes"], 2);
  EXPECT_EQ(j["level_info"][1]["positive"], 2);
  // Volumes at resolution 64 within 1% of the closed forms 0.24 and 0.24 + 0.0135 pi
  // (test_tessellate.cpp measures 0.8% at 64).
  EXPECT_EQ(j["volume_resolution"], 64);
  EXPECT_NEAR(j["level_info"][0]["volume"].get<double>() / 0.24, 1.0, 0.01);
  EXPECT_NEAR(j["level_info"][1]["volume"].get<double>() / (0.24 + 0.0135 * 3.14159265358979), 1.0,
              0.01);
  // Human-readable form, and a bad file is exit 1.
  const CliRun human = runCli("info " + tmp("m.coab"));
  EXPECT_EQ(human.exit_code, 0);
  EXPECT_THAT(human.output, ::testing::HasSubstr("2 levels"));
  const std::string bad =
      "'" + (coab::implicit::testing::badCorpusDir() / "trailing_bytes.coab").string() + "'";
  const CliRun b = runCli("info " + bad);
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_THAT(b.output, ::testing::HasSubstr("bytes after the last element"));
}

}  // namespace
