// Shared by the reader tests (test_*_reader.cpp): test data access, the RawMesh contract, the
// crafted bad-file corpus check, and the truncation / mutation robustness loops.
#pragma once

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <random>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "coab/core/file_io.h"
#include "coab/mesh/mesh_io.h"

namespace coab::mesh::test_support {

inline const std::filesystem::path kDataDir = COAB_TEST_DATA_DIR;

// The corner tetrahedron used by the samples: the origin and the unit points on the axes, each
// face wound so that its normal points away from the fourth corner.
inline const std::vector<glm::vec3> kTetraPositions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
inline const std::vector<glm::uvec3> kTetraTriangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

// The unit cube of the quad samples: corners in this order, six quads (a b c d) that fan into
// (a b c) (a c d), in file order.
inline const std::vector<glm::vec3> kCubeCorners = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                                    {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
inline const std::vector<glm::uvec3> kCubeFanTriangles = {
    {0, 3, 2}, {0, 2, 1}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
    {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};

// The bytes of a file under tests/data (or an absolute path); an empty string and a test
// failure when it cannot be read.
inline std::string readData(const std::filesystem::path& relative) {
  Result<std::string> bytes = readFile(kDataDir / relative);
  EXPECT_TRUE(bytes.ok()) << (kDataDir / relative);
  return bytes.ok() ? bytes.value() : std::string();
}

// What every reader promises of a mesh it returns: finite coordinates, indices in range.
inline void expectContract(const RawMesh& mesh) {
  for (const glm::vec3& p : mesh.positions) {
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  }
  for (const glm::uvec3& t : mesh.triangles) {
    ASSERT_LT(t.x, mesh.positions.size());
    ASSERT_LT(t.y, mesh.positions.size());
    ASSERT_LT(t.z, mesh.positions.size());
  }
}

// One row of a crafted bad-file table: the file under tests/data/bad/<fmt>/, the error code it
// must give and a substring of the message.
struct BadFile {
  const char* file;
  ErrorCode code;
  const char* message;
};

// gtest parameter names from the file names ("bad.ply" -> "bad_ply").
inline std::string badFileTestName(const ::testing::TestParamInfo<BadFile>& info) {
  std::string name = info.param.file;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

// Parses tests/data/<folder>/<bad.file> as `format` and checks the error: its code, the
// substring, and the "<file>: <format>: " prefix the dispatcher adds.
inline void expectRejected(const BadFile& bad, const std::filesystem::path& folder,
                           MeshFormat format, const std::filesystem::path& base_dir = {}) {
  Result<RawMesh> mesh = parseRawMesh(readData(folder / bad.file), bad.file, format, base_dir, {});
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().code, bad.code) << mesh.error().message;
  EXPECT_THAT(mesh.error().message, ::testing::HasSubstr(bad.message));
  const std::string prefix = std::string(bad.file) + ": " + std::string(formatName(format)) + ": ";
  EXPECT_EQ(mesh.error().message.rfind(prefix, 0), 0u) << mesh.error().message;
}

// The files of tests/data/<folder> with extension `ext` (".ply"), as (name, bytes), by name.
inline std::vector<std::pair<std::string, std::string>> readSamples(
    const std::filesystem::path& folder, const std::string& ext) {
  std::vector<std::pair<std::string, std::string>> samples;
  for (const auto& entry : std::filesystem::directory_iterator(kDataDir / folder)) {
    if (entry.path().extension() != ext) continue;
    samples.emplace_back(entry.path().filename().string(), readData(entry.path()));
  }
  std::sort(samples.begin(), samples.end());
  return samples;
}

// Every file in `folder` (relative to tests/data) has a row in `rows` and a line in the folder's
// README.md, and every row names a file that exists: a file added without a row would go
// untested.
inline void expectCorpusIsCovered(const std::filesystem::path& folder,
                                  std::span<const BadFile> rows) {
  const std::string readme = readData(folder / "README.md");
  std::set<std::string> tested;
  for (const BadFile& bad : rows)
    tested.insert(bad.file);
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kDataDir / folder)) {
    const std::string name = entry.path().filename().string();
    if (name == "README.md") continue;
    ++files;
    EXPECT_TRUE(tested.count(name)) << name << " has no test row";
    EXPECT_THAT(readme, ::testing::HasSubstr("`" + name + "`")) << name << " is not in README.md";
  }
  EXPECT_EQ(files, tested.size()) << "a test row names a file that does not exist";
}

// Parses every proper prefix of `bytes` with `parse` (a callable taking std::string_view and
// returning Result<RawMesh>): each must be ok-or-error, and an ok result obeys the contract.
// Each prefix is a copy, so AddressSanitizer sees its true end.
template <typename Parse>
void expectTruncationsOkOrError(const std::string& bytes, Parse parse) {
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    const std::string prefix = bytes.substr(0, length);
    Result<RawMesh> mesh = parse(prefix);
    if (mesh.ok()) expectContract(mesh.value());
  }
}

// `trials` mutants of `bytes`, each with 1 to 4 bytes replaced by random values drawn from
// `rng`: each must be ok-or-error, and an ok result obeys the contract.
template <typename Parse>
void expectMutationsOkOrError(const std::string& bytes, std::mt19937& rng, int trials,
                              Parse parse) {
  if (bytes.empty()) return;
  for (int trial = 0; trial < trials; ++trial) {
    std::string mutant = bytes;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      mutant[rng() % mutant.size()] = static_cast<char>(rng() & 0xff);
    }
    Result<RawMesh> mesh = parse(mutant);
    if (mesh.ok()) expectContract(mesh.value());
  }
}

}  // namespace coab::mesh::test_support
