// Tests of the glTF 2.0 / GLB reader (engine/mesh/src/gltf_reader.cpp) through the public
// parseRawMesh() and readRawMesh().
//
// Most models are built here, in the test, from a few floats: the triangle T = (0,0,0) (1,0,0)
// (0,1,0) with UNSIGNED_SHORT indices 0 1 2, in a 44-byte buffer (36 bytes of positions, 6 of
// indices, 2 of padding) embedded as a base64 data: URI. The node transforms are chosen so that
// every expected position can be worked out by hand (the comments do it). GLB files are assembled
// here too; files that need symbolic links or real folders are made in a temporary folder.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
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
using coab::mesh::LoadOptions;
using coab::mesh::MeshFormat;
using coab::mesh::RawMesh;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "the buffers below are built in place");

// --- building glTF data ---

template <typename T>
std::string bytesOf(std::initializer_list<T> values) {
  std::string out(values.size() * sizeof(T), '\0');
  std::memcpy(out.data(), values.begin(), out.size());
  return out;
}

std::string base64(std::string_view bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    }
    for (std::size_t k = 0; k < 4; ++k) {
      out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
    }
  }
  return out;
}

std::string dataUri(std::string_view bytes) {
  return "data:application/octet-stream;base64," + base64(bytes);
}

std::string replaceAll(std::string text, std::string_view from, std::string_view to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at)) {
    text.replace(at, from.size(), to);
    at += to.size();
  }
  return text;
}

// The triangle T and its indices: 36 + 6 bytes, padded to 44.
std::string triangleBuffer() {
  return bytesOf<float>({0, 0, 0, 1, 0, 0, 0, 1, 0}) + bytesOf<std::uint16_t>({0, 1, 2, 0});
}

// A model whose mesh 0 is the triangle T. %NODES% is replaced by the "nodes" (and "scenes")
// members, %URI% by the buffer's uri, %EXTRA% by more top-level members (each with a leading ',').
constexpr const char* kTriangleModel = R"({
  "asset": {"version": "2.0"},
  %NODES%,
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 36},
    {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "buffers": [{"byteLength": 44 %URI%}]
  %EXTRA%
})";

std::string triangleModel(std::string_view nodes, std::string_view extra = "",
                          std::optional<std::string> uri = std::nullopt) {
  const std::string uri_member = ", \"uri\": \"" + uri.value_or(dataUri(triangleBuffer())) + "\"";
  std::string json = replaceAll(kTriangleModel, "%NODES%", nodes);
  json = replaceAll(json, "%URI%", uri_member);
  return replaceAll(json, "%EXTRA%", extra);
}

const char* const kOneNode = R"("scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}])";

// A GLB container: header, JSON chunk padded with spaces, BIN chunk padded with zeros.
std::string makeGlb(std::string json, std::optional<std::string> bin) {
  while (json.size() % 4 != 0)
    json += ' ';
  auto u32 = [](std::uint32_t v) { return bytesOf<std::uint32_t>({v}); };
  std::string body = u32(static_cast<std::uint32_t>(json.size())) + u32(0x4E4F534A) + json;
  if (bin) {
    while (bin->size() % 4 != 0)
      *bin += '\0';
    body += u32(static_cast<std::uint32_t>(bin->size())) + u32(0x004E4942) + *bin;
  }
  return "glTF" + u32(2) + u32(static_cast<std::uint32_t>(12 + body.size())) + body;
}

Result<RawMesh> parseGltf(std::string_view json, const fs::path& base_dir = {},
                          const LoadOptions& options = {}) {
  return coab::mesh::parseRawMesh(json, "test.gltf", MeshFormat::kGltf, base_dir, options);
}

Result<RawMesh> parseGlb(std::string_view bytes, const LoadOptions& options = {}) {
  return coab::mesh::parseRawMesh(bytes, "test.glb", MeshFormat::kGlb, {}, options);
}

void expectNear(const std::vector<glm::vec3>& actual, const std::vector<glm::vec3>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(actual[i].x, expected[i].x, 1e-6f) << "position " << i;
    EXPECT_NEAR(actual[i].y, expected[i].y, 1e-6f) << "position " << i;
    EXPECT_NEAR(actual[i].z, expected[i].z, 1e-6f) << "position " << i;
  }
}

void expectError(const Result<RawMesh>& mesh, ErrorCode code, const std::string& message) {
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().code, code) << mesh.error().message;
  EXPECT_THAT(mesh.error().message, HasSubstr(message));
}

// A fresh folder under the system's temporary folder, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("coab_gltf_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }
  void write(const fs::path& relative, std::string_view bytes) const {
    fs::create_directories((path_ / relative).parent_path());
    ASSERT_TRUE(coab::writeFileAtomic(path_ / relative, bytes).ok());
  }

 private:
  fs::path path_;
};

// --- the good samples in tests/data/good/gltf ---

// two_instances.{gltf,glb}: node 0 has translation (10,0,0) and instances T; its child node 1
// has scale 2 and instances T again. Node 1's world transform is parent * child = translate(10)
// * scale(2), so its copy of T is 10 + 2 T.
const std::vector<glm::vec3> kTwoInstances = {{10, 0, 0}, {11, 0, 0}, {10, 1, 0},
                                              {10, 0, 0}, {12, 0, 0}, {10, 2, 0}};

