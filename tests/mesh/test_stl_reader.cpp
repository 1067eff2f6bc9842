// Tests of the STL reader (engine/mesh/src/stl_reader.cpp) through the public parseRawMesh().
//
// The meshes are a corner tetrahedron (4 facets) and single triangles, small enough to check by
// reading the test. STL stores 3 positions per facet and the reader does not weld them, so a
// mesh of F facets has 3 F positions and triangle f is (3f, 3f+1, 3f+2). Binary files are built
// here byte by byte in little-endian order (the order the format prescribes), independent of the
// host.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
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

Result<RawMesh> parseStl(std::string_view bytes, const coab::mesh::LoadOptions& options = {}) {
  return coab::mesh::parseRawMesh(bytes, "test.stl", MeshFormat::kStl, {}, options);
}

// The unit outward normal of each face of the corner tetrahedron (kTetraTriangles order).
const std::vector<glm::vec3> kTetraNormals = {
    {0, 0, -1}, {0, -1, 0}, {-1, 0, 0}, {0.57735027f, 0.57735027f, 0.57735027f}};

// What the reader must return for the tetrahedron: 3 positions per facet, as stored.
std::vector<glm::vec3> tetraSoupPositions() {
  std::vector<glm::vec3> positions;
  for (const glm::uvec3& f : kTetraTriangles) {
    for (int k = 0; k < 3; ++k)
      positions.push_back(kTetraPositions[f[k]]);
  }
  return positions;
}

std::vector<glm::uvec3> soupTriangles(std::uint32_t facets) {
  std::vector<glm::uvec3> triangles;
  for (std::uint32_t f = 0; f < facets; ++f)
    triangles.push_back({3 * f, 3 * f + 1, 3 * f + 2});
  return triangles;
}

void putLe(std::string& out, std::uint64_t bits, int size) {
  for (int i = 0; i < size; ++i)
    out.push_back(static_cast<char>((bits >> (8 * i)) & 0xffu));
}

void putFloat(std::string& out, float value) {
  putLe(out, std::bit_cast<std::uint32_t>(value), 4);
}

struct Facet {
  glm::vec3 normal;
  glm::vec3 v[3];
};

// A binary STL: the header text padded with spaces to 80 bytes, the count, 50 bytes per facet.
std::string binaryStl(std::string_view header, const std::vector<Facet>& facets) {
  std::string out(header.substr(0, 80));
  out.resize(80, ' ');
  putLe(out, facets.size(), 4);
  for (const Facet& f : facets) {
    for (int k = 0; k < 3; ++k)
      putFloat(out, f.normal[k]);
    for (const glm::vec3& v : f.v) {
      for (int k = 0; k < 3; ++k)
        putFloat(out, v[k]);
    }
    putLe(out, 0, 2);  // attribute byte count
  }
  return out;
}

std::vector<Facet> tetraFacets() {
  std::vector<Facet> facets;
  for (std::size_t i = 0; i < kTetraTriangles.size(); ++i) {
    const glm::uvec3& f = kTetraTriangles[i];
    facets.push_back(
        {kTetraNormals[i], {kTetraPositions[f.x], kTetraPositions[f.y], kTetraPositions[f.z]}});
  }
  return facets;
}

const Facet kTriangle = {{0, 0, 1}, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}};

const char* const kAsciiTriangle =
    "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n"
    "      vertex 0 1 0\n    endloop\n  endfacet\n";

