// Tests of the OFF reader (engine/mesh/src/off_reader.cpp) through the public parseRawMesh().
//
// The meshes are small and made by hand so that every expected count and coordinate can be
// checked by reading the test: a corner tetrahedron (4 vertices, 4 triangles), a unit cube of
// quads (8 vertices, 6 quads = 12 triangles) and a pentagon (one 5-gon = 3 fan triangles).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "coab/core/file_io.h"
#include "coab/mesh/mesh_io.h"
#include "mesh/reader_test_support.h"

namespace {

using namespace coab::mesh::test_support;  // NOLINT: test helpers

using coab::ErrorCode;
using coab::Result;
using coab::mesh::MeshFormat;
using coab::mesh::RawMesh;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

Result<RawMesh> parseOff(std::string_view bytes, const coab::mesh::LoadOptions& options = {}) {
  return coab::mesh::parseRawMesh(bytes, "test.off", MeshFormat::kOff, {}, options);
}

TEST(OffReader, ReadsTheTetrahedron) {
  // tetra.off lists kTetraPositions and kTetraTriangles literally (with comments and NEdges 6).
  Result<RawMesh> mesh = parseOff(readData("good/off/tetra.off"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, kTetraPositions);
  EXPECT_EQ(mesh->triangles, kTetraTriangles);
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(OffReader, ReadsTheColoredCubeOfQuads) {
  // cube_colors.off: COFF with the counts on the keyword line, an RGBA color after each vertex,
  // a blank line and comments among the vertices, and colors after some faces' indices. The
  // corners come out in file order; each quad (a b c d) fans into (a b c) (a c d).
  Result<RawMesh> mesh = parseOff(readData("good/off/cube_colors.off"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, kCubeCorners);
  EXPECT_EQ(mesh->triangles, kCubeFanTriangles);
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(OffReader, ReadsTheCrlfPentagonWithNormalsAsAFan) {
  // pentagon_normals_crlf.off: NOFF (a normal after each x y z), CRLF line ends, one 5-gon.
  // The fan of (0 1 2 3 4) is (0 1 2) (0 2 3) (0 3 4); the coordinates are exact binary
  // fractions, so they compare equal.
  Result<RawMesh> mesh = parseOff(readData("good/off/pentagon_normals_crlf.off"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const std::vector<glm::vec3> corners = {
      {1, 0, 0}, {0.25f, 0.75f, 0}, {-0.75f, 0.5f, 0}, {-0.75f, -0.5f, 0}, {0.25f, -0.75f, 0}};
  EXPECT_EQ(mesh->positions, corners);
  EXPECT_EQ(mesh->triangles, (std::vector<glm::uvec3>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}}));
}

TEST(OffReader, AcceptsEveryVertexDataPrefix) {
  // ST, C and N only add values after x y z on vertex lines, which the reader ignores; each
  // keyword with 4 extra values per vertex must give the tetrahedron.
  for (const char* keyword : {"OFF", "STOFF", "COFF", "NOFF", "CNOFF", "STCNOFF"}) {
    SCOPED_TRACE(keyword);
    std::string file = std::string(keyword) + "\n4 4 0\n";
    for (const glm::vec3& p : kTetraPositions) {
      file += std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) +
              " 0.5 0.5 0.5 1\n";
    }
    for (const glm::uvec3& t : kTetraTriangles) {
      file +=
          "3 " + std::to_string(t.x) + " " + std::to_string(t.y) + " " + std::to_string(t.z) + "\n";
    }
    Result<RawMesh> mesh = parseOff(file);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    EXPECT_EQ(mesh->positions, kTetraPositions);
    EXPECT_EQ(mesh->triangles, kTetraTriangles);
  }
}

TEST(OffReader, EdgeCountMayBeMissingAndCountsMayShareTheKeywordLine) {
  // "OFF 3 1" holds NVertices NFaces and no NEdges: one triangle.
  Result<RawMesh> mesh = parseOff("OFF 3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 3u);
  EXPECT_EQ(mesh->triangles, (std::vector<glm::uvec3>{{0, 1, 2}}));
}

TEST(OffReader, FacesWithFewerThanThreeCornersAreSkippedInOneWarning) {
  // Faces of 0, 1 and 2 corners give no triangle; the last one gives one. One warning counts 3.
  Result<RawMesh> mesh = parseOff("OFF\n3 4 0\n0 0 0\n1 0 0\n0 1 0\n0\n1 2\n2 0 1\n3 0 1 2\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles, (std::vector<glm::uvec3>{{0, 1, 2}}));
  ASSERT_EQ(mesh->warnings.size(), 1u);
  EXPECT_THAT(mesh->warnings[0], HasSubstr("skipped 3 face(s) with fewer than 3 corners"));
}

TEST(OffReader, VerticesWithoutFacesAreNotAnErrorForTheReader) {
  // Two vertices and NFaces 0: the reader returns them; the finalizer reports "no triangles".
  Result<RawMesh> mesh = parseOff("OFF\n2 0 0\n0 0 0\n1 2 3\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{0, 0, 0}, {1, 2, 3}}));
  EXPECT_TRUE(mesh->triangles.empty());
}

TEST(OffReader, TextAfterTheLastFaceIsAWarning) {
  Result<RawMesh> mesh = parseOff("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 1u);
  ASSERT_EQ(mesh->warnings.size(), 1u);
  EXPECT_THAT(mesh->warnings[0], HasSubstr("line 7: text after the last face ignored"));
}

TEST(OffReader, VertexCountOverMaxElementsIsRefusedBeforeReading) {
  coab::mesh::LoadOptions options;
  options.max_elements = 3;  // the tetrahedron declares 4 vertices
  Result<RawMesh> mesh = parseOff(readData("good/off/tetra.off"), options);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().code, ErrorCode::kLimitExceeded);
  EXPECT_THAT(mesh.error().message, HasSubstr("declares 4 vertices, over the limit of 3"));
}

// --- the crafted bad-file corpus: tests/data/bad/off (README.md there lists each file's rule) ---

constexpr ErrorCode kParse = ErrorCode::kParseError;
constexpr ErrorCode kUnsupported = ErrorCode::kUnsupported;

const BadFile kBadFiles[] = {
    {"empty.off", ErrorCode::kEmpty, "file is empty"},
    {"only_comments.off", kParse, "no OFF keyword"},
    {"not_off.off", kParse, "line 1: expected the keyword [ST][C][N][4][n]OFF, found 'OFX'"},
    {"garbage.off", kParse, "line 1: expected the keyword [ST][C][N][4][n]OFF"},
    {"4off.off", kUnsupported, "4-D vertices (the '4' prefix) are not supported"},
    {"noff.off", kUnsupported, "n-dimensional vertices (the 'n' prefix) are not supported"},
    {"off_binary.off", kUnsupported, "binary OFF ('OFF BINARY') is not supported"},
    {"missing_counts.off", kParse, "file ends after the OFF keyword"},
    {"bad_counts.off", kParse, "line 2: face count 'x' is not a non-negative integer"},
    {"negative_count.off", kParse, "line 2: vertex count '-3' is not a non-negative integer"},
    {"too_many_counts.off", kParse, "line 2: expected 'NVertices NFaces NEdges', found '3 1 0 7'"},
    {"count_over_size.off", kParse,
     "declares 1000000 vertices and 1 faces, which need at least 6000002 bytes, but only 26"},
    {"face_count_over_size.off", kParse,
     "declares 3 vertices and 4000000000 faces, which need at least 8000000018 bytes"},
    {"truncated_vertices.off", kParse, "file ends after 3 of 4 vertices"},
    {"truncated_faces.off", kParse, "file ends after 1 of 2 faces"},
    {"short_vertex_line.off", kParse, "line 4: vertex 1: expected 3 coordinates, found 2"},
    {"nan_coordinate.off", kParse, "line 4: vertex 1: coordinate 'nan' is not finite"},
    {"inf_coordinate.off", kParse, "line 5: vertex 2: coordinate 'inf' is not finite"},
    {"coordinate_out_of_range.off", kParse, "line 5: vertex 2: coordinate '1e39' is out of range"},
    {"bad_coordinate.off", kParse, "line 4: vertex 1: coordinate '1,5' is not a number"},
    {"index_out_of_range.off", kParse,
     "line 6: face 0, corner 2: index 3 is out of range (3 vertices)"},
    {"negative_index.off", kParse, "line 6: face 0, corner 1: negative index -1"},
    {"bad_index.off", kParse, "line 6: face 0, corner 2: index 'two' is not an integer"},
    {"face_missing_indices.off", kParse, "line 6: face 0: expected 4 indices, found 3"},
    {"bad_face_count.off", kParse, "line 6: face 0: corner count '-3' is not a non-negative"},
};

class OffBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(OffBadFile, IsRejectedWithItsCodeAndMessage) {
  // Each file breaks exactly the rule its README line names; the message must say so.
  expectRejected(GetParam(), "bad/off", MeshFormat::kOff);
}

INSTANTIATE_TEST_SUITE_P(Corpus, OffBadFile, ::testing::ValuesIn(kBadFiles), badFileTestName);

TEST(OffBadCorpus, EveryFileIsTestedAndListedInTheReadme) {
  // A file added to the folder without a row above (or a README line) would go untested.
  expectCorpusIsCovered("bad/off", kBadFiles);
}

// --- robustness: truncations and random mutations of every good sample ---

std::vector<std::pair<std::string, std::string>> goodSamples() {
  auto samples = readSamples("good/off", ".off");
  return samples;
}

TEST(OffRobustness, EveryTruncationIsOkOrAnError) {
  // A prefix of a valid file may still be valid (a cut in a trailing comment) or must be an
  // error; either way the result obeys the RawMesh contract. ASan/UBSan runs catch overreads.
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectTruncationsOkOrError(bytes, [](std::string_view b) { return parseOff(b); });
  }
}

TEST(OffRobustness, RandomByteMutationsAreOkOrAnError) {
  // 300 mutants per sample, 1 to 4 bytes replaced by random values, fixed seed.
  std::mt19937 rng(20121128);
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectMutationsOkOrError(bytes, rng, 300, [](std::string_view b) { return parseOff(b); });
  }
}

}  // namespace
