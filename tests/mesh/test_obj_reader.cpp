// Tests of the OBJ reader (engine/mesh/src/obj_reader.cpp) through the public parseRawMesh().
//
// The meshes are small and made by hand so that every expected count and coordinate can be
// checked by reading the test: a unit cube of quads (8 vertices, 6 quads = 12 fan triangles), two
// squares addressed with relative indices, a pentagon (one 5-gon = 3 fan triangles) and a file
// of things the reader skips with a warning. OBJ indices are 1-based; RawMesh indices 0-based.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "coab/core/file_io.h"
#include "coab/mesh/mesh_io.h"
#include "mesh/reader_test_support.h"

namespace {

using namespace coab::mesh::test_support;  // NOLINT: test helpers

using coab::ErrorCode;
using coab::Result;
using coab::mesh::MeshFormat;
using coab::mesh::RawMesh;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

Result<RawMesh> parseObj(std::string_view bytes, const coab::mesh::LoadOptions& options = {}) {
  return coab::mesh::parseRawMesh(bytes, "test.obj", MeshFormat::kObj, {}, options);
}

TEST(ObjReader, ReadsTheUnitCubeOfQuads) {
  // cube_quads.obj: the corners in kCubeCorners order, then 6 quads a b c d in the four corner
  // forms (v/vt/vn, v//vn, v/vt, v), among o/g/s/usemtl/vt/vn records and an mtllib naming a
  // file that does not exist. Each quad fans into (a b c) (a c d), minus 1 for 0-based indices.
  Result<RawMesh> mesh = parseObj(readData("good/obj/cube_quads.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, kCubeCorners);
  EXPECT_EQ(mesh->triangles, kCubeFanTriangles);
  EXPECT_TRUE(mesh->warnings.empty()) << mesh->warnings.front();
}

TEST(ObjReader, FanTriangulationKeepsTheQuadsWinding) {
  // The file's quads are wound counter-clockwise seen from outside, and the fan keeps each
  // polygon's winding, so every triangle's normal must point away from the cube's centre. This
  // checks the fan rule independently of the literal triangle list above.
  Result<RawMesh> mesh = parseObj(readData("good/obj/cube_quads.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const glm::vec3 centre(0.5f);
  for (const glm::uvec3& t : mesh->triangles) {
    const glm::vec3 a = mesh->positions[t.x];
    const glm::vec3 b = mesh->positions[t.y];
    const glm::vec3 c = mesh->positions[t.z];
    const glm::vec3 normal = glm::cross(b - a, c - a);
    EXPECT_GT(glm::dot(normal, (a + b + c) / 3.0f - centre), 0.0f);
  }
}

TEST(ObjReader, HonoursRelativeIndices) {
  // negative_indices.obj: "f -4 -3 -2 -1" right after vertices 1-4 means vertices 1 2 3 4 (0-based
  // 0 1 2 3); the same after vertices 5-8 means 4 5 6 7. The last face "f 1 -3 -1" resolves -3
  // and -1 against the 8 vertices defined by then: vertices 6 and 8, 0-based 5 and 7.
  Result<RawMesh> mesh = parseObj(readData("good/obj/negative_indices.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->positions.size(), 8u);
  EXPECT_EQ(mesh->positions[4], glm::vec3(0, 0, 2));
  const std::vector<glm::uvec3> triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}, {0, 5, 7}};
  EXPECT_EQ(mesh->triangles, triangles);
}

TEST(ObjReader, ReadsCrlfTabsSignsAndExponents) {
  // pentagon_crlf.obj: CRLF endings, tabs and leading blanks, and the coordinates written as
  // "+1", ".5", "5e-1", "0.5E0", "-.809017", "+0.5", "50.e-2", plus a w component on vertex 5.
  // Every z is 0.5. One 5-gon fans into (1 2 3) (1 3 4) (1 4 5), 0-based below.
  Result<RawMesh> mesh = parseObj(readData("good/obj/pentagon_crlf.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const std::vector<glm::vec3> positions = {{1.0f, 0.0f, 0.5f},
                                            {0.309017f, 0.951057f, 0.5f},
                                            {-0.809017f, 0.587785f, 0.5f},
                                            {-0.809017f, -0.587785f, 0.5f},
                                            {0.309017f, -0.951057f, 0.5f}};
  ASSERT_EQ(mesh->positions.size(), positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    // tinyobjloader's own decimal conversion may differ from correct rounding by an ulp.
    EXPECT_NEAR(mesh->positions[i].x, positions[i].x, 1e-6f) << i;
    EXPECT_NEAR(mesh->positions[i].y, positions[i].y, 1e-6f) << i;
    EXPECT_EQ(mesh->positions[i].z, 0.5f) << i;
  }
  EXPECT_THAT(mesh->triangles,
              ElementsAre(glm::uvec3(0, 1, 2), glm::uvec3(0, 2, 3), glm::uvec3(0, 3, 4)));
}

TEST(ObjReader, WarnsOncePerKindWithACountAndTheFirstLine) {
  // warnings.obj: the triangle on line 5 is kept. "f 1 2" (line 6) and a bare "f" (line 7) are
  // faces with fewer than 3 corners; "l" (line 8) and "p" (line 9) are line and point elements.
  Result<RawMesh> mesh = parseObj(readData("good/obj/warnings.obj"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 3u);
  EXPECT_THAT(mesh->triangles, ElementsAre(glm::uvec3(0, 1, 2)));
  EXPECT_THAT(mesh->warnings,
              ElementsAre("faces with fewer than 3 corners ignored: 2 (first at line 6)",
                          "line and point elements ('l', 'p') ignored: 2 (first at line 8)"));
}

TEST(ObjReader, EmptyInputAndVerticesWithoutFacesAreNotErrors) {
  // The reader reports what is there; finalization decides that no triangles is kEmpty.
  Result<RawMesh> empty = parseObj("");
  ASSERT_TRUE(empty.ok()) << empty.error().message;
  EXPECT_TRUE(empty->positions.empty());
  EXPECT_TRUE(empty->triangles.empty());

  Result<RawMesh> cloud = parseObj("# three points\nv 0 0 0\nv 1 2 3\nv -1 -2 -3\n");
  ASSERT_TRUE(cloud.ok()) << cloud.error().message;
  EXPECT_EQ(cloud->positions.size(), 3u);
  EXPECT_TRUE(cloud->triangles.empty());
  EXPECT_TRUE(cloud->warnings.empty());
}

TEST(ObjReader, AcceptsForwardReferencesWithinTheFinalVertexCount) {
  // Absolute indices are checked against the file's final vertex count: the face may come first.
  Result<RawMesh> mesh = parseObj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_THAT(mesh->triangles, ElementsAre(glm::uvec3(0, 1, 2)));
}

TEST(ObjReader, NeverReadsMaterialFiles) {
  // mtllib may name any path; materials are not geometry and no file is opened (the custom
  // MaterialReader reports success without reading), so nothing is reported either.
  Result<RawMesh> mesh = parseObj(
      "mtllib /etc/passwd ../../../secret.mtl\nusemtl anything\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
      "f 1 2 3\n");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 1u);
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(ObjReader, AFaceWithAHundredThousandCornersFansCompletely) {
  // tinyobjloader's LoadObj() would store this face's corner count as 100000 % 256 = 160 (an
  // unsigned char); the callback API used here sees all corners: n - 2 = 99998 triangles, each
  // (0, k, k + 1). A quadratic algorithm would take minutes; the bound below is generous.
  constexpr int kCorners = 100000;
  std::string obj;
  for (int i = 0; i < kCorners; ++i) {
    const double angle = 2.0 * 3.14159265358979 * i / kCorners;
    obj += "v " + std::to_string(std::cos(angle)) + " " + std::to_string(std::sin(angle)) + " 0\n";
  }
  obj += "f";
  for (int i = 1; i <= kCorners; ++i)
    obj += " " + std::to_string(i);
  obj += "\n";
  const auto start = std::chrono::steady_clock::now();
  Result<RawMesh> mesh = parseObj(obj);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->triangles.size(), static_cast<std::size_t>(kCorners - 2));
  for (std::size_t k = 0; k < mesh->triangles.size(); ++k) {
    ASSERT_EQ(mesh->triangles[k], glm::uvec3(0, k + 1, k + 2)) << k;
  }
  EXPECT_LT(seconds, 5.0);
}

TEST(ObjReader, VeryLongLinesAreReadInLinearTime) {
  // A 20 MB comment, a vertex line padded with 5 MB of blanks and 100 000 empty 'f' records: each
  // is one pass over its bytes. Quadratic handling of any of them would take far longer.
  std::string obj = "# " + std::string(20'000'000, 'x') + "\n";
  obj += "v 0 0 0\nv 1 0 0\nv 0" + std::string(5'000'000, ' ') + "1 0\n";
  for (int i = 0; i < 100000; ++i)
    obj += "f \n";
  obj += "f 1 2 3\n";
  const auto start = std::chrono::steady_clock::now();
  Result<RawMesh> mesh = parseObj(obj);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions[2], glm::vec3(0, 1, 0));
  EXPECT_EQ(mesh->triangles.size(), 1u);
  EXPECT_THAT(mesh->warnings,
              ElementsAre("faces with fewer than 3 corners ignored: 100000 (first at line 5)"));
  EXPECT_LT(seconds, 5.0);
}

TEST(ObjReader, EnforcesTheElementLimitBeforeAllocating) {
  // max_elements bounds vertices and triangles (after fan triangulation: a quad is 2).
  coab::mesh::LoadOptions options;
  options.max_elements = 3;
  Result<RawMesh> vertices = parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n", options);
  ASSERT_FALSE(vertices.ok());
  EXPECT_EQ(vertices.error().code, ErrorCode::kLimitExceeded);
  EXPECT_THAT(vertices.error().message, HasSubstr("line 4: more than 3 vertices"));

  options.max_elements = 4;
  Result<RawMesh> triangles =
      parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\nf 1 2 3 4\nf 1 2 3 4\n", options);
  ASSERT_FALSE(triangles.ok());
  EXPECT_EQ(triangles.error().code, ErrorCode::kLimitExceeded);
  EXPECT_THAT(triangles.error().message, HasSubstr("line 7: more than 4 triangles"));
}

// --- the crafted bad-file corpus: tests/data/bad/obj (README.md there lists each file's rule) ---

constexpr ErrorCode kParse = ErrorCode::kParseError;

const BadFile kBadFiles[] = {
    {"index_zero.obj", kParse, "line 5: face corner 1 has vertex index 0 (OBJ indices start at 1)"},
    {"index_out_of_range.obj", kParse,
     "line 5: vertex index 4 is out of range (the file has 3 vertices)"},
    {"relative_before_first.obj", kParse,
     "line 5: face corner 3 has relative index -4, before the first vertex (3 vertices defined"},
    {"nan_coordinate.obj", kParse,
     "line 3: vertex coordinate 'nan' is not a finite decimal number"},
    {"inf_coordinate.obj", kParse,
     "line 4: vertex coordinate 'inf' is not a finite decimal number"},
    {"coordinate_overflows_float.obj", kParse,
     "line 4: vertex coordinate overflows a 32-bit float"},
    {"bad_number.obj", kParse, "line 2: vertex coordinate '3.1+e2' is not a finite decimal number"},
    {"short_vertex.obj", kParse, "line 3: vertex has 2 coordinates, expected 3"},
    {"index_not_integer.obj", kParse,
     "line 5: face corner 3 ('x'): the vertex index is not an integer"},
    {"index_over_int_range.obj", kParse,
     "line 5: face corner 3 ('4294967298'): the vertex index is out of the int range"},
    {"bad_normal_index.obj", kParse,
     "line 6: face corner 1 ('1//n'): the normal index is not an integer in int range"},
    {"too_many_slashes.obj", kParse,
     "line 5: face corner '1/1/1/1' has more than three '/'-separated parts"},
    {"nul_byte.obj", kParse, "NUL byte at byte offset 52"},
    {"cr_line_endings_nan.obj", kParse, "line 4: vertex coordinate 'nan' is not a finite decimal"},
};

class ObjBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(ObjBadFile, IsRejectedWithItsCodeAndMessage) {
  // Each file breaks exactly the rule its README line names; the message must say so.
  expectRejected(GetParam(), "bad/obj", MeshFormat::kObj);
}

INSTANTIATE_TEST_SUITE_P(Corpus, ObjBadFile, ::testing::ValuesIn(kBadFiles), badFileTestName);

TEST(ObjBadCorpus, EveryFileIsTestedAndListedInTheReadme) {
  // A file added to the folder without a row above (or a README line) would go untested.
  expectCorpusIsCovered("bad/obj", kBadFiles);
}

// --- robustness: truncations and random mutations of every good sample ---

std::vector<std::pair<std::string, std::string>> goodSamples() {
  auto samples = readSamples("good/obj", ".obj");
  return samples;
}

TEST(ObjRobustness, EveryTruncationIsOkOrAnError) {
  // A prefix of a valid file may still be valid (a cut between records) or must be an error;
  // either way the result obeys the RawMesh contract. ASan/UBSan runs catch overreads.
  const auto samples = goodSamples();
  ASSERT_EQ(samples.size(), 4u);
  for (const auto& [name, bytes] : samples) {
    SCOPED_TRACE(name);
    expectTruncationsOkOrError(bytes, [](std::string_view b) { return parseObj(b); });
  }
}

TEST(ObjRobustness, RandomByteMutationsAreOkOrAnError) {
  // 300 mutants per sample, 1 to 4 bytes replaced by random values, fixed seed.
  std::mt19937 rng(20121128);
  for (const auto& [name, bytes] : goodSamples()) {
    SCOPED_TRACE(name);
    expectMutationsOkOrError(bytes, rng, 300, [](std::string_view b) { return parseObj(b); });
  }
}

}  // namespace
