// Loads every development-collection mesh that scripts/fetch_data.sh put in the data cache and
// checks the public loading API against scripts/data_manifest.tsv, and loads the bundled default
// collection in scenes/default.
//
// Why the expected values are right: the manifest's V / tris / bbox columns are an independent
// inventory of the files, made without this project's code (docs/DATA.md, "What is checked"):
// positions as stored, triangles after fan triangulation, and the bounding-box extent of all
// stored positions to 3 significant digits. fetch_data.sh verifies every cached file's sha256, so
// the bytes loaded here are the bytes that were counted. Rows whose `expect` is an error code are
// files that are empty, malformed or use an unsupported feature; the manifest's note column says
// what is wrong with each, and the loader must refuse it with that ErrorCode and name the file.
//
// Cache: tests/dev_data.h (the rule fetch_data.sh uses). A file missing from the cache skips its
// test, unless COAB_REQUIRE_DATA=1, which turns that into a failure (for CI that has fetched the
// data).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/mesh/mesh_io.h"
#include "coab/mesh/triangle_mesh.h"
#include "dev_data.h"

namespace coab::mesh {
namespace {

namespace fs = std::filesystem;

const fs::path kRepoRoot = fs::path(COAB_TEST_DATA_DIR) / ".." / "..";
const fs::path kManifestPath = kRepoRoot / "scripts" / "data_manifest.tsv";
const fs::path kDefaultScenesDir = kRepoRoot / "scenes" / "default";

// One mesh row of the manifest (companion rows, .mtl files and glTF buffers, are not meshes).
struct DevFile {
  std::string collection;
  std::string file;
  std::string expect;  // "ok" or an ErrorCode name
  std::optional<std::uint64_t> vertices;
  std::optional<std::uint64_t> triangles;
  std::optional<std::array<double, 3>> extent;
  std::string note;
  std::string manifest_error;  // set on the single placeholder row when the manifest is unusable
};

// How gtest prints a parameter in a failure: the cache-relative path.
void PrintTo(const DevFile& row, std::ostream* os) {
  *os << row.collection << "/" << row.file;
}

std::optional<std::uint64_t> parseCount(const std::string& text) {
  if (text == "-" || text.empty()) return std::nullopt;
  std::uint64_t value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return value;
}

std::vector<std::string> splitTabs(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    cells.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) break;
    start = tab + 1;
  }
  return cells;
}

// Reads the manifest's mesh rows. On any problem returns one placeholder row whose test fails with
// the reason, so a broken manifest cannot pass as "no tests".
std::vector<DevFile> readManifest() {
  const auto failure = [](const std::string& why) {
    DevFile row;
    row.collection = "manifest";
    row.file = "unreadable";
    row.manifest_error = kManifestPath.string() + ": " + why;
    return std::vector<DevFile>{row};
  };
  std::ifstream in(kManifestPath);
  if (!in) return failure("cannot open");
  std::vector<DevFile> rows;
  std::map<std::string, std::size_t> column;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = splitTabs(line);
    if (column.empty()) {
      for (std::size_t i = 0; i < cells.size(); ++i)
        column[cells[i]] = i;
      for (const char* name :
           {"collection", "file", "expect", "V", "tris", "bbox_x", "bbox_y", "bbox_z", "note"}) {
        if (!column.count(name)) return failure(std::string("no column '") + name + "'");
      }
      continue;
    }
    if (cells.size() != column.size()) {
      return failure("line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) +
                     " columns, the header " + std::to_string(column.size()));
    }
    const auto cell = [&](const char* name) { return cells[column.at(name)]; };
    if (cell("expect") == "companion") continue;
    DevFile row;
    row.collection = cell("collection");
    row.file = cell("file");
    row.expect = cell("expect");
    row.vertices = parseCount(cell("V"));
    row.triangles = parseCount(cell("tris"));
    row.note = cell("note");
    if (cell("bbox_x") != "-") {
      std::array<double, 3> extent{};
      const char* names[3] = {"bbox_x", "bbox_y", "bbox_z"};
      for (int k = 0; k < 3; ++k) {
        const std::string text = cell(names[k]);
        char* end = nullptr;
        extent[k] = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(extent[k])) {
          return failure("line " + std::to_string(line_no) + ": bad " + names[k] + " '" + text +
                         "'");
        }
      }
      row.extent = extent;
    }
    if (row.expect == "ok" && (!row.vertices || !row.triangles || !row.extent)) {
      return failure("line " + std::to_string(line_no) + ": an ok row needs V, tris and bbox");
    }
    rows.push_back(row);
  }
  if (rows.empty()) return failure("no mesh rows");
  return rows;
}