TEST(StlReader, ReadsTheAsciiTetrahedronWithoutWelding) {
  // tetra_ascii.stl lists the 4 faces of the tetrahedron: 12 positions (each corner appears
  // in 3 facets) and 4 triangles.
  Result<RawMesh> mesh = parseStl(readData("good/stl/tetra_ascii.stl"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, tetraSoupPositions());
  EXPECT_EQ(mesh->triangles, soupTriangles(4));
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(StlReader, BinaryFilesOnDiskAreTheBytesBuiltHereEvenWithASolidHeader) {
  // Both files are 84 + 50 * 4 = 284 bytes. The second header starts with "solid", as many
  // binary exporters write; the size rule makes it binary anyway.
  const std::string plain = readData("good/stl/tetra_binary.stl");
  const std::string solid = readData("good/stl/tetra_binary_solid_header.stl");
  EXPECT_EQ(plain, binaryStl("binary corner tetrahedron", tetraFacets()));
  EXPECT_EQ(solid, binaryStl("solid corner_tetrahedron (binary, whose header starts with solid)",
                             tetraFacets()));
  for (const std::string* bytes : {&plain, &solid}) {
    ASSERT_EQ(bytes->size(), 284u);
    Result<RawMesh> mesh = parseStl(*bytes);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    EXPECT_EQ(mesh->positions, tetraSoupPositions());
    EXPECT_EQ(mesh->triangles, soupTriangles(4));
    EXPECT_TRUE(mesh->warnings.empty());
  }
}

TEST(StlReader, SeveralSolidsAndKeywordsInAnyCase) {
  // two_solids_mixed_case.stl: "solid first" with one facet, then "SOLID second one" with one
  // facet in upper and mixed case: 2 facets, 6 positions in file order.
  Result<RawMesh> mesh = parseStl(readData("good/stl/two_solids_mixed_case.stl"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},
                                            {2, 0, 0}, {3, 0, 0}, {2, 1.5f, 0}};
  EXPECT_EQ(mesh->positions, positions);
  EXPECT_EQ(mesh->triangles, soupTriangles(2));
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(StlReader, MissingFinalEndsolidIsAWarning) {
  Result<RawMesh> mesh = parseStl(std::string("solid s\n") + kAsciiTriangle);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 1u);
  ASSERT_EQ(mesh->warnings.size(), 1u);
  EXPECT_THAT(mesh->warnings[0], HasSubstr("missing final 'endsolid'"));
}

TEST(StlReader, LeadingWhitespaceAndAnEmptySolidAreFine) {
  // Blank lines before "solid" are allowed; a solid with no facet adds nothing, so the file has
  // 1 facet.
  Result<RawMesh> mesh = parseStl(std::string("\n  \r\nsolid empty\nendsolid empty\nsolid one\n") +
                                  kAsciiTriangle + "endsolid one\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles, soupTriangles(1));
}

TEST(StlReader, NonFiniteFacetNormalsAreOneWarning) {
  // Normals are recomputed from the vertices, so bad ones only warrant a warning; the geometry
  // is intact. Ascii: two facets with "nan" and "inf" normals; binary: one NaN normal.
  std::string ascii = "solid s\n" + std::string(kAsciiTriangle) + kAsciiTriangle + "endsolid s\n";
  ascii.replace(ascii.find("normal 0 0 1"), 12, "normal nan 0 0");
  ascii.replace(ascii.rfind("normal 0 0 1"), 12, "normal 0 inf 0");
  Result<RawMesh> mesh = parseStl(ascii);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 2u);
  ASSERT_EQ(mesh->warnings.size(), 1u);
  EXPECT_THAT(mesh->warnings[0], HasSubstr("2 facet normal(s) are not finite"));

  Facet bad = kTriangle;
  bad.normal.y = std::numeric_limits<float>::quiet_NaN();
  Result<RawMesh> binary = parseStl(binaryStl("b", {kTriangle, bad}));
  ASSERT_TRUE(binary.ok()) << binary.error().message;
  EXPECT_EQ(binary->positions.size(), 6u);
  ASSERT_EQ(binary->warnings.size(), 1u);
  EXPECT_THAT(binary->warnings[0], HasSubstr("1 facet normal(s) are not finite"));
}

TEST(StlReader, ZeroFacetsAreNotAnErrorForTheReader) {
  // 84 bytes with n = 0 satisfy the size rule; an ascii solid may be empty. Both give 0
  // triangles; the finalizer reports "no triangles".
  Result<RawMesh> binary = parseStl(binaryStl("nothing", {}));
  ASSERT_TRUE(binary.ok()) << binary.error().message;
  EXPECT_TRUE(binary->positions.empty());
  Result<RawMesh> ascii = parseStl("solid nothing\nendsolid nothing\n");
  ASSERT_TRUE(ascii.ok()) << ascii.error().message;
  EXPECT_TRUE(ascii->positions.empty());
}

TEST(StlReader, PositionsOverMaxElementsAreRefusedBeforeReading) {
  // 4 facets need 12 positions; with a bound of 11 that is over the limit, in both encodings.
  coab::mesh::LoadOptions options;
  options.max_elements = 11;
  for (const char* file : {"good/stl/tetra_binary.stl", "good/stl/tetra_ascii.stl"}) {
    SCOPED_TRACE(file);
    Result<RawMesh> mesh = parseStl(readData(file), options);
    ASSERT_FALSE(mesh.ok());
    EXPECT_EQ(mesh.error().code, ErrorCode::kLimitExceeded);
    EXPECT_THAT(mesh.error().message, HasSubstr("4 facets need 12 vertices, over the limit of 11"));
  }
}

// --- the crafted bad-file corpus: tests/data/bad/stl (README.md there lists each file's rule) ---

constexpr ErrorCode kParse = ErrorCode::kParseError;

const BadFile kBadFiles[] = {
    {"empty.stl", ErrorCode::kEmpty, "file is empty"},
    {"too_small.stl", kParse, "too small for a binary STL: 17 bytes, a binary STL has at least 84"},
    {"garbage.stl", kParse, "binary STL size mismatch: it declares 1818846752 triangles"},
    {"size_mismatch.stl", kParse,
     "it declares 2 triangles, which needs 84 + 50 * 2 = 184 bytes, but the file has 191 bytes"},
    {"size_mismatch_solid_header.stl", kParse,
     "starts with 'solid' but has NUL bytes, so it is not an ascii STL; as a binary STL it "
     "declares 3 triangles, which needs 84 + 50 * 3 = 234 bytes, but the file has 184 bytes"},
    {"nan_vertex_binary.stl", kParse,
     "byte offset 158: facet 1, vertex 1: coordinate nan is not finite"},
    {"inf_vertex_binary.stl", kParse,
     "byte offset 128: facet 0, vertex 2: coordinate -inf is not finite"},
    {"nan_vertex_ascii.stl", kParse, "line 5: facet 0, vertex 1: coordinate 'NaN' is not finite"},
    {"inf_vertex_ascii.stl", kParse, "line 6: facet 0, vertex 2: coordinate 'inf' is not finite"},
    {"bad_number_ascii.stl", kParse,
     "line 6: facet 0, vertex 2: coordinate 'blah' is not a number"},
    {"bad_normal_ascii.stl", kParse, "line 2: facet 0: normal component 'up' is not a number"},
    {"two_vertices.stl", kParse, "line 6: facet 0: expected 'vertex', found 'endloop'"},
    {"four_vertices.stl", kParse, "line 7: facet 0: expected 'endloop', found 'vertex'"},
    {"missing_outer_loop.stl", kParse, "line 3: facet 0: expected 'outer', found 'vertex'"},
    {"unknown_keyword.stl", kParse, "line 2: expected 'facet' or 'endsolid', found 'facett'"},
    {"garbage_after_endsolid.stl", kParse,
     "line 10: expected 'solid' or the end of the file after 'endsolid', found 'trailing'"},
    {"truncated_ascii.stl", kParse, "facet 1: expected 'vertex', found the end of the file"},
};

class StlBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(StlBadFile, IsRejectedWithItsCodeAndMessage) {
  // Each file breaks exactly the rule its README line names; the message must say so.
  expectRejected(GetParam(), "bad/stl", MeshFormat::kStl);
}

INSTANTIATE_TEST_SUITE_P(Corpus, StlBadFile, ::testing::ValuesIn(kBadFiles), badFileTestName);

TEST(StlBadCorpus, EveryFileIsTestedAndListedInTheReadme) {
  // A file added to the folder without a row above (or a README line) would go untested.
  expectCorpusIsCovered("bad/stl", kBadFiles);
}

// --- robustness: truncations and random mutations of every good sample ---

std::vector<std::pair<std::string, std::string>> goodSamples() {
  auto samples = readSamples("good/stl", ".stl");
  return samples;
}

TEST(StlRobustness, EveryTruncationIsOkOrAnError) {
  // A cut binary file breaks the size rule; a cut ascii file may lose only its endsolid (a
  // warning) or must be an error. The result obeys the RawMesh contract either way.
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectTruncationsOkOrError(bytes, [](std::string_view b) { return parseStl(b); });
  }
}

TEST(StlRobustness, RandomByteMutationsAreOkOrAnError) {
  // 300 mutants per sample, 1 to 4 bytes replaced by random values, fixed seed. Mutating the
  // count at byte 80 of a binary file exercises the size rule.
  std::mt19937 rng(20121128);
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectMutationsOkOrError(bytes, rng, 300, [](std::string_view b) { return parseStl(b); });
  }
}

}  // namespace