TEST(GltfReader, InstancesAMeshOncePerNodeWithItsWorldTransform) {
  Result<RawMesh> mesh =
      parseGltf(readData("good/gltf/two_instances.gltf"), kDataDir / "good/gltf");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, kTwoInstances);
  EXPECT_THAT(mesh->triangles, ElementsAre(glm::uvec3(0, 1, 2), glm::uvec3(3, 4, 5)));
  EXPECT_TRUE(mesh->warnings.empty()) << mesh->warnings.front();
}

TEST(GltfReader, ReadsTheSameModelFromAGlbFileAndFromAGlbBuiltHere) {
  // two_instances.glb holds the same JSON with the buffer in the BIN chunk (buffer 0 has no uri).
  Result<RawMesh> file = coab::mesh::readRawMesh(kDataDir / "good/gltf/two_instances.glb");
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->positions, kTwoInstances);
  EXPECT_THAT(file->triangles, ElementsAre(glm::uvec3(0, 1, 2), glm::uvec3(3, 4, 5)));

  const std::string json = replaceAll(triangleModel(R"("scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [10, 0, 0], "children": [1]},
                  {"mesh": 0, "scale": [2, 2, 2]}])"),
                                      ", \"uri\": \"" + dataUri(triangleBuffer()) + "\"", "");
  Result<RawMesh> built = parseGlb(makeGlb(json, triangleBuffer()));
  ASSERT_TRUE(built.ok()) << built.error().message;
  EXPECT_EQ(built->positions, kTwoInstances);
  EXPECT_EQ(built->triangles, file->triangles);
  EXPECT_TRUE(built->warnings.empty());
}

TEST(GltfReader, ReadsStripsAndFansWithTheirWinding) {
  // strip_and_fan.gltf: points p0..p4 = (0,0,0) (1,0,0) (0,1,0) (1,1,0) (0,2,0), one mesh with
  // two primitives on that one POSITION accessor: a TRIANGLE_STRIP without indices and a
  // TRIANGLE_FAN with UNSIGNED_BYTE indices 0 1 3 2.
  // Strip triangle i is (i, i+1, i+2), with the last two swapped on odd i to keep the winding:
  // (0 1 2) (1 3 2) (2 3 4). Fan triangle i is (v0, v[i+1], v[i+2]): (0 1 3) (0 3 2).
  // Both primitives share the accessor, so this one instance stores its 5 points once.
  Result<RawMesh> mesh =
      parseGltf(readData("good/gltf/strip_and_fan.gltf"), kDataDir / "good/gltf");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions,
            (std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}}));
  EXPECT_THAT(mesh->triangles,
              ElementsAre(glm::uvec3(0, 1, 2), glm::uvec3(1, 3, 2), glm::uvec3(2, 3, 4),
                          glm::uvec3(0, 1, 3), glm::uvec3(0, 3, 2)));
  // The strip and the fan are laid out counter-clockwise in the z = 0 plane, so every triangle,
  // odd strip triangles included, must face +z.
  for (const glm::uvec3& t : mesh->triangles) {
    const glm::vec3 n = glm::cross(mesh->positions[t.y] - mesh->positions[t.x],
                                   mesh->positions[t.z] - mesh->positions[t.x]);
    EXPECT_GT(n.z, 0.0f);
  }
}

TEST(GltfReader, ReadsAnExternalBufferAndNeverNeedsImages) {
  // external_buffer.gltf: T's buffer in external_buffer.bin beside it, and an image whose file
  // (textures/absent image.png, percent-encoded) does not exist: a warning, not an error.
  Result<RawMesh> mesh = coab::mesh::readRawMesh(kDataDir / "good/gltf/external_buffer.gltf");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  EXPECT_THAT(mesh->warnings, ElementsAre("external image files not found (images are not "
                                          "loaded): 1 (first at image 0)"));
}

// --- transforms ---

TEST(GltfReader, AppliesTranslationRotationScaleInTheOrderTRS) {
  // scale (2,1,1), then a 90 degree rotation about z (quaternion (0, 0, sin 45, cos 45)), then
  // translation (0,0,5): (1,0,0) -> (2,0,0) -> (0,2,0) -> (0,2,5); (0,1,0) -> (0,1,0) -> (-1,0,0)
  // -> (-1,0,5). Scaling after rotating would give (0,1,5) for the first.
  const double h = std::sqrt(0.5);
  Result<RawMesh> mesh = parseGltf(triangleModel(
      R"("nodes": [{"mesh": 0, "translation": [0, 0, 5], "scale": [2, 1, 1],
                    "rotation": [0, 0, )" +
      std::to_string(h) + ", " + std::to_string(h) + "]}]"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  expectNear(mesh->positions, {{0, 0, 5}, {0, 2, 5}, {-1, 0, 5}});
}

TEST(GltfReader, ReadsMatricesColumnMajor) {
  // glTF matrices are column-major: elements 12..14 are the translation (7,8,9). Read row-major
  // they would land in the projective row and leave x, y, z unchanged.
  Result<RawMesh> mesh = parseGltf(
      triangleModel(R"("nodes": [{"mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 7,8,9,1]}])"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{7, 8, 9}, {8, 8, 9}, {7, 9, 9}}));
}