std::optional<ErrorCode> errorCodeFromName(const std::string& name) {
  static const std::map<std::string, ErrorCode> kNames = {
      {"kInvalidArgument", ErrorCode::kInvalidArgument},
      {"kIoError", ErrorCode::kIoError},
      {"kParseError", ErrorCode::kParseError},
      {"kUnsupported", ErrorCode::kUnsupported},
      {"kLimitExceeded", ErrorCode::kLimitExceeded},
      {"kEmpty", ErrorCode::kEmpty},
      {"kInternal", ErrorCode::kInternal}};
  const auto it = kNames.find(name);
  if (it == kNames.end()) return std::nullopt;
  return it->second;
}

// Bounding-box extent of all positions as stored (what the inventory measured; the finalized
// mesh's bbox leaves out unreferenced vertices).
glm::dvec3 rawExtent(const RawMesh& raw) {
  if (raw.positions.empty()) return glm::dvec3(0.0);
  glm::dvec3 lo(raw.positions.front()), hi(raw.positions.front());
  for (const glm::vec3& p : raw.positions) {
    lo = glm::min(lo, glm::dvec3(p));
    hi = glm::max(hi, glm::dvec3(p));
  }
  return hi - lo;
}

// The inventory rounds each extent to 3 significant digits, which is within 0.5% of the true value
// (the worst case is a leading 1: 100.49 is written as 100), so that is the tolerance, plus 1e-6 of
// the largest extent for float storage. An inventory value of exactly 0 (a flat model) must be 0
// up to that 1e-6.
void expectExtentMatches(const glm::dvec3& actual, const std::array<double, 3>& expected) {
  const double largest = std::max({expected[0], expected[1], expected[2]});
  for (int k = 0; k < 3; ++k) {
    const double tolerance = 0.005 * std::abs(expected[k]) + 1e-6 * largest;
    EXPECT_NEAR(actual[k], expected[k], tolerance) << "bbox extent along axis "
                                                   << "xyz"[k];
  }
}

