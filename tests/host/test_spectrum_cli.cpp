// `coabstract spectrum` end to end: the JSON contract of --json, the files it writes (a spectrum
// that reads back, a PNG contact sheet), determinism across runs, and the exit codes for bad
// input and bad options. Small pools keep each run to a fraction of a second.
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
  return coab::testing::freshTempDir("coab_spectrum_cli_", name);
}

TEST(SpectrumCli, JsonContractAndOutputs) {
  const fs::path dir = tempDir("contract");
  const fs::path out = dir / "pyramid.coab", sheet = dir / "pyramid.png";
  const auto run = runCli("spectrum '" + kPyramid + "' -o '" + out.string() + "' --sheet '" +
                              sheet.string() + "' --json" + kFast,
                          false);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json j = nlohmann::json::parse(run.lastLine());
  // The fields the issue asks for, with consistent values: one per_level entry per level, each
  // with its subvolumes, sign, volume, entropy and fidelity.
  ASSERT_TRUE(j.contains("levels") && j.contains("seconds") && j.contains("stop_reason") &&
              j.contains("per_level"));
  const int levels = j["levels"].get<int>();
  EXPECT_GE(levels, 1);
  ASSERT_EQ(j["per_level"].size(), static_cast<std::size_t>(levels));
  double previous_entropy = -1.0;
  for (const nlohmann::json& l : j["per_level"]) {
    EXPECT_GE(l["subvolumes"].get<int>(), 1);
    EXPECT_TRUE(l["sign"] == "positive" || l["sign"] == "negative");
    EXPECT_GT(l["volume"].get<double>(), 0.0);
    EXPECT_GT(l["entropy"].get<double>(), previous_entropy);  // grows with every level
    previous_entropy = l["entropy"].get<double>();
    EXPECT_GE(l["chamfer"].get<double>(), 0.0);
    EXPECT_GE(l["hausdorff95"].get<double>(), 0.0);
    EXPECT_GE(l["blend_radius"].get<double>(), 0.0);  // 0: every junction of the level sharp
    EXPECT_EQ(l["merged_faces"].get<int>(), 0);       // merging is off by default
    EXPECT_LE(l["cycle_rejections"].get<int>(), l["guard_rejections"].get<int>());
  }
  EXPECT_GE(j["blended_elements"].get<int>(), 0);
  EXPECT_EQ(j["merged_faces"].get<int>(), 0);
  EXPECT_FALSE(j["stop_reason"].get<std::string>().empty());
  // The spectrum reads back with the same level count; the sheet is a PNG.
  const auto info = runCli("info --json '" + out.string() + "'", false);
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_EQ(nlohmann::json::parse(info.lastLine())["levels"].get<int>(), levels);
  const std::string png = readAll(sheet);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(SpectrumCli, MergeFlagTurnsMergingOn) {
  // --merge (surface merging, merging.h): the report's total is the sum of its levels', and the
  // spectrum differs from the default's only where a face was merged (same bytes when none was).
  const fs::path dir = tempDir("merge");
  const auto merged = runCli(
      "spectrum '" + kPyramid + "' -o '" + (dir / "m.coab").string() + "' --json --merge" + kFast,
      false);
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  const nlohmann::json j = nlohmann::json::parse(merged.lastLine());
  int sum = 0;
  for (const nlohmann::json& l : j["per_level"])
    sum += l["merged_faces"].get<int>();
  EXPECT_EQ(sum, j["merged_faces"].get<int>());
  const auto plain =
      runCli("spectrum '" + kPyramid + "' -o '" + (dir / "p.coab").string() + "'" + kFast, false);
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const bool same = readAll(dir / "m.coab") == readAll(dir / "p.coab");
  EXPECT_EQ(same, sum == 0);
}

TEST(SpectrumCli, MatchedStopLevelFlag) {
  // --matched-stop-level N: the matched stop may end the spectrum only from level N on. The
  // pyramid's level 1 is more than 80% matched (0.86 with these options, and level 2 is 0.82), so
  // with --matched-stop 0.8 the design's rule (N = 1) ends it after level 1, and N = 3 ends it
  // after level 3: the first level from 3 on that is 80% matched, whatever the fractions between.
  const fs::path dir = tempDir("matched_stop_level");
  for (int n : {1, 3}) {
    const auto run =
        runCli("spectrum '" + kPyramid + "' -o '" + (dir / "s.coab").string() +
                   "' --json --matched-stop 0.8 --matched-stop-level " + std::to_string(n) + kFast,
               false);
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const nlohmann::json j = nlohmann::json::parse(run.lastLine());
    const std::string reason = j["stop_reason"].get<std::string>();
    EXPECT_EQ(reason.rfind("matched fraction reached", 0), 0u) << reason;
    ASSERT_EQ(j["levels"].get<int>(), n) << reason;
    EXPECT_GE(j["per_level"][n - 1]["matched_fraction"].get<double>(), 0.8);
  }
  // Level 0 is out of range: a usage error.
  EXPECT_EQ(runCli("spectrum '" + kPyramid + "' -o '" + (dir / "x.coab").string() +
                   "' --matched-stop-level 0" + kFast)
                .exit_code,
            2);
  EXPECT_FALSE(fs::exists(dir / "x.coab"));
}

TEST(SpectrumCli, SameSeedSameBytes) {
  // The CPU path is deterministic: one seeded generator per model (DESIGN.md section 5).
  const fs::path dir = tempDir("determinism");
  for (const char* name : {"a.coab", "b.coab"}) {
    const auto run = runCli("spectrum '" + kPyramid + "' -o '" + (dir / name).string() + "'" +
                            kFast + " --seed 7");
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  EXPECT_EQ(readAll(dir / "a.coab"), readAll(dir / "b.coab"));
}

TEST(SpectrumCli, BadInputAndBadOptions) {
  const fs::path dir = tempDir("errors");
  const std::string out = (dir / "x.coab").string();
  // A missing mesh is bad input (1), named in the message; nothing is written.
  auto run = runCli("spectrum /nonexistent/mesh.obj -o '" + out + "'" + kFast);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("/nonexistent/mesh.obj"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out));
  // A malformed mesh from the bad-file corpus is bad input too.
  run = runCli("spectrum '" + std::string(COAB_TEST_DATA_DIR) +
               "/bad/obj/index_out_of_range.obj' -o '" + out + "'" + kFast);
  EXPECT_EQ(run.exit_code, 1) << run.output;
  // Options out of range are usage errors (2).
  EXPECT_EQ(runCli("spectrum '" + kPyramid + "' -o '" + out + "' --gamma 0").exit_code, 2);
  EXPECT_EQ(runCli("spectrum '" + kPyramid + "' -o '" + out + "' --grid 1000").exit_code, 2);
  EXPECT_EQ(runCli("spectrum '" + kPyramid + "' -o '" + out + "' --points corners").exit_code, 2);
  EXPECT_EQ(runCli("spectrum '" + kPyramid + "' -o '" + out + "' --backend tpu").exit_code, 2);
  // The builder takes 1 to 1000 guard tries (validateSpectrumOptions).
  EXPECT_EQ(runCli("spectrum '" + kPyramid + "' -o '" + out + "' --guard-tries 0").exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