TEST(GltfReader, ComposesParentTimesChild) {
  // The parent rotates 90 degrees about z, the child (holding the mesh) translates by (1,0,0).
  // world = parent * child, so a point is translated first, then rotated: (0,0,0) -> (1,0,0) ->
  // (0,1,0); (1,0,0) -> (2,0,0) -> (0,2,0); (0,1,0) -> (1,1,0) -> (-1,1,0).
  // The other order would give (1,0,0) (1,1,0) (0,0,0).
  const std::string q = std::to_string(std::sqrt(0.5));
  Result<RawMesh> mesh = parseGltf(triangleModel(
      R"("scene": 0, "scenes": [{"nodes": [1]}],
         "nodes": [{"mesh": 0, "translation": [1, 0, 0]},
                   {"children": [0], "rotation": [0, 0, )" +
      q + ", " + q + "]}]"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  expectNear(mesh->positions, {{0, 1, 0}, {0, 2, 0}, {-1, 1, 0}});
}

TEST(GltfReader, WithoutScenesInstancesEveryRootNode) {
  // No "scenes": every node without a parent is a root. Node 0 (root) has child 1; node 2 is
  // another root. All three instance T: node 1 shifted by (0,0,1) under node 0, node 2 by
  // (0,0,2). Node 1 is reached once, through its parent.
  Result<RawMesh> mesh = parseGltf(triangleModel(
      R"("nodes": [{"mesh": 0, "children": [1]}, {"mesh": 0, "translation": [0, 0, 1]},
                   {"mesh": 0, "translation": [0, 0, 2]}])"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->positions.size(), 9u);
  EXPECT_EQ(mesh->positions[3], glm::vec3(0, 0, 1));
  EXPECT_EQ(mesh->positions[6], glm::vec3(0, 0, 2));
  EXPECT_EQ(mesh->triangles.size(), 3u);
}

TEST(GltfReader, OnlyTheDefaultSceneIsLoaded) {
  // "scene": 1 selects the second scene, which lists node 1 (shifted by (0,0,3)); node 0 of
  // scene 0 is not part of it.
  Result<RawMesh> mesh = parseGltf(triangleModel(
      R"("scene": 1, "scenes": [{"nodes": [0]}, {"nodes": [1]}],
         "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [0, 0, 3]}])"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{0, 0, 3}, {1, 0, 3}, {0, 1, 3}}));
}

TEST(GltfReader, BoundsTheNodeHierarchyDepth) {
  // A chain of nodes, each the child of the previous one; the last holds the mesh. 256 levels
  // are allowed, 257 are not.
  auto chain = [](int length) {
    std::string nodes = R"("scene": 0, "scenes": [{"nodes": [0]}], "nodes": [)";
    for (int i = 0; i < length; ++i) {
      if (i > 0) nodes += ",";
      nodes += i + 1 < length ? "{\"children\": [" + std::to_string(i + 1) + "]}" : "{\"mesh\": 0}";
    }
    return nodes + "]";
  };
  Result<RawMesh> deep_enough = parseGltf(triangleModel(chain(256)));
  ASSERT_TRUE(deep_enough.ok()) << deep_enough.error().message;
  EXPECT_EQ(deep_enough->triangles.size(), 1u);
  expectError(parseGltf(triangleModel(chain(257))), ErrorCode::kLimitExceeded,
              "node hierarchy deeper than 256 levels (at node 256)");
}

// --- accessors ---

TEST(GltfReader, ReadsInterleavedViewsAndUnsignedIntIndices) {
  // One bufferView of 4 vertices interleaving position and normal (byteStride 24); the POSITION
  // accessor starts at byte 0 and must skip the normals. Indices are UNSIGNED_INT 0 1 2 2 1 3:
  // the two triangles of the unit square.
  const std::string buffer =
      bytesOf<float>({0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 1, 1, 0, 0, 0, 1}) +
      bytesOf<std::uint32_t>({0, 1, 2, 2, 1, 3});
  const std::string json = replaceAll(R"({
    "asset": {"version": "2.0"}, "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
    "accessors": [
      {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
      {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC3"},
      {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteLength": 96, "byteStride": 24},
                    {"buffer": 0, "byteOffset": 96, "byteLength": 24}],
    "buffers": [{"byteLength": 120, "uri": "%URI%"}]})",
                                      "%URI%", dataUri(buffer));
  Result<RawMesh> mesh = parseGltf(json);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}));
  EXPECT_THAT(mesh->triangles, ElementsAre(glm::uvec3(0, 1, 2), glm::uvec3(2, 1, 3)));
}

TEST(GltfReader, AppliesSparseAccessors) {
  // Accessor 0 is T with a sparse override: entry 0 replaces element 1 by (5,5,5), so the
  // positions are (0,0,0) (5,5,5) (0,1,0). Accessor 2 has no bufferView (all zeros) and a sparse
  // override that sets element 2 to (0,0,1); mesh 1 (node 1) uses it: (0,0,0) (0,0,0) (0,0,1).
  // Buffer: T (36) + indices (8) + sparse index 1 (uint8, padded to 4) + value (5,5,5) (12)
  // + sparse index 2 (4) + value (0,0,1) (12) = 76 bytes.
  const std::string buffer = triangleBuffer() + bytesOf<std::uint8_t>({1, 0, 0, 0}) +
                             bytesOf<float>({5, 5, 5}) + bytesOf<std::uint8_t>({2, 0, 0, 0}) +
                             bytesOf<float>({0, 0, 1});
  const std::string json = replaceAll(R"({
    "asset": {"version": "2.0"}, "nodes": [{"mesh": 0}, {"mesh": 1}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]},
               {"primitives": [{"attributes": {"POSITION": 2}, "indices": 1}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
       "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5121},
                  "values": {"bufferView": 3}}},
      {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
      {"componentType": 5126, "count": 3, "type": "VEC3",
       "sparse": {"count": 1, "indices": {"bufferView": 4, "componentType": 5121},
                  "values": {"bufferView": 5}}}],
    "bufferViews": [
      {"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6},
      {"buffer": 0, "byteOffset": 44, "byteLength": 1}, {"buffer": 0, "byteOffset": 48, "byteLength": 12},
      {"buffer": 0, "byteOffset": 60, "byteLength": 1}, {"buffer": 0, "byteOffset": 64, "byteLength": 12}],
    "buffers": [{"byteLength": 76, "uri": "%URI%"}]})",
                                      "%URI%", dataUri(buffer));
  Result<RawMesh> mesh = parseGltf(json);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(
      mesh->positions,
      (std::vector<glm::vec3>{{0, 0, 0}, {5, 5, 5}, {0, 1, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 1}}));
  EXPECT_THAT(mesh->triangles, ElementsAre(glm::uvec3(0, 1, 2), glm::uvec3(3, 4, 5)));
}