std::string testName(const DevFile& row) {
  std::string name = row.collection + "_" + row.file;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

class DevCollectionFile : public ::testing::TestWithParam<DevFile> {};

TEST_P(DevCollectionFile, LoadsAsTheInventorySays) {
  const DevFile& row = GetParam();
  ASSERT_TRUE(row.manifest_error.empty()) << row.manifest_error;
  const fs::path cache = coab::testing::devDataDir();
  const fs::path path = cache / row.collection / row.file;
  if (cache.empty() || !fs::is_regular_file(path)) {
    if (coab::testing::devDataRequired()) {
      FAIL() << path << " is missing and COAB_REQUIRE_DATA=1: run scripts/fetch_data.sh";
    }
    GTEST_SKIP() << path << " is not in the data cache: run scripts/fetch_data.sh";
  }
  const std::string name = path.filename().string();

  if (row.expect == "ok") {
    LoadReport report;
    Result<RawMesh> raw = readRawMesh(path, {}, &report);
    ASSERT_TRUE(raw.ok()) << raw.error().message;
    EXPECT_EQ(report.vertices, *row.vertices);
    EXPECT_EQ(report.triangles, *row.triangles);
    EXPECT_EQ(raw->positions.size(), *row.vertices);
    EXPECT_EQ(raw->triangles.size(), *row.triangles);
    expectExtentMatches(rawExtent(*raw), *row.extent);

    Result<LoadedMesh> loaded = loadMesh(path);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_EQ(loaded->report.vertices, *row.vertices);
    EXPECT_EQ(loaded->report.triangles, *row.triangles);
    // Finalizing only drops degenerate triangles and then unreferenced vertices.
    EXPECT_EQ(loaded->mesh.triangleCount() + loaded->report.dropped_degenerate, *row.triangles);
    EXPECT_GT(loaded->mesh.triangleCount(), 0u);
    EXPECT_LE(loaded->mesh.vertexCount(), *row.vertices);
    return;
  }

  const std::optional<ErrorCode> code = errorCodeFromName(row.expect);
  ASSERT_TRUE(code) << "manifest: unknown expect '" << row.expect << "' for " << row.file;
  Result<LoadedMesh> loaded = loadMesh(path);
  ASSERT_FALSE(loaded.ok()) << name << " loaded, but must fail with " << row.expect << " ("
                            << row.note << ")";
  EXPECT_EQ(std::string(errorCodeName(loaded.error().code)), std::string(errorCodeName(*code)))
      << loaded.error().message << "\nwhy it must be " << row.expect << ": " << row.note;
  EXPECT_NE(loaded.error().message.find(name), std::string::npos)
      << "the message does not name the file: " << loaded.error().message;

  LoadReport report;
  Result<RawMesh> raw = readRawMesh(path, {}, &report);
  if (row.vertices) {
    // The file parses (points only) and fails only when finalized: the raw counts must match.
    ASSERT_TRUE(raw.ok()) << raw.error().message;
    EXPECT_EQ(report.vertices, *row.vertices);
    EXPECT_EQ(report.triangles, row.triangles.value_or(0));
    if (row.extent) expectExtentMatches(rawExtent(*raw), *row.extent);
  } else if (*code != ErrorCode::kEmpty) {
    // A parse error or an unsupported feature is found while reading, before finalizing.
    ASSERT_FALSE(raw.ok()) << name << " parsed, but must fail with " << row.expect;
    EXPECT_EQ(std::string(errorCodeName(raw.error().code)), std::string(errorCodeName(*code)))
        << raw.error().message;
  }
}

std::string paramName(const ::testing::TestParamInfo<DevFile>& param_info) {
  return testName(param_info.param);
}

INSTANTIATE_TEST_SUITE_P(Manifest, DevCollectionFile, ::testing::ValuesIn(readManifest()),
                         paramName);

// The manifest holds the collections of docs/DATA.md with their sizes, so a truncated or
// mis-edited manifest fails here instead of silently testing fewer files.
TEST(DevCollectionManifest, HasEveryCollectionWithItsSize) {
  const std::vector<DevFile> rows = readManifest();
  ASSERT_TRUE(rows.front().manifest_error.empty()) << rows.front().manifest_error;
  std::map<std::string, int> count;
  std::set<std::string> names;
  for (const DevFile& row : rows) {
    ++count[row.collection];
    EXPECT_TRUE(names.insert(row.collection + "/" + row.file).second) << "duplicate " << row.file;
    if (row.expect != "ok") {
      EXPECT_TRUE(errorCodeFromName(row.expect)) << row.file << ": expect '" << row.expect << "'";
    }
  }
  const std::map<std::string, int> expected = {
      {"chairs", 10}, {"cars", 10},      {"buildings", 14},           {"bottles_vases", 10},
      {"mixed", 16},  {"cad_parts", 16}, {"limitations_organic", 11}, {"format_robustness", 33}};
  EXPECT_EQ(count, expected);
}

// The bundled default collection (scenes/default, in git) must always load: it is what the
// README's main job runs on without a download. Each model is also a chairs row of the manifest
// with the same bytes of geometry, so its counts must match that row.
TEST(DefaultScenes, EveryBundledModelLoads) {
  ASSERT_TRUE(fs::is_directory(kDefaultScenesDir)) << kDefaultScenesDir;
  std::map<std::string, DevFile> chairs;
  for (const DevFile& row : readManifest()) {
    if (row.collection == "chairs") chairs[row.file] = row;
  }
  int models = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(kDefaultScenesDir)) {
    const std::optional<MeshFormat> format = formatFromName(lowerExtension(entry.path()));
    if (!entry.is_regular_file() || !format) continue;
    ++models;
    SCOPED_TRACE(entry.path().string());
    Result<LoadedMesh> loaded = loadMesh(entry.path());
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_GT(loaded->mesh.triangleCount(), 0u);
    const auto row = chairs.find(entry.path().filename().string());
    ASSERT_NE(row, chairs.end()) << "not a chairs row of the manifest";
    EXPECT_EQ(loaded->report.vertices, *row->second.vertices);
    EXPECT_EQ(loaded->report.triangles, *row->second.triangles);
  }
  EXPECT_EQ(models, 4) << "scenes/default should hold the 4 chairs listed in scenes/CREDITS.md";
}

}  // namespace
}  // namespace coab::mesh
