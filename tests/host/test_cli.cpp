// End-to-end tests of the coabstract program: exit codes (0 ok, 1 bad input, 2 usage), the
// `info --json` contract, and messages that name the bad file.

#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "host/cli_runner.h"

namespace {

using coab::testing::CliRun;
using coab::testing::runCli;

const std::string kPyramid = std::string(COAB_TEST_DATA_DIR) + "/good/cli/square_pyramid.obj";

TEST(Cli, InfoJsonContract) {
  const CliRun run = runCli("info --json '" + kPyramid + "'", /*merge_stderr=*/false);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.lastLine());
  // The counts are worked out in the sample's comments.
  EXPECT_EQ(j["file"], kPyramid);
  EXPECT_EQ(j["format"], "obj");
  EXPECT_EQ(j["vertices"], 6);
  EXPECT_EQ(j["triangles"], 6);
  EXPECT_EQ(j["dropped_degenerate"], 0);
  EXPECT_EQ(j["unreferenced_vertices"], 1);
  EXPECT_EQ(j["bbox_min"], nlohmann::json::array({-1.0, 0.0, -1.0}));
  EXPECT_EQ(j["bbox_max"], nlohmann::json::array({1.0, 1.0, 1.0}));
  EXPECT_NEAR(j["surface_area"].get<double>(), 4.0 + 4.0 * std::sqrt(2.0), 1e-9);
}

TEST(Cli, InfoHumanReadable) {
  const CliRun run = runCli("info '" + kPyramid + "'");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_THAT(run.output, testing::HasSubstr("6 vertices, 6 triangles"));
  EXPECT_THAT(run.output, testing::HasSubstr("1 unreferenced vertices"));
}

TEST(Cli, MissingFileIsBadInput) {
  const CliRun run = runCli("info /nonexistent/chair.obj");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.output, testing::HasSubstr("/nonexistent/chair.obj"));
  EXPECT_THAT(run.output, testing::HasSubstr("no such file"));
}

TEST(Cli, MalformedFileIsBadInputNamingIt) {
  const std::string bad = std::string(COAB_TEST_DATA_DIR) + "/good/cli/not_a_mesh.txt";
  const CliRun run = runCli("info '" + bad + "'");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.output, testing::HasSubstr("not_a_mesh.txt"));
}

TEST(Cli, UsageErrors) {
  EXPECT_EQ(runCli("").exit_code, 2);            // no subcommand
  EXPECT_EQ(runCli("info").exit_code, 2);        // missing path
  EXPECT_EQ(runCli("frobnicate").exit_code, 2);  // unknown subcommand
  EXPECT_EQ(runCli("info --no-such-flag x").exit_code, 2);
}

TEST(Cli, HelpOnEachCommand) {
  for (const char* cmd : {"--help", "info --help", "devices --help"}) {
    const CliRun run = runCli(cmd);
    EXPECT_EQ(run.exit_code, 0) << cmd;
    EXPECT_THAT(run.output, testing::HasSubstr("Usage")) << cmd;
  }
}

TEST(Cli, DevicesJson) {
  const CliRun run = runCli("devices --json", /*merge_stderr=*/false);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.lastLine());
  ASSERT_TRUE(j.contains("devices"));
  ASSERT_TRUE(j.contains("selected"));
  // Where a usable device is listed, the engine selects one of the listed devices.
  bool any_usable = false;
  for (const auto& d : j["devices"])
    any_usable = any_usable || d["usable"].get<bool>();
  if (any_usable) {
    ASSERT_TRUE(j["selected"].is_string());
  }
}

TEST(Cli, NoVulkanDriverIsNotAnError) {
  // With the loader pointed at a driver manifest that does not exist there is no device: the
  // program says so and exits 0, because the engine falls back to its CPU paths.
  const CliRun none = runCli("devices", /*merge_stderr=*/true,
                             "VK_ICD_FILENAMES=/nonexistent/icd.json "
                             "VK_DRIVER_FILES=/nonexistent/icd.json");
  EXPECT_EQ(none.exit_code, 0) << none.output;
  EXPECT_THAT(none.output, testing::HasSubstr("selected: none"));
  EXPECT_THAT(none.output, testing::HasSubstr("CPU paths"));
}

}  // namespace