TEST(GltfReader, SkipsPointsAndLinesWithOneWarning) {
  // Two primitives on T's accessors with mode 0 (POINTS) and 1 (LINES): no positions are kept
  // for them (they are not part of a surface), and one warning counts both.
  std::string json = triangleModel(kOneNode);
  json = replaceAll(json, R"([{"attributes": {"POSITION": 0}, "indices": 1}])",
                    R"([{"attributes": {"POSITION": 0}, "mode": 0},
                        {"attributes": {"POSITION": 0}, "indices": 1, "mode": 1}])");
  Result<RawMesh> mesh = parseGltf(json);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_TRUE(mesh->positions.empty());
  EXPECT_TRUE(mesh->triangles.empty());
  EXPECT_THAT(mesh->warnings,
              ElementsAre("point and line primitives skipped: 2 (first at mesh 0 primitive 0)"));
}

TEST(GltfReader, WarnsAboutMeshesThatNoNodeInstances) {
  // Mesh 1 (a second copy of T) is referenced by no node of the scene: not loaded, but reported.
  std::string json = triangleModel(kOneNode);
  json = replaceAll(json, R"("meshes": [)",
                    R"("meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}, )");
  // The inserted mesh is now mesh 0 (non-indexed T); the node still instances mesh 0, so the
  // indexed original, now mesh 1, is the unused one.
  Result<RawMesh> mesh = parseGltf(json);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 1u);
  EXPECT_THAT(mesh->warnings,
              ElementsAre("meshes not instanced by any node of the scene: 1 (first at mesh 1)"));
}

TEST(GltfReader, EnforcesTheElementLimitAcrossInstances) {
  // two_instances has 6 vertices after instancing; a limit of 5 refuses the second instance.
  LoadOptions options;
  options.max_elements = 5;
  expectError(parseGltf(readData("good/gltf/two_instances.gltf"), {}, options),
              ErrorCode::kLimitExceeded,
              "mesh 0 primitive 0 (node 1): more than 5 vertices after instancing");
}

// --- extensions, images and data URIs ---

TEST(GltfReader, AcceptsRequiredExtensionsThatDoNotTouchGeometry) {
  // Materials and textures are ignored, so requiring KHR_materials_* or KHR_texture_transform
  // changes nothing. KHR_draco_mesh_compression used but not required means uncompressed
  // fallback accessors exist: they are loaded, with a warning.
  Result<RawMesh> mesh = parseGltf(triangleModel(
      kOneNode,
      R"(, "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_texture_transform",
                              "KHR_draco_mesh_compression"],
           "extensionsRequired": ["KHR_materials_emissive_strength", "KHR_texture_transform"])"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->triangles.size(), 1u);
  EXPECT_THAT(mesh->warnings,
              ElementsAre("extensions used but not implemented (their fallback data is loaded): "
                          "1 (first at extension 'KHR_draco_mesh_compression')"));
}

