// Tests of the mesh writers (coab/mesh/mesh_writer.h): exact OBJ text, the glTF JSON and GLB
// container layout against the glTF 2.0 specification, reading back with the project's own
// loaders, determinism, and refusal of malformed meshes; then the same for mesh scenes (several
// named meshes in one file).
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "coab/core/file_io.h"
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

// The box [lo, lo + 1]^3 as 8 vertices and 12 outward triangles, without normals.
struct Box {
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;
  explicit Box(const glm::vec3& lo) {
    for (int i = 0; i < 8; ++i)
      positions.push_back(lo + glm::vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                   {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : q) {
      triangles.push_back({f[0], f[1], f[2]});
      triangles.push_back({f[0], f[2], f[3]});
    }
  }
  MeshView view() const { return {positions, triangles, {}}; }
};

// The JSON of a GLB (its first chunk).
nlohmann::json glbJson(const std::string& glb) {
  return nlohmann::json::parse(glb.substr(20, u32At(glb, 12)));
}

TEST(MeshScene, GlbAndGltfReadBackAsTheSumOfTheMeshes) {
  // A tetrahedron with normals (4 vertices, 4 triangles) and a box without (8, 12). The project's
  // reader visits the scene's nodes in order and appends each primitive, re-basing its indices:
  // 12 vertices and 16 triangles, the tetrahedron's first, then the box's with indices + 4.
  const Tetra t;
  const Box b({2, 0, 0});
  const std::vector<NamedMeshView> scene = {{"tetra", t.view()}, {"box", b.view()}};
  for (const MeshFormat f : {MeshFormat::kGlb, MeshFormat::kGltf}) {
    Result<std::string> bytes = encodeMeshScene(scene, f);
    ASSERT_TRUE(bytes.ok()) << bytes.error().message;
    Result<RawMesh> back = parseRawMesh(*bytes, "scene", f, {});
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_TRUE(back->warnings.empty());
    ASSERT_EQ(back->positions.size(), 12u) << formatName(f);
    ASSERT_EQ(back->triangles.size(), 16u) << formatName(f);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(back->positions[i], t.positions[i]);
      EXPECT_EQ(back->triangles[i], t.triangles[i]);
    }
    for (std::size_t i = 0; i < 8; ++i)
      EXPECT_EQ(back->positions[4 + i], b.positions[i]);
    for (std::size_t i = 0; i < 12; ++i)
      EXPECT_EQ(back->triangles[4 + i], b.triangles[i] + glm::uvec3(4));
  }
}

TEST(MeshScene, NamesNodesAccessorsAndTheOneBuffer) {
  // Per entry one named node and one named mesh; scene 0 lists both nodes. The tetrahedron has
  // normals, so it takes accessors 0 (indices), 1 (POSITION), 2 (NORMAL); the box (no normals)
  // takes 3 and 4. One buffer: 144 bytes of the tetrahedron (48 each for indices, positions,
  // normals), then the box's 12 * 12 = 144 bytes of indices and 8 * 12 = 96 of positions.
  const Tetra t;
  const Box b({2, 0, 0});
  // Names with a quote, a backslash and non-ASCII UTF-8 must survive JSON escaping.
  const std::string odd = "seat \"A\" \\ st\xc3\xbchl";
  const std::vector<NamedMeshView> scene = {{"tetra", t.view()}, {odd, b.view()}};
  Result<std::string> glb = encodeMeshScene(scene, MeshFormat::kGlb);
  ASSERT_TRUE(glb.ok()) << glb.error().message;
  const nlohmann::json j = glbJson(*glb);
  EXPECT_EQ(j["scene"], 0);
  EXPECT_EQ(j["scenes"][0]["nodes"], nlohmann::json::array({0, 1}));
  ASSERT_EQ(j["nodes"].size(), 2u);
  EXPECT_EQ(j["nodes"][0]["name"], "tetra");
  EXPECT_EQ(j["nodes"][1]["name"], odd);
  EXPECT_EQ(j["nodes"][1]["mesh"], 1);
  EXPECT_EQ(j["meshes"][0]["name"], "tetra");
  EXPECT_EQ(j["meshes"][1]["name"], odd);
  const auto& p0 = j["meshes"][0]["primitives"][0];
  const auto& p1 = j["meshes"][1]["primitives"][0];
  EXPECT_EQ(p0["indices"], 0);
  EXPECT_EQ(p0["attributes"]["POSITION"], 1);
  EXPECT_EQ(p0["attributes"]["NORMAL"], 2);
  EXPECT_EQ(p1["indices"], 3);
  EXPECT_EQ(p1["attributes"]["POSITION"], 4);
  EXPECT_FALSE(p1["attributes"].contains("NORMAL"));
  ASSERT_EQ(j["buffers"].size(), 1u);
  EXPECT_EQ(j["buffers"][0]["byteLength"], 144 + 144 + 96);
  EXPECT_EQ(j["bufferViews"][3]["byteOffset"], 144);
  EXPECT_EQ(j["bufferViews"][4]["byteOffset"], 288);
  EXPECT_EQ(j["bufferViews"][4]["byteLength"], 96);
  // Each POSITION accessor has its own mesh's bounds.
  EXPECT_EQ(j["accessors"][4]["min"], nlohmann::json::array({2.0, 0.0, 0.0}));
  EXPECT_EQ(j["accessors"][4]["max"], nlohmann::json::array({3.0, 1.0, 1.0}));
  EXPECT_EQ(j["accessors"][1]["max"], nlohmann::json::array({1.0, 1.0, 1.5}));
}

