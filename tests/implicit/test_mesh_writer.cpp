// Tests of the mesh writers (coab/mesh/mesh_writer.h): exact OBJ text, the glTF JSON and GLB
// container layout against the glTF 2.0 specification, reading back with the project's own
// loaders, determinism, and refusal of malformed meshes.
#include <cstring>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "coab/mesh/mesh_io.h"
#include "coab/mesh/mesh_writer.h"

namespace coab::mesh {
namespace {

// A tetrahedron with outward (counter-clockwise) faces and per-vertex normals.
struct Tetra {
  std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1.5f}};
  std::vector<glm::uvec3> triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::vector<glm::vec3> normals = {
      {-0.57735f, -0.57735f, -0.57735f}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  MeshView view(bool with_normals = true) const {
    return {positions, triangles,
            with_normals ? std::span<const glm::vec3>(normals) : std::span<const glm::vec3>()};
  }
};

std::uint32_t u32At(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[at + i])) << (8 * i);
  return v;
}

TEST(MeshWriter, ObjIsExactlyTheExpectedText) {
  const Tetra t;
  Result<std::string> obj = encodeMesh(t.view(), MeshFormat::kObj);
  ASSERT_TRUE(obj.ok());
  // Shortest float32 decimals, 1-based indices, v//vn pairs.
  EXPECT_EQ(*obj,
            "# coabstract mesh: 4 vertices, 4 triangles\n"
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1.5\n"
            "vn -0.57735 -0.57735 -0.57735\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n"
            "f 1//1 3//3 2//2\nf 1//1 2//2 4//4\nf 1//1 4//4 3//3\nf 2//2 3//3 4//4\n");
  Result<std::string> bare = encodeMesh(t.view(false), MeshFormat::kObj);
  ASSERT_TRUE(bare.ok());
  EXPECT_NE(bare->find("f 1 3 2\n"), std::string::npos);
  EXPECT_EQ(bare->find("vn"), std::string::npos);
}

TEST(MeshWriter, GltfFollowsTheSpecificationAndReadsBack) {
  const Tetra t;
  Result<std::string> text = encodeMesh(t.view(), MeshFormat::kGltf);
  ASSERT_TRUE(text.ok());
  const nlohmann::json j = nlohmann::json::parse(*text);
  EXPECT_EQ(j["asset"]["version"], "2.0");
  const auto& prim = j["meshes"][0]["primitives"][0];
  EXPECT_EQ(prim["mode"], 4);  // triangles
  const auto& pos = j["accessors"][prim["attributes"]["POSITION"].get<int>()];
  EXPECT_EQ(pos["componentType"], 5126);
  EXPECT_EQ(pos["count"], 4);
  // POSITION accessors must carry exact min and max (glTF 2.0, 3.6.2.5).
  EXPECT_EQ(pos["min"], nlohmann::json::array({0.0, 0.0, 0.0}));
  EXPECT_EQ(pos["max"], nlohmann::json::array({1.0, 1.0, 1.5}));
  const auto& idx = j["accessors"][prim["indices"].get<int>()];
  EXPECT_EQ(idx["componentType"], 5125);
  EXPECT_EQ(idx["count"], 12);
  // Buffer: 48 bytes of indices, 48 of positions, 48 of normals, as a data URI.
  EXPECT_EQ(j["buffers"][0]["byteLength"], 144);
  EXPECT_EQ(
      j["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0),
      0u);
  Result<RawMesh> back = parseRawMesh(*text, "tetra.gltf", MeshFormat::kGltf, {});
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->positions, t.positions);
  EXPECT_EQ(back->triangles, t.triangles);
}

TEST(MeshWriter, GlbContainerLayout) {
  const Tetra t;
  Result<std::string> glb = encodeMesh(t.view(), MeshFormat::kGlb);
  ASSERT_TRUE(glb.ok());
  // 12-byte header: magic "glTF", version 2, total length.
  ASSERT_GE(glb->size(), 20u);
  EXPECT_EQ(glb->substr(0, 4), "glTF");
  EXPECT_EQ(u32At(*glb, 4), 2u);
  EXPECT_EQ(u32At(*glb, 8), glb->size());
  // JSON chunk, padded with spaces to 4 bytes; then the BIN chunk (4-byte aligned).
  const std::uint32_t json_length = u32At(*glb, 12);
  EXPECT_EQ(u32At(*glb, 16), 0x4E4F534Au);
  EXPECT_EQ(json_length % 4, 0u);
  const std::size_t bin_at = 20 + json_length;
  EXPECT_EQ(u32At(*glb, bin_at), 144u);
  EXPECT_EQ(u32At(*glb, bin_at + 4), 0x004E4942u);
  EXPECT_EQ(bin_at + 8 + 144, glb->size());
  const nlohmann::json j = nlohmann::json::parse(glb->substr(20, json_length));
  EXPECT_FALSE(j["buffers"][0].contains("uri"));  // the GLB-stored buffer
  // The first index triple in the BIN chunk is (0, 2, 1).
  EXPECT_EQ(u32At(*glb, bin_at + 8 + 4), 2u);
  Result<RawMesh> back = parseRawMesh(*glb, "tetra.glb", MeshFormat::kGlb, {});
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->positions, t.positions);
  EXPECT_EQ(back->triangles, t.triangles);
}

TEST(MeshWriter, OutputIsDeterministic) {
  const Tetra t;
  for (const MeshFormat f : {MeshFormat::kObj, MeshFormat::kGltf, MeshFormat::kGlb}) {
    EXPECT_EQ(*encodeMesh(t.view(), f), *encodeMesh(t.view(), f)) << formatName(f);
  }
}

TEST(MeshWriter, RefusesMalformedMeshes) {
  Tetra t;
  t.triangles[2].y = 4;  // out of range
  EXPECT_EQ(encodeMesh(t.view(), MeshFormat::kObj).error().code, ErrorCode::kInvalidArgument);
  Tetra nan;
  nan.positions[1].x = NAN;
  EXPECT_EQ(encodeMesh(nan.view(), MeshFormat::kGlb).error().code, ErrorCode::kInvalidArgument);
  Tetra few;
  few.normals.pop_back();
  EXPECT_EQ(encodeMesh(few.view(), MeshFormat::kGltf).error().code, ErrorCode::kInvalidArgument);
  Tetra none;
  none.triangles.clear();
  EXPECT_EQ(encodeMesh(none.view(), MeshFormat::kObj).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(encodeMesh(Tetra{}.view(), MeshFormat::kPly).error().code, ErrorCode::kUnsupported);
  // A path that cannot be written is an I/O error naming it.
  Status s = writeMesh("/nonexistent-dir/x.obj", Tetra{}.view(), MeshFormat::kObj);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("/nonexistent-dir/x.obj"), std::string::npos);
}

}  // namespace
}  // namespace coab::mesh