TEST(GltfReader, NeverDecodesImages) {
  // The embedded "PNG" is 3 bytes of nonsense; a pixel decoder would fail on it. Images are not
  // geometry, so the image loader ignores the bytes and the model loads.
  Result<RawMesh> mesh =
      parseGltf(triangleModel(kOneNode, R"(, "images": [{"uri": "data:image/png;base64,AAAA"}])"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_TRUE(mesh->warnings.empty());
}

TEST(GltfReader, RejectsADataUriOfTheWrongLength) {
  // byteLength 48 but the data: URI decodes to 44 bytes: tinygltf refuses the buffer.
  std::string json =
      replaceAll(triangleModel(kOneNode), R"("byteLength": 44)", R"("byteLength": 48)");
  expectError(parseGltf(json), ErrorCode::kParseError, "tinygltf: Failed to decode 'uri'");
}

// --- JSON nesting ---

TEST(GltfReader, BoundsJsonNestingAt64Levels) {
  // The root object is level 1, so "extras" nested k arrays deep reaches level 1 + k: 63 arrays
  // are allowed, 64 are not. Brackets inside strings, after escaped quotes, do not count.
  auto nested = [](int arrays) {
    return triangleModel(kOneNode,
                         ", \"extras\": " + std::string(arrays, '[') + std::string(arrays, ']'));
  };
  Result<RawMesh> ok = parseGltf(nested(63));
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  expectError(parseGltf(nested(64)), ErrorCode::kLimitExceeded, "JSON nests deeper than 64 levels");
  const std::string in_string = "\"\\\"" + std::string(200, '[') + "\\\\\"";
  Result<RawMesh> strings = parseGltf(triangleModel(kOneNode, ", \"extras\": " + in_string));
  ASSERT_TRUE(strings.ok()) << strings.error().message;
}

// --- GLB containers ---

std::string triangleGlbJson() {
  return replaceAll(triangleModel(kOneNode), ", \"uri\": \"" + dataUri(triangleBuffer()) + "\"",
                    "");
}

TEST(GltfReader, WarnsAboutBytesAfterTheDeclaredGlbLength) {
  Result<RawMesh> mesh = parseGlb(makeGlb(triangleGlbJson(), triangleBuffer()) + "trailing");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->warnings.size(), 1u);
  EXPECT_THAT(mesh->warnings[0], HasSubstr("bytes after the declared GLB length ignored: 1"));
}

TEST(GltfReader, RefusesAGlbWhoseBinChunkHeaderIsCut) {
  // The JSON chunk ends 4 bytes before the declared end: too few for the 8-byte BIN chunk
  // header that must follow.
  std::string glb = makeGlb(triangleGlbJson(), std::nullopt) + std::string(4, '\0');
  const std::uint32_t length = static_cast<std::uint32_t>(glb.size());
  std::memcpy(glb.data() + 8, &length, 4);
  expectError(parseGlb(glb), ErrorCode::kParseError, "truncated GLB chunk header at byte offset");
}

// --- external files (a temporary folder) ---

// T's buffer padded to `size` bytes (byteLength in the JSON says the same).
std::string paddedTriangleBuffer(std::size_t size) {
  std::string b = triangleBuffer();
  b.resize(size, '\0');
  return b;
}

std::string externalModel(const std::string& uri, std::size_t byte_length = 44,
                          std::string_view extra = "") {
  std::string json = triangleModel(kOneNode, extra, uri);
  return replaceAll(json, R"("byteLength": 44 ,)",
                    "\"byteLength\": " + std::to_string(byte_length) + " ,");
}

TEST(GltfExternalFiles, ReadsRelativeAndPercentEncodedUris) {
  // "sub/my%20tri.bin" decodes to sub/"my tri.bin". "a+b.bin" keeps its '+' (RFC 3986), although
  // tinygltf's own decoder turns '+' into a space: the file gate maps its request back.
  TempDir dir;
  dir.write("sub/my tri.bin", triangleBuffer());
  dir.write("a+b.bin", triangleBuffer());
  for (const char* uri : {"sub/my%20tri.bin", "./sub/my%20tri.bin", "a+b.bin"}) {
    SCOPED_TRACE(uri);
    dir.write("model.gltf", externalModel(uri));
    Result<RawMesh> mesh = coab::mesh::readRawMesh(dir.path() / "model.gltf");
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    EXPECT_EQ(mesh->positions, (std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  }
}

TEST(GltfExternalFiles, RefusesTwoFilesThatTinygltfWouldConfuse) {
  // tinygltf asks for "a b.bin" for both "a+b.bin" and "a%20b.bin"; they are different files, so
  // one of the buffers would silently get the other's bytes.
  TempDir dir;
  dir.write("a+b.bin", triangleBuffer());
  dir.write("a b.bin", triangleBuffer());
  std::string json = externalModel("a+b.bin");
  json = replaceAll(json, R"("buffers": [)",
                    R"("buffers": [{"byteLength": 44, "uri": "a%20b.bin"}, )");
  expectError(parseGltf(json, dir.path()), ErrorCode::kUnsupported,
              "buffer 1: URI 'a+b.bin' and another buffer's URI name different files");
}

TEST(GltfExternalFiles, RefusesUrisThatLeaveTheFolderEvenWhenTheFileExists) {
  // outside.bin exists next to the model's folder; every way of naming it is refused before any
  // file is read.
  TempDir dir;
  dir.write("outside.bin", triangleBuffer());
  dir.write("model/placeholder", "");
  const fs::path model = dir.path() / "model";
  const std::string absolute = (dir.path() / "outside.bin").string();
  struct Case {
    std::string uri;
    ErrorCode code;
    std::string message;
  };
  const Case cases[] = {
      {"../outside.bin", ErrorCode::kParseError, "has a '..' component"},
      {"sub/../../outside.bin", ErrorCode::kParseError, "has a '..' component"},
      {"%2E%2E/outside.bin", ErrorCode::kParseError, "has a '..' component"},
      {"..%2Foutside.bin", ErrorCode::kParseError, "has a '..' component"},
      {absolute, ErrorCode::kParseError, "is an absolute path"},
      {"%2F" + absolute.substr(1), ErrorCode::kParseError, "is an absolute path"},
      {"..\\\\outside.bin", ErrorCode::kParseError, "contains a backslash"},
      {"..%5Coutside.bin", ErrorCode::kParseError, "decodes to a backslash"},
      {"file://" + absolute, ErrorCode::kUnsupported, "has a scheme"},
      {"outside.bin%00", ErrorCode::kParseError, "decodes to a NUL byte"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.uri);
    Result<RawMesh> mesh = parseGltf(externalModel(c.uri), model);
    expectError(mesh, c.code, "buffer 0: ");
    expectError(mesh, c.code, c.message);
  }
}

TEST(GltfExternalFiles, RefusesSymbolicLinksThatLeaveTheFolder) {
  // model/link.bin -> ../outside.bin, and model/sub -> ../elsewhere (a folder): both resolve
  // outside model/, which canonical paths reveal. A link that stays inside is fine.
  TempDir dir;
  dir.write("outside.bin", triangleBuffer());
  dir.write("elsewhere/tri.bin", triangleBuffer());
  dir.write("model/real.bin", triangleBuffer());
  const fs::path model = dir.path() / "model";
  fs::create_symlink("../outside.bin", model / "link.bin");
  fs::create_directory_symlink("../elsewhere", model / "sub");
  fs::create_symlink("real.bin", model / "inside_link.bin");
  for (const char* uri : {"link.bin", "sub/tri.bin"}) {
    SCOPED_TRACE(uri);
    expectError(parseGltf(externalModel(uri), model), ErrorCode::kParseError,
                "resolves outside the model's folder");
  }
  Result<RawMesh> inside = parseGltf(externalModel("inside_link.bin"), model);
  ASSERT_TRUE(inside.ok()) << inside.error().message;
  // Images obey the same rule, although they are never read.
  expectError(
      parseGltf(externalModel("real.bin", 44, R"(, "images": [{"uri": "link.bin"}])"), model),
      ErrorCode::kParseError, "image 0: URI 'link.bin' resolves outside");
}

TEST(GltfExternalFiles, RefusesEveryExternalBufferWithoutABaseFolder) {
  // parseRawMesh with an empty base_dir: the bytes came from memory, so only data: URIs work.
  expectError(parseGltf(externalModel("tri.bin"), {}), ErrorCode::kUnsupported,
              "buffer 0: external file 'tri.bin' cannot be read: the model has no folder");
  // Images are never read, so an image URI only has to be well-formed.
  Result<RawMesh> image =
      parseGltf(triangleModel(kOneNode, R"(, "images": [{"uri": "textures/wood.png"}])"), {});
  ASSERT_TRUE(image.ok()) << image.error().message;
  EXPECT_TRUE(image->warnings.empty());
  expectError(parseGltf(triangleModel(kOneNode, R"(, "images": [{"uri": "../wood.png"}])"), {}),
              ErrorCode::kParseError, "image 0: URI '../wood.png' has a '..' component");
}

TEST(GltfExternalFiles, ChecksTheFileAgainstByteLengthAndTheSizeLimit) {
  TempDir dir;
  dir.write("short.bin", triangleBuffer().substr(0, 40));
  dir.write("long.bin", triangleBuffer() + "extra");
  dir.write("big.bin", paddedTriangleBuffer(8000));
  expectError(parseGltf(externalModel("short.bin"), dir.path()), ErrorCode::kParseError,
              "buffer 0: external file 'short.bin' has 40 bytes, byteLength says 44");
  Result<RawMesh> longer = parseGltf(externalModel("long.bin"), dir.path());
  ASSERT_TRUE(longer.ok()) << longer.error().message;
  EXPECT_THAT(longer->warnings,
              ElementsAre("external buffer files longer than byteLength (the rest is ignored): 1 "
                          "(first at buffer 0)"));
  // The JSON (about 700 bytes) is under the 4000-byte bound, the 8000-byte buffer is not.
  LoadOptions options;
  options.max_file_bytes = 4000;
  expectError(parseGltf(externalModel("big.bin", 8000), dir.path(), options),
              ErrorCode::kLimitExceeded, "buffer 0: external file 'big.bin' is 8000 bytes, over");
}

TEST(GltfExternalFiles, ImagesMayBeMissingOrGarbageButNotOutside) {
  // A missing image is a warning; an existing one is never opened, so its content is irrelevant.
  TempDir dir;
  dir.write("tri.bin", triangleBuffer());
  dir.write("garbage.png", "not a png");
  Result<RawMesh> mesh = parseGltf(
      externalModel("tri.bin", 44, R"(, "images": [{"uri": "garbage.png"}, {"uri": "gone.png"}])"),
      dir.path());
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_THAT(mesh->warnings, ElementsAre("external image files not found (images are not "
                                          "loaded): 1 (first at image 1)"));
}

// --- the crafted bad-file corpus: tests/data/bad/gltf (README.md there lists each file's rule) ---

constexpr ErrorCode kParse = ErrorCode::kParseError;
constexpr ErrorCode kUnsupported = ErrorCode::kUnsupported;

const BadFile kBadFiles[] = {
    {"uri_dotdot.gltf", kParse, "buffer 0: URI '../secret.bin' has a '..' component"},
    {"uri_absolute.gltf", kParse, "buffer 0: URI '/etc/passwd' is an absolute path"},
    {"uri_percent_dotdot.gltf", kParse, "buffer 0: URI '%2e%2e/secret.bin' has a '..' component"},
    {"uri_backslash.gltf", kParse, "buffer 0: URI '..\\secret.bin' contains a backslash"},
    {"uri_scheme.gltf", kUnsupported, "buffer 0: URI 'file:///etc/passwd' has a scheme"},
    {"uri_bad_percent.gltf", kParse,
     "buffer 0: URI 'secret%zz.bin' has a malformed percent-escape"},
    {"missing_buffer.gltf", ErrorCode::kIoError,
     "buffer 0: external file 'missing.bin' not found in the model's folder"},
    {"data_uri_unknown_type.gltf", kUnsupported,
     "buffer 0: data URI 'data:application/x-unknown;base64,' is not base64 with a media type"},
    {"buffer_without_uri.gltf", kParse, "buffer 0 has no uri"},
    {"image_uri_dotdot.gltf", kParse,
     "image 0: URI '../../textures/stolen.png' has a '..' component"},
    {"image_view_outside_buffer.gltf", kParse,
     "bufferView 2 (used by image 0): bytes [40, 40+100) lie outside buffer 0 (44 bytes)"},
    {"accessor_past_view.gltf", kParse,
     "accessor 0 (POSITION of mesh 0 primitive 0): byteOffset 0 + stride 12 x (count 4 - 1) + "
     "element 12 bytes exceeds the byteLength 36 of bufferView 0"},
    {"view_past_buffer.gltf", kParse, "bufferView 0: bytes [0, 0+48) lie outside buffer 0 (44"},
    {"bad_stride.gltf", kParse,
     "bufferView 0 (used by accessor 0 (POSITION of mesh 0 primitive "
     "0)): byteStride 8 is not in [12, 252]"},
    {"accessor_count_zero.gltf", kParse, "accessor 0 (POSITION of mesh 0 primitive 0): count is 0"},
    {"accessor_without_view_too_large.gltf", ErrorCode::kLimitExceeded,
     "count 1000000000 without a bufferView is more elements than the file's buffers (44 bytes)"},
    {"accessor_view_out_of_range.gltf", kParse,
     "accessor 0 (POSITION of mesh 0 primitive 0): bufferView 7 does not exist"},
    {"index_out_of_range.gltf", kParse,
     "accessor 1 (indices of mesh 0 primitive 0): index 3 at position 2 is out of range "
     "(POSITION has 3 vertices)"},
    {"indices_float.gltf", kParse, "accessor 1 (indices of mesh 0 primitive 0) is SCALAR FLOAT"},
    {"sparse_index_out_of_range.gltf", kParse,
     "sparse index 5 (entry 0) is not below the accessor count 3"},
    {"nan_position.gltf", kParse,
     "accessor 0 (POSITION of mesh 0 primitive 0): element 2 is not finite"},
    {"scale_overflows_float.gltf", kParse,
     "mesh 0 primitive 0: position 1 is not finite after the transform of node 0"},
    {"position_unsigned_short.gltf", kUnsupported,
     "accessor 0 (POSITION of mesh 0 primitive 0) is VEC3 UNSIGNED_SHORT; only FLOAT VEC3"},
    {"position_vec2.gltf", kUnsupported, "is VEC2 FLOAT; only FLOAT VEC3 positions are supported"},
    {"bad_mode.gltf", kParse, "mesh 0 primitive 0: mode 7 is not a glTF primitive mode"},
    {"primitive_without_attributes.gltf", kParse,
     "mesh 0 has 1 primitives, but only 0 are well-formed"},
    {"node_cycle.gltf", kParse, "nodes form a cycle through node 0"},
    {"node_self_child.gltf", kParse, "nodes form a cycle through node 0"},
    {"node_two_parents.gltf", kParse, "node 2 has two parents (nodes 0 and 1)"},
    {"child_out_of_range.gltf", kParse, "node 0: child 5 does not exist"},
    {"scene_lists_child.gltf", kParse, "scene 0 lists node 1, which is a child of node 0"},
    {"default_scene_out_of_range.gltf", kParse, "the default scene 3 does not exist"},
    {"mesh_out_of_range.gltf", kParse, "node 0: mesh 2 does not exist"},
    {"matrix_15_numbers.gltf", kParse, "node 0: matrix has 15 numbers, expected 16"},
    {"rotation_zero.gltf", kParse, "node 0: rotation is not a unit quaternion"},
    {"required_draco.gltf", kUnsupported,
     "required extension 'KHR_draco_mesh_compression' is not supported"},
    {"required_quantization.gltf", kUnsupported,
     "required extension 'KHR_mesh_quantization' is not supported"},
    {"required_meshopt.gltf", kUnsupported,
     "required extension 'EXT_meshopt_compression' is not supported"},
    {"version_1.gltf", kUnsupported, "glTF version '1.0' is not supported (only 2.x)"},
    {"no_version.gltf", kParse, "asset.version is missing"},
    {"json_syntax.gltf", kParse, "JSON syntax error near byte"},
    {"deep_nesting.gltf", ErrorCode::kLimitExceeded, "JSON nests deeper than 64 levels"},
    {"glb_length_lies.glb", kParse, "GLB header declares a length of 600 bytes, the file has 500"},
    {"glb_length_too_small.glb", kParse, "GLB header declares a length of 16 bytes, less than"},
    {"glb_too_short.glb", kParse, "GLB header needs 12 bytes, the file has 8"},
    {"glb_bad_magic.glb", kParse, "GLB magic (bytes 0-3) is not 'glTF'"},
    {"glb_version_1.glb", kUnsupported, "GLB container version 1 is not supported"},
    {"glb_first_chunk_not_json.glb", kParse,
     "the first GLB chunk (byte offset 12) has type 0x004E4942, expected JSON"},
    {"glb_json_chunk_too_long.glb", kParse,
     "the GLB JSON chunk (byte offset 12) declares 500 bytes, past the declared length 500"},
    {"glb_bin_chunk_too_long.glb", kParse,
     "the GLB chunk at byte offset 448 declares 48 bytes, past the declared length 500"},
    {"glb_second_chunk_not_bin.glb", kUnsupported,
     "the GLB chunk at byte offset 448 has type 0x12345678"},
    {"glb_no_bin_chunk.glb", kParse, "buffer 0 refers to the GLB BIN chunk, but the file has none"},
};

class GltfBadFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(GltfBadFile, IsRejectedWithItsCodeAndMessage) {
  // Each file breaks exactly the rule its README line names; the message must say so. The
  // files are parsed with their own folder as base, so relative URIs could resolve there.
  const BadFile& bad = GetParam();
  const bool binary = fs::path(bad.file).extension() == ".glb";
  Result<RawMesh> mesh = coab::mesh::parseRawMesh(
      readData(fs::path("bad/gltf") / bad.file), bad.file,
      binary ? MeshFormat::kGlb : MeshFormat::kGltf, kDataDir / "bad/gltf", {});
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().code, bad.code) << mesh.error().message;
  EXPECT_THAT(mesh.error().message, HasSubstr(bad.message));
  const std::string prefix = std::string(bad.file) + (binary ? ": glb: " : ": gltf: ");
  EXPECT_EQ(mesh.error().message.rfind(prefix, 0), 0u) << mesh.error().message;
}

INSTANTIATE_TEST_SUITE_P(Corpus, GltfBadFile, ::testing::ValuesIn(kBadFiles), badFileTestName);

TEST(GltfBadCorpus, EveryFileIsTestedAndListedInTheReadme) {
  // A file added to the folder without a row above (or a README line) would go untested.
  expectCorpusIsCovered("bad/gltf", kBadFiles);
}

// --- robustness: truncations and random mutations of every good sample ---

struct Sample {
  std::string name;
  std::string bytes;
  MeshFormat format;
};

std::vector<Sample> goodSamples() {
  std::vector<Sample> samples;
  for (const auto& entry : fs::directory_iterator(kDataDir / "good/gltf")) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".gltf" && ext != ".glb") continue;
    samples.push_back({entry.path().filename().string(), readData(entry.path()),
                       ext == ".glb" ? MeshFormat::kGlb : MeshFormat::kGltf});
  }
  std::sort(samples.begin(), samples.end(),
            [](const Sample& a, const Sample& b) { return a.name < b.name; });
  return samples;
}

Result<RawMesh> parseSample(const Sample& sample, std::string_view bytes) {
  return coab::mesh::parseRawMesh(bytes, sample.name, sample.format, kDataDir / "good/gltf", {});
}

TEST(GltfRobustness, EveryTruncationIsOkOrAnError) {
  // A prefix of a valid file is an error (or, rarely, still valid); either way the result obeys
  // the RawMesh contract. ASan/UBSan runs catch overreads, in tinygltf's code too.
  const auto samples = goodSamples();
  ASSERT_EQ(samples.size(), 4u);
  for (const Sample& sample : samples) {
    SCOPED_TRACE(sample.name);
    expectTruncationsOkOrError(sample.bytes,
                               [&](std::string_view b) { return parseSample(sample, b); });
  }
}

TEST(GltfRobustness, RandomByteMutationsAreOkOrAnError) {
  // 300 mutants per sample, 1 to 4 bytes replaced by random values, fixed seed.
  std::mt19937 rng(20121128);
  for (const Sample& sample : goodSamples()) {
    SCOPED_TRACE(sample.name);
    expectMutationsOkOrError(sample.bytes, rng, 300,
                             [&](std::string_view b) { return parseSample(sample, b); });
  }
}

}  // namespace