TEST(MeshScene, OneEntryIsTheSingleMeshFileWithNames) {
  // A scene of one mesh holds what encodeMesh writes plus the two "name" members.
  const Tetra t;
  const std::vector<NamedMeshView> scene = {{"only", t.view()}};
  Result<std::string> named = encodeMeshScene(scene, MeshFormat::kGltf);
  Result<std::string> plain = encodeMesh(t.view(), MeshFormat::kGltf);
  ASSERT_TRUE(named.ok());
  ASSERT_TRUE(plain.ok());
  nlohmann::json j = nlohmann::json::parse(*named);
  EXPECT_EQ(j["nodes"][0]["name"], "only");
  j["nodes"][0].erase("name");
  j["meshes"][0].erase("name");
  EXPECT_EQ(j, nlohmann::json::parse(*plain));
}

TEST(MeshScene, ObjHasOneObjectPerMeshWithOffsetIndices) {
  // Two triangles: the first without normals, the second with. OBJ indices are global and count
  // from 1: the second mesh's positions are v 4..6, but its normals are vn 1..3 (the first mesh
  // wrote none).
  const std::vector<glm::vec3> pa = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<glm::vec3> pb = {{0, 0, 2}, {1, 0, 2}, {0, 1, 2}};
  const std::vector<glm::uvec3> tri = {{0, 1, 2}};
  const std::vector<glm::vec3> up(3, glm::vec3(0, 0, 1));
  const std::vector<NamedMeshView> scene = {{"first", {pa, tri, {}}},
                                            {"second one", {pb, tri, up}}};
  Result<std::string> obj = encodeMeshScene(scene, MeshFormat::kObj);
  ASSERT_TRUE(obj.ok()) << obj.error().message;
  EXPECT_EQ(*obj,
            "# coabstract mesh scene: 2 meshes, 6 vertices, 2 triangles\n"
            "o first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
            "o second one\nv 0 0 2\nv 1 0 2\nv 0 1 2\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n"
            "f 4//1 5//2 6//3\n");
  // The project's OBJ reader (which ignores objects) sees both triangles over the 6 vertices.
  Result<RawMesh> back = parseRawMesh(*obj, "scene.obj", MeshFormat::kObj, {});
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->positions.size(), 6u);
  ASSERT_EQ(back->triangles.size(), 2u);
  EXPECT_EQ(back->triangles[1], glm::uvec3(3, 4, 5));
  // With normals in both, the second mesh's normals follow the first's: vn 4..6.
  const std::vector<NamedMeshView> both = {{"a", {pa, tri, up}}, {"b", {pb, tri, up}}};
  Result<std::string> obj2 = encodeMeshScene(both, MeshFormat::kObj);
  ASSERT_TRUE(obj2.ok());
  EXPECT_NE(obj2->find("o b\n"), std::string::npos);
  EXPECT_NE(obj2->find("\nf 4//4 5//5 6//6\n"), std::string::npos);
}

TEST(MeshScene, DeterministicAndWrittenAtomically) {
  // The same meshes give the same bytes; writeMeshScene writes exactly encodeMeshScene's bytes
  // and leaves no temporary file beside it.
  const Tetra t;
  const Box b({-3, 0, 1});
  const std::vector<NamedMeshView> scene = {{"t", t.view()}, {"b", b.view()}, {"t2", t.view()}};
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("coab_mesh_scene_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const MeshFormat f : {MeshFormat::kObj, MeshFormat::kGltf, MeshFormat::kGlb}) {
    Result<std::string> first = encodeMeshScene(scene, f);
    Result<std::string> second = encodeMeshScene(scene, f);
    ASSERT_TRUE(first.ok());
    ASSERT_TRUE(second.ok());
    EXPECT_EQ(*first, *second) << formatName(f);
    const std::filesystem::path path = dir / ("scene." + std::string(formatName(f)));
    ASSERT_TRUE(writeMeshScene(path, scene, f).ok());
    Result<std::string> read = readFile(path);
    ASSERT_TRUE(read.ok());
    EXPECT_EQ(*read, *first);
  }
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir))
    ++files;
  EXPECT_EQ(files, 3);
  std::filesystem::remove_all(dir);
}

TEST(MeshScene, RefusesBadInput) {
  const Tetra t;
  // No mesh at all.
  EXPECT_EQ(encodeMeshScene({}, MeshFormat::kGlb).error().code, ErrorCode::kInvalidArgument);
  // Bad names: empty, a control character (would break an OBJ line), not UTF-8, too long. The
  // message names the entry.
  for (const std::string& name :
       {std::string(), std::string("a\nb"), std::string("\xff"), std::string("\xc0\xaf"),
        std::string(kMaxMeshNameBytes + 1, 'x')}) {
    const std::vector<NamedMeshView> scene = {{"fine", t.view()}, {name, t.view()}};
    Result<std::string> r = encodeMeshScene(scene, MeshFormat::kObj);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("mesh 1"), std::string::npos) << r.error().message;
  }
  // A malformed mesh in the second entry.
  Tetra bad;
  bad.triangles[0].x = 9;
  const std::vector<NamedMeshView> scene = {{"fine", t.view()}, {"bad", bad.view()}};
  Result<std::string> r = encodeMeshScene(scene, MeshFormat::kGltf);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("mesh 1 (bad)"), std::string::npos) << r.error().message;
  // Formats the writer does not produce, and an unwritable path (named in the error).
  const std::vector<NamedMeshView> ok = {{"fine", t.view()}};
  EXPECT_EQ(encodeMeshScene(ok, MeshFormat::kStl).error().code, ErrorCode::kUnsupported);
  Status s = writeMeshScene("/nonexistent-dir/x.glb", ok, MeshFormat::kGlb);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("/nonexistent-dir/x.glb"), std::string::npos);
}

}  // namespace
}  // namespace coab::mesh
